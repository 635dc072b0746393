//! The force kernel: each particle gathers its own pair forces (eqs 1 and 9) and,
//! when drag is on, the neighbour count and velocity sum of eqs 8 and 11.
//!
//! One loop is compiled per law and per combination of the `DRAG` and `CONTACT`
//! switches, so a scene without drag or without contact-force output pays nothing
//! for them. Particles are processed in fixed-size chunks and each sums its
//! neighbours in list order: results are bit-identical on any thread count.

use rayon::prelude::*;
use tessera_core::{Boundary, Real, Vector, boundary::near_image};
use tessera_spatial::{CHUNK, VerletList};

use crate::{InteractionTable, PairLaw, Relation, law::equivalent_radius};

/// Read-only view of the packed particle buffers (all of one length).
#[derive(Clone, Copy, Debug)]
pub struct PackedParticles<'a, const D: usize> {
    /// Positions, m.
    pub position: &'a [Vector<D>],
    /// Velocities used by the drag, m/s.
    pub velocity: &'a [Vector<D>],
    /// Radii, m.
    pub radius: &'a [Real],
    /// Kind indices.
    pub kind: &'a [u16],
    /// Cell ids (`CellId::NONE_PACKED` for none).
    pub cell: &'a [u64],
    /// Stable particle ids (break the tie of coincident particles).
    pub id: &'a [u64],
    /// Open space or a periodic box: how separations are taken.
    pub boundary: Boundary<D>,
}

impl<const D: usize> PackedParticles<'_, D> {
    /// Number of particles.
    pub fn len(&self) -> usize {
        self.position.len()
    }

    /// Whether there is no particle.
    pub fn is_empty(&self) -> bool {
        self.position.is_empty()
    }
}

/// What the kernel gathers for one particle.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PairSum<const D: usize> {
    /// Sum of the pair (and wall) forces F_IJ, N.
    pub force: Vector<D>,
    /// Sum of the velocities of the n_I drag neighbours (eq 11), m/s.
    pub velocity_sum: Vector<D>,
    /// n_I: neighbours inside the influence range (eq 8).
    pub neighbours: u32,
    /// Sum of the magnitudes of contact (overlap >= 0) forces, N.
    pub contact: Real,
}

impl<const D: usize> Default for PairSum<D> {
    fn default() -> Self {
        Self { force: Vector::zeros(), velocity_sum: Vector::zeros(), neighbours: 0, contact: 0.0 }
    }
}

/// Unit vector from `i` towards `j` (eq 3), and the distance. Coincident
/// particles (distance zero, as right after a division) get a deterministic
/// axis chosen by id, so they separate instead of producing NaN.
#[inline]
pub fn direction<const D: usize>(d: Vector<D>, id_i: u64, id_j: u64) -> (Vector<D>, Real) {
    let r2 = d.norm_squared();
    if r2 > 0.0 {
        let r = r2.sqrt();
        (d / r, r)
    } else {
        let mut axis = Vector::<D>::zeros();
        axis[0] = if id_i < id_j { 1.0 } else { -1.0 };
        (axis, 0.0)
    }
}

/// The force model of one simulation: a law, its table, and what to compute.
#[derive(Clone, Copy, Debug)]
pub struct ForceModel<'a, L: PairLaw> {
    /// The pair law.
    pub law: &'a L,
    /// Its coefficients per kind pair.
    pub table: &'a InteractionTable<L>,
    /// Relative drag factor beta per kind, kg/s.
    pub beta: &'a [Real],
    /// Whether the relative drag of eqs 8 and 11 is needed (any beta > 0).
    pub drag: bool,
    /// Whether contact-force magnitudes are tracked (an output asked for them).
    pub contact: bool,
}

