//! Walls and plates: spheres of infinite radius, i.e. planes.
//!
//! A wall is a plane with a unit normal pointing towards the particles, moving at
//! a prescribed velocity. A particle of kind I interacts with a wall of kind W
//! through the interaction table entry (I, W) with `R_IJ = R_I` (eq 5 with
//! `R_J -> infinity`) and overlap `alpha = R_I - distance to the plane`. Each wall
//! records its reaction: minus the sum of the forces it exerts on the particles.

use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use tessera_core::{KindId, Real, Vector};
use tessera_spatial::CHUNK;

use crate::{
    InteractionTable, PackedParticles, PairLaw, PairSums, Relation,
    kernel::{ForceModel, Gather},
};

/// A plane wall or plate.
///
/// ```
/// use tessera_core::{KindId, Vector};
/// use tessera_mechanics::Wall;
/// let floor = Wall::<2>::fixed("floor", KindId(5), Vector::<2>::new(0.0, 1.0), Vector::zeros());
/// assert_eq!(floor.signed_distance(&Vector::<2>::new(3.0, 2.0), 0.0), 2.0);
/// ```
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Wall<const D: usize> {
    /// Name, for outputs.
    pub name: String,
    /// The wall's kind (e.g. `P` for a plate, `BM` for a basement membrane).
    pub kind: KindId,
    /// Unit normal pointing towards the particles.
    pub normal: Vector<D>,
    /// A point of the plane at t = 0, m.
    pub origin: Vector<D>,
    /// Prescribed velocity, m/s.
    pub velocity: Vector<D>,
    /// Whether the wall counts as a neighbour in the relative drag of eq 11
    /// (a plate is a sphere of infinite radius, so by default it does).
    pub drag: bool,
}

/// A wall's reaction force, split into its contact and drag parts, N.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WallReaction<const D: usize> {
    /// Minus the sum of the pair-law forces on the particles.
    pub contact: Vector<D>,
    /// Minus the sum of the drag forces on the particles.
    pub drag: Vector<D>,
}

impl<const D: usize> Default for WallReaction<D> {
    fn default() -> Self {
        Self { contact: Vector::zeros(), drag: Vector::zeros() }
    }
}

impl<const D: usize> WallReaction<D> {
    /// Contact plus drag.
    pub fn total(&self) -> Vector<D> {
        self.contact + self.drag
    }
}

impl<const D: usize> Wall<D> {
    /// A fixed wall through `origin` with normal `normal` (normalised here).
    pub fn fixed(name: &str, kind: KindId, normal: Vector<D>, origin: Vector<D>) -> Self {
        Self { name: name.into(), kind, normal: normal.normalize(), origin, velocity: Vector::zeros(), drag: true }
    }

    /// The same wall moving at `velocity`.
    pub fn moving(mut self, velocity: Vector<D>) -> Self {
        self.velocity = velocity;
        self
    }

    /// A point of the plane at time `t`.
    #[inline]
    pub fn position_at(&self, t: Real) -> Vector<D> {
        self.origin + self.velocity * t
    }

    /// Distance of `x` from the plane at time `t`, positive on the particles' side.
    #[inline]
    pub fn signed_distance(&self, x: &Vector<D>, t: Real) -> Real {
        (x - self.position_at(t)).dot(&self.normal)
    }

