//! Case 1: golden values of the pair law (eqs 1-7) and of each unit reading of
//! the linear attraction branch. Tolerance 1e-12 relative: a handful of flops.

use tessera::mechanics::InteractionTable;
use tessera::mechanics::table::Relation;
use tessera::prelude::*;

use crate::common::{along_x, relative};

fn coefficient(
    units: AttractionUnits,
    a: &str,
    b: &str,
    spec: &InteractionSpec<PaperOverride>,
) -> (PaperLaw, tessera::mechanics::PaperCoefficients) {
    let kinds = KindRegistry::paper();
    let law = PaperLaw { attraction_units: units, ..Default::default() };
    let table = InteractionTable::build(&law, &kinds, spec).unwrap();
    let c = *table.get(kinds.id(a).unwrap(), kinds.id(b).unwrap(), Relation::OtherCell).unwrap();
    (law, c)
}

fn no_attraction() -> InteractionSpec<PaperOverride> {
    let mut spec = InteractionSpec::paper();
    for p in &mut spec.pairs {
        p.overrides.attraction_force = Some(0.0);
    }
    spec
}

#[test]
fn hertz_branch_golden_values() {
    let spec = no_attraction();
    // C-C (E = 1 kPa) at 0.05 um; M-M (10 MPa) at 1 nm: notes/science.md case 1
    let (law, c) = coefficient(AttractionUnits::default(), "C", "C", &spec);
    let f = law.force(&c, 0.05e-6, 0.125e-6);
    assert!(relative(-f, 3.514e-12) < 2e-4, "{f}"); // golden value printed to 4 digits
    let exact = 4.0 / 3.0 / 1.5e-3 * (0.125e-6f64).sqrt() * (0.05e-6f64).powf(1.5);
    assert!(relative(-f, exact) < 1e-12);
    let (law, c) = coefficient(AttractionUnits::default(), "M", "M", &spec);
    let f = law.force(&c, 1e-9, 0.075e-6);
    assert!(relative(-f, 7.698e-11) < 2e-4, "{f}");
    assert!(relative(-f, 4.0 / 3.0 / 1.5e-7 * (0.075e-6f64).sqrt() * 1e-9f64.powf(1.5)) < 1e-12);
}

#[test]
fn attraction_adds_to_hertz_and_vanishes_beyond_the_range() {
    let (law, c) = coefficient(AttractionUnits::default(), "C", "C", &InteractionSpec::paper());
    let hertz = 4.0 / 3.0 / 1.5e-3 * (0.125e-6f64).sqrt() * (0.05e-6f64).powf(1.5);
    assert!(relative(law.force(&c, 0.05e-6, 0.125e-6), 5e-11 - hertz) < 1e-12);
    assert_eq!(law.force(&c, -2.0e-6 - 1e-15, 0.125e-6), 0.0);
    // cross-type pairs feel no F^a (eq 1: same type only)
    let (law, c) = coefficient(AttractionUnits::default(), "M", "C", &InteractionSpec::paper());
    assert_eq!(law.force(&c, 0.0, 0.09375e-6), 0.0);
}

#[test]
fn each_unit_reading_gives_its_hand_computed_force() {
    // notes/science.md section 1.3 item 1: M-BM at the full range of Fig 3c,
    // k = 1e-11 N/m, R* = 0.15 um, alpha = -3 um; and C-C, k_pair = 5e-9, R* = 0.125 um, alpha = -2 um
    let cases = [
        (AttractionUnits::SiLiteral, 4.5e-24, 1.25e-21),
        (AttractionUnits::SiWithoutRadius, 3.0e-17, 1.0e-14),
        (AttractionUnits::MicrometreLengths, 4.5e-12, 1.25e-9),
    ];
    for (units, m_bm, c_c) in cases {
        let (law, c) = coefficient(units, "M", "BM", &InteractionSpec::paper());
        assert!(relative(law.force(&c, -3.0e-6, 0.15e-6), m_bm) < 1e-12, "{units:?} M-BM");
        let (law, c) = coefficient(units, "C", "C", &no_attraction());
        assert!(relative(law.force(&c, -2.0e-6, 0.125e-6), c_c) < 1e-12, "{units:?} C-C");
    }
}

fn pair_in_sim<const D: usize>() {
    // the kernel applies the law along n_IJ: two C particles at 0.05 um overlap, F^a = 0
    let kinds = KindRegistry::paper();
    let c = kinds.id("C").unwrap();
    let mut b = SimBuilder::<D>::new().interactions(no_attraction()).threads(1);
    b.add_particle(ParticleSpec::new(c, Vector::zeros()));
    b.add_particle(ParticleSpec::new(c, along_x(0.45e-6)));
    let mut sim = b.build().unwrap();
    sim.step().unwrap();
    let f = sim.last_forces();
    let exact = 4.0 / 3.0 / 1.5e-3 * (0.125e-6f64).sqrt() * (0.05e-6f64).powf(1.5);
    assert!(relative(-f[0].pair[0], exact) < 1e-12);
    assert_eq!(f[0].pair, -f[1].pair);
    assert!(f[0].pair.iter().skip(1).all(|&v| v == 0.0));
}

#[test]
fn kernel_applies_the_law_in_2d_and_3d() {
    pair_in_sim::<2>();
    pair_in_sim::<3>();
}

fn membrane_on_plate<const D: usize>() {
    // M (10 MPa) 1 nm into a rigid plate: (4/3) E/(1-nu^2) sqrt(R) alpha^1.5 = 2.177e-10 N
    let kinds = KindRegistry::paper();
    let (m, p) = (kinds.id("M").unwrap(), kinds.id("P").unwrap());
    let mut b = SimBuilder::<D>::new().interactions(no_attraction()).threads(1);
    b.add_particle(ParticleSpec::new(m, along_x(0.15e-6 - 1e-9)));
    b.add_wall(Wall::fixed("plate", p, along_x(1.0), Vector::zeros()));
    let mut sim = b.build().unwrap();
    sim.step().unwrap();
    let reaction = sim.wall_reactions()[0].contact[0];
    assert!(relative(-reaction, 2.177e-10) < 2e-4, "{reaction}");
    assert!(relative(-reaction, 4.0 / 3.0 * 1e7 / 0.75 * (0.15e-6f64).sqrt() * 1e-9f64.powf(1.5)) < 1e-12);
}

#[test]
fn plate_is_a_sphere_of_infinite_radius() {
    membrane_on_plate::<2>();
    membrane_on_plate::<3>();
}
