//! A state saved mid-run and restored into a fresh simulation of the same scene
//! continues bit for bit as the uninterrupted run, through neighbour-list
//! rebuilds and a moving plate, for both second-order schemes; the state survives
//! a JSON round trip unchanged.

use tessera::prelude::*;
use tessera::sim::SimState;

use crate::determinism::scene;

fn bits<const D: usize>(x: &[Vector<D>]) -> Vec<u64> {
    x.iter().flat_map(|v| v.iter().map(|c| c.to_bits()).collect::<Vec<_>>()).collect()
}

fn resumes_exactly<const D: usize>(integrator: Integrator) {
    let mut whole = scene::<D>(2, integrator);
    whole.run_steps(137).unwrap();
    let saved = whole.save_state();
    let text = serde_json::to_string(&saved).unwrap();
    let reread: SimState<D> = serde_json::from_str(&text).unwrap();
    assert_eq!(reread, saved, "JSON must carry every f64 exactly");
    let rebuilds_at_save = whole.neighbour_rebuilds();
    whole.run_steps(663).unwrap();
    assert!(whole.neighbour_rebuilds() > rebuilds_at_save, "the resumed stretch must include rebuilds");

    let mut resumed = scene::<D>(1, integrator);
    resumed.restore_state(&reread).unwrap();
    resumed.run_steps(663).unwrap();
    assert_eq!(resumed.clock(), whole.clock());
    assert_eq!(resumed.neighbour_rebuilds(), whole.neighbour_rebuilds());
    assert_eq!(bits(&resumed.positions()), bits(&whole.positions()), "{D}D {integrator:?}");
    let reaction = |s: &Sim<D, PaperLaw>| s.wall_reactions().iter().map(|r| r.total()).collect::<Vec<_>>();
    assert_eq!(bits(&reaction(&resumed)), bits(&reaction(&whole)));
}

#[test]
fn restore_continues_bit_for_bit_2d() {
    resumes_exactly::<2>(Integrator::PaperVerlet);
    resumes_exactly::<2>(Integrator::VelocityVerlet);
}

#[test]
fn restore_continues_bit_for_bit_3d() {
    resumes_exactly::<3>(Integrator::PaperVerlet);
}

/// A run that changed its masses (a protocol phase's `mass_scale`) saves the
/// scale with its state: the restored run has the same masses and step, and
/// continues bit for bit.
#[test]
fn a_state_saved_after_a_mass_change_resumes_bit_for_bit() {
    let mut whole = scene::<2>(2, Integrator::PaperVerlet);
    whole.run_steps(60).unwrap();
    whole.set_mass_scale(30.0).unwrap();
    whole.run_steps(60).unwrap();
    let saved = whole.save_state();
    let reread: SimState<2> = serde_json::from_str(&serde_json::to_string(&saved).unwrap()).unwrap();
    whole.run_steps(300).unwrap();

    let mut resumed = scene::<2>(1, Integrator::PaperVerlet);
    resumed.restore_state(&reread).unwrap();
    assert_eq!((resumed.mass_scale(), resumed.kinds()), (30.0, whole.kinds()));
    resumed.run_steps(300).unwrap();
    assert_eq!(resumed.dt(), whole.dt());
    assert_eq!(bits(&resumed.positions()), bits(&whole.positions()));
}