/// Gathers pair forces for every particle into `out` (cleared first).
pub fn pair_forces<L: PairLaw, const D: usize>(
    model: &ForceModel<L>,
    p: &PackedParticles<D>,
    list: &VerletList,
    out: &mut Vec<PairSum<D>>,
) {
    out.clear();
    out.resize(p.len(), PairSum::default());
    let (law, table) = (model.law, model.table);
    // one monomorphised loop per combination: a scene pays only for what it uses
    match (model.drag, model.contact, p.boundary.is_periodic()) {
        (false, false, false) => gather::<L, D, false, false, false>(law, table, p, list, out),
        (true, false, false) => gather::<L, D, true, false, false>(law, table, p, list, out),
        (false, true, false) => gather::<L, D, false, true, false>(law, table, p, list, out),
        (true, true, false) => gather::<L, D, true, true, false>(law, table, p, list, out),
        (false, false, true) => gather::<L, D, false, false, true>(law, table, p, list, out),
        (true, false, true) => gather::<L, D, true, false, true>(law, table, p, list, out),
        (false, true, true) => gather::<L, D, false, true, true>(law, table, p, list, out),
        (true, true, true) => gather::<L, D, true, true, true>(law, table, p, list, out),
    }
}

fn gather<L: PairLaw, const D: usize, const DRAG: bool, const CONTACT: bool, const PERIODIC: bool>(
    law: &L,
    table: &InteractionTable<L>,
    p: &PackedParticles<D>,
    list: &VerletList,
    out: &mut [PairSum<D>],
) {
    out.par_chunks_mut(CHUNK).enumerate().for_each(|(chunk, sums)| {
        let base = chunk * CHUNK;
        for (k, sum) in sums.iter_mut().enumerate() {
            let i = base + k;
            *sum = particle_sum::<L, D, DRAG, CONTACT, PERIODIC>(law, table, p, list, i);
        }
    });
}

#[inline]
fn particle_sum<L: PairLaw, const D: usize, const DRAG: bool, const CONTACT: bool, const PERIODIC: bool>(
    law: &L,
    table: &InteractionTable<L>,
    p: &PackedParticles<D>,
    list: &VerletList,
    i: usize,
) -> PairSum<D> {
    let xi = p.position[i];
    let ri = p.radius[i];
    let ki = p.kind[i];
    let ci = p.cell[i];
    let mut sum = PairSum::<D>::default();
    let lengths = match p.boundary {
        Boundary::Periodic { lengths, .. } => lengths,
        Boundary::Open => Vector::<D>::zeros(),
    };
    for &j in list.neighbours(i) {
        let j = j as usize;
        let Some(c) = table.get_packed(ki, p.kind[j], Relation::of(ci, p.cell[j])) else {
            continue;
        };
        let rj = p.radius[j];
        let d = if PERIODIC { near_image(p.position[j] - xi, &lengths) } else { p.position[j] - xi };
        let reach = ri + rj + law.range(c);
        let r2 = d.norm_squared();
        if r2 > reach * reach {
            continue;
        }
        let alpha;
        let f;
        if r2 > 0.0 {
            let r = r2.sqrt();
            alpha = ri + rj - r;
            let r_star = if alpha >= 0.0 || law.radius_beyond_contact(c) { equivalent_radius(ri, rj) } else { 0.0 };
            f = law.force(c, alpha, r_star);
            // n f = d (f / r): one division per pair
            sum.force += d * (f / r);
        } else {
            let (n, _) = direction(d, p.id[i], p.id[j]);
            alpha = ri + rj;
            f = law.force(c, alpha, equivalent_radius(ri, rj));
            sum.force += n * f;
        }
        if CONTACT && alpha >= 0.0 {
            sum.contact += f.abs();
        }
        if DRAG {
            sum.velocity_sum += p.velocity[j];
            sum.neighbours += 1;
        }
    }
    sum
}

/// The relative drag of eq 11, `D_I = -beta_I (v_I - mean of v_J)`, from a gathered
/// sum; zero for a particle with no neighbour.
#[inline]
pub fn relative_drag<const D: usize>(beta: Real, velocity: &Vector<D>, sum: &PairSum<D>) -> Vector<D> {
    if sum.neighbours == 0 || beta == 0.0 {
        Vector::zeros()
    } else {
        -(velocity - sum.velocity_sum / sum.neighbours as Real) * beta
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn coincident_particles_get_opposite_axes() {
        let (a, r) = direction(Vector::<3>::zeros(), 1, 2);
        let (b, _) = direction(Vector::<3>::zeros(), 2, 1);
        assert_eq!(r, 0.0);
        assert_eq!(a, -b);
        assert!(a.iter().all(|v| v.is_finite()));
    }
}