    /// The pair-law force of this wall on a particle of packed kind `kind`,
    /// radius `radius`, at `x` and time `t`: eqs 4-7 with `R_J -> infinity`
    /// (so `R_IJ = R_I`), along the wall normal, positive when it pushes the
    /// particle away from the wall. Returns the overlap `alpha` with it, or
    /// `None` when the pair has no interaction or lies beyond its range.
    ///
    /// ```
    /// use tessera_core::{KindRegistry, Vector};
    /// use tessera_mechanics::{InteractionSpec, InteractionTable, PaperLaw, Wall};
    /// let kinds = KindRegistry::paper();
    /// let table = InteractionTable::build(&PaperLaw::default(), &kinds, &InteractionSpec::paper()).unwrap();
    /// let (m, plate) = (kinds.id("M").unwrap(), kinds.id("P").unwrap());
    /// let floor = Wall::<2>::fixed("floor", plate, Vector::<2>::new(0.0, 1.0), Vector::zeros());
    /// // a membrane particle (R = 0.15 um) centred 0.14 um above the floor overlaps it by 10 nm
    /// let (push, alpha) = floor
    ///     .pair_force(&PaperLaw::default(), &table, m.0, &Vector::<2>::new(0.0, 0.14e-6), 0.15e-6, 0.0)
    ///     .unwrap();
    /// assert!((alpha - 1e-8).abs() < 1e-20 && push > 0.0);
    /// ```
    #[inline]
    pub fn pair_force<L: PairLaw>(
        &self,
        law: &L,
        table: &InteractionTable<L>,
        kind: u16,
        x: &Vector<D>,
        radius: Real,
        t: Real,
    ) -> Option<(Real, Real)> {
        let c = table.get_packed(kind, self.kind.0, Relation::OtherCell)?;
        let alpha = radius - self.signed_distance(x, t);
        // law.force is positive for attraction (towards the wall)
        (alpha >= -law.range(c)).then(|| (-law.force(c, alpha, radius), alpha))
    }
}

/// Adds the wall forces at time `t` to `sums` (and, with drag, counts the walls
/// as neighbours); returns each wall's reaction. `beta[kind]` is the drag factor
/// and `velocity` in `p` the drag velocity. Reductions run over fixed chunks in a
/// fixed order, so reactions are bit-identical on any thread count.
pub fn wall_forces<L: PairLaw, const D: usize>(
    model: &ForceModel<L>,
    walls: &[Wall<D>],
    t: Real,
    p: &PackedParticles<D>,
    sums: &mut PairSums<D>,
) -> Vec<WallReaction<D>> {
    if walls.is_empty() {
        return Vec::new();
    }
    let partials = match sums {
        PairSums::Force(forces) => wall_partials(model, walls, t, p, forces),
        PairSums::Full(sums) => wall_partials(model, walls, t, p, sums),
    };
    let mut total = vec![WallReaction::<D>::default(); walls.len()];
    for chunk in partials {
        for (t, r) in total.iter_mut().zip(chunk) {
            t.contact += r.contact;
            t.drag += r.drag;
        }
    }
    total
}

/// The wall forces added to each particle's sum, and each chunk's share of
/// the walls' reactions.
fn wall_partials<L: PairLaw, const D: usize, S: Gather<D>>(
    model: &ForceModel<L>,
    walls: &[Wall<D>],
    t: Real,
    p: &PackedParticles<D>,
    sums: &mut [S],
) -> Vec<Vec<WallReaction<D>>> {
    let ForceModel { law, table, beta, drag, contact } = *model;
    sums.par_chunks_mut(CHUNK)
        .enumerate()
        .map(|(chunk, sums)| {
            let mut reactions = vec![WallReaction::<D>::default(); walls.len()];
            let mut in_range = Vec::with_capacity(walls.len());
            for (k, sum) in sums.iter_mut().enumerate() {
                let i = chunk * CHUNK + k;
                in_range.clear();
                for (w, wall) in walls.iter().enumerate() {
                    let Some((push, alpha)) = wall.pair_force(law, table, p.kind[i], &p.position[i], p.radius[i], t)
                    else {
                        continue;
                    };
                    let f = wall.normal * push;
                    *sum.force_mut() += f;
                    reactions[w].contact -= f;
                    if let Some(full) = sum.full_mut().filter(|_| contact && alpha >= 0.0) {
                        full.contact += f.norm();
                    }
                    if drag && wall.drag {
                        in_range.push(w);
                    }
                }
                if let Some(full) = sum.full_mut().filter(|_| drag && !in_range.is_empty()) {
                    full.neighbours += in_range.len() as u32;
                    let per_neighbour = beta[p.kind[i] as usize] / full.neighbours as Real;
                    for &w in &in_range {
                        full.velocity_sum += walls[w].velocity;
                        // eq 8 for J = the wall: D_IJ = -(beta_I / n_I)(v_I - v_J)
                        reactions[w].drag += (p.velocity[i] - walls[w].velocity) * per_neighbour;
                    }
                }
            }
            reactions
        })
        .collect()
}
