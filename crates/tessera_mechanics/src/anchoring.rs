//! Which particles the drag ties to something that does not move with them.
//!
//! The relative drag of eq 11 pulls a particle towards the mean velocity of
//! the neighbours it counts (eq 8). It is absolute only against a wall in
//! range, a fixed particle, or a medium drag. A particle from which no chain
//! of counted neighbours leads to one of these is *free*: its group keeps a
//! weighted momentum against the drag, so nothing damps the group's flight,
//! whose speed is its impulse over its mass (`docs/accuracy.md`, "Below
//! x10"). This is a diagnostic, computed when an output asks for it, never
//! inside the step.

use tessera_core::Real;
use tessera_spatial::VerletList;

use crate::{InteractionTable, PackedParticles, PairLaw, Relation, Wall};

/// What the drag of each kind holds on to, by kind index.
#[derive(Clone, Copy, Debug)]
pub struct KindDrag<'a> {
    /// Relative drag beta per kind, kg/s (eq 11).
    pub beta: &'a [Real],
    /// Medium drag gamma per kind, kg/s.
    pub medium: &'a [Real],
    /// Whether each kind is fixed in place.
    pub fixed: &'a [bool],
}

/// What the drag ties a particle to.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Tie {
    /// Held: fixed, with a medium drag, or with a chain of drag neighbours
    /// that leads to a wall (one that counts in the drag), a fixed particle
    /// or a particle with a medium drag.
    Held,
    /// Free: mobile, counting at least one other particle in its drag (eq 8:
    /// the pairs within each side's influence range), and not held. Its
    /// group keeps a weighted momentum against the drag.
    Free,
    /// Alone: not held, and counting no neighbour at all; it feels neither
    /// force nor drag from one and keeps its velocity.
    Alone,
}

/// What the drag ties each particle to. `list` must hold every pair within
/// range, as the step's neighbour list does.
///
/// ```
/// use tessera_core::{Boundary, KindRegistry, Vector};
/// use tessera_mechanics::{InteractionSpec, InteractionTable, PackedParticles, PaperLaw, Wall};
/// use tessera_mechanics::anchoring::{KindDrag, Tie, drag_ties};
/// use tessera_spatial::VerletList;
///
/// let kinds = KindRegistry::paper();
/// let spec = InteractionSpec::all_pairs(&["C"]).with_pair("C", "P");
/// let table = InteractionTable::build(&PaperLaw::default(), &kinds, &spec).unwrap();
/// let (c, plate) = (kinds.id("C").unwrap().0, kinds.id("P").unwrap());
/// // two C particles (R = 0.25 um, delta = 2 um) on a floor, two far above it, one alone
/// let position = [
///     Vector::<2>::new(0.0, 0.3e-6), Vector::<2>::new(0.5e-6, 0.3e-6),
///     Vector::<2>::new(0.0, 50e-6), Vector::<2>::new(0.5e-6, 50e-6), Vector::<2>::new(0.0, 90e-6),
/// ];
/// let (velocity, radius, kind) = ([Vector::zeros(); 5], [0.25e-6; 5], [c; 5]);
/// let p = PackedParticles {
///     position: &position, velocity: &velocity, radius: &radius, kind: &kind,
///     cell: &[u64::MAX; 5], id: &[0, 1, 2, 3, 4], boundary: Boundary::Open,
/// };
/// let list = VerletList::build(&position, 2.5e-6, 0.1e-6, |_, _| Some(2.5e-6));
/// let floor = Wall::fixed("floor", plate, Vector::<2>::new(0.0, 1.0), Vector::zeros());
/// let beta: Vec<f64> = kinds.iter().map(|(_, k)| k.drag).collect();
/// let medium: Vec<f64> = kinds.iter().map(|(_, k)| k.medium_drag).collect();
/// let fixed: Vec<bool> = kinds.iter().map(|(_, k)| k.fixed).collect();
/// let drag = KindDrag { beta: &beta, medium: &medium, fixed: &fixed };
/// let ties = drag_ties(&PaperLaw::default(), &table, &drag, &p, &list, &[floor], 0.0);
/// assert_eq!(ties, [Tie::Held, Tie::Held, Tie::Free, Tie::Free, Tie::Alone]);
/// ```
pub fn drag_ties<L: PairLaw, const D: usize>(
    law: &L,
    table: &InteractionTable<L>,
    drag: &KindDrag,
    p: &PackedParticles<D>,
    list: &VerletList,
    walls: &[Wall<D>],
    t: Real,
) -> Vec<Tie> {
    let n = p.len();
    let kind = |i: usize| p.kind[i] as usize;
    let pulled = |i: usize| drag.beta[kind(i)] > 0.0;
    let mut anchored: Vec<bool> = (0..n)
        .map(|i| {
            let k = kind(i);
            drag.fixed[k]
                || drag.medium[k] > 0.0
                || (pulled(i)
                    && walls.iter().any(|w| {
                        w.drag && w.pair_force(law, table, p.kind[i], &p.position[i], p.radius[i], t).is_some()
                    }))
        })
        .collect();
    // (j, i): i counts j as a drag neighbour, so j's anchoring reaches i
    let mut edges: Vec<(u32, u32)> = Vec::new();
    let mut counts_one = vec![false; n];
    for i in 0..n {
        for &j in list.forward(i) {
            let j = j as usize;
            let Some((c_ij, c_ji, _)) = table.pair_packed(p.kind[i], p.kind[j], Relation::of(p.cell[i], p.cell[j]))
            else {
                continue;
            };
            let r = p.boundary.separation(p.position[j] - p.position[i]).norm();
            let contact = p.radius[i] + p.radius[j];
            if pulled(i) && r <= contact + law.range(c_ij) {
                edges.push((j as u32, i as u32));
                counts_one[i] = true;
            }
            if pulled(j) && r <= contact + law.range(c_ji) {
                edges.push((i as u32, j as u32));
                counts_one[j] = true;
            }
        }
    }
    edges.sort_unstable();
    let mut start = vec![0usize; n + 1];
    for &(from, _) in &edges {
        start[from as usize + 1] += 1;
    }
    for i in 0..n {
        start[i + 1] += start[i];
    }
    let mut queue: Vec<usize> = (0..n).filter(|&i| anchored[i]).collect();
    while let Some(j) = queue.pop() {
        for &(_, i) in &edges[start[j]..start[j + 1]] {
            let i = i as usize;
            if !anchored[i] {
                anchored[i] = true;
                queue.push(i);
            }
        }
    }
    (0..n)
        .map(|i| match (anchored[i], counts_one[i]) {
            (true, _) => Tie::Held,
            (false, true) => Tie::Free,
            (false, false) => Tie::Alone,
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use tessera_core::{Boundary, KindParams, KindRegistry, Vector};

    use crate::{InteractionSpec, PaperLaw};

    /// The paper's kinds with `N` edited by `edit`.
    fn with_n(edit: impl Fn(&mut KindParams)) -> KindRegistry {
        let mut kinds = KindRegistry::paper();
        let n = kinds.id("N").unwrap();
        let mut params = kinds.get(n).clone();
        edit(&mut params);
        kinds.update(n, params).unwrap();
        kinds
    }

    /// Which of the particles are free, for particles of kinds `kind` at heights `height`
    /// (um, on one vertical line), above a floor when `floor`.
    fn free(height: &[Real], kind: &[&str], floor: bool, kinds: &KindRegistry) -> Vec<bool> {
        let law = PaperLaw::default();
        let table = InteractionTable::build(
            &law,
            kinds,
            &InteractionSpec::all_pairs(&["C", "N"]).with_pair("C", "P").with_pair("N", "P"),
        )
        .unwrap();
        let position: Vec<Vector<2>> = height.iter().map(|&y| Vector::<2>::new(0.0, y * 1e-6)).collect();
        let kind: Vec<u16> = kind.iter().map(|k| kinds.id(k).unwrap().0).collect();
        let n = position.len();
        let (velocity, id) = (vec![Vector::zeros(); n], (0..n as u64).collect::<Vec<_>>());
        let radius: Vec<Real> = kind.iter().map(|&k| kinds.get(tessera_core::KindId(k)).radius).collect();
        let cell = vec![u64::MAX; n];
        let p = PackedParticles {
            position: &position,
            velocity: &velocity,
            radius: &radius,
            kind: &kind,
            cell: &cell,
            id: &id,
            boundary: Boundary::Open,
        };
        let list = VerletList::build(&position, 2.5e-6, 0.1e-6, |_, _| Some(2.5e-6));
        let plate = kinds.id("P").unwrap();
        let walls: Vec<Wall<2>> = floor
            .then(|| Wall::fixed("floor", plate, Vector::<2>::new(0.0, 1.0), Vector::zeros()))
            .into_iter()
            .collect();
        let beta: Vec<Real> = kinds.iter().map(|(_, k)| k.drag).collect();
        let medium: Vec<Real> = kinds.iter().map(|(_, k)| k.medium_drag).collect();
        let fixed: Vec<bool> = kinds.iter().map(|(_, k)| k.fixed).collect();
        let drag = KindDrag { beta: &beta, medium: &medium, fixed: &fixed };
        drag_ties(&law, &table, &drag, &p, &list, &walls, 0.0).into_iter().map(|t| t == Tie::Free).collect()
    }

    /// Heights of a column of six particles 2.2 um apart (R = 0.25 um,
    /// delta = 2 um: each reaches its nearest neighbours only, and the floor
    /// reaches the first only), then a pair 40 um up.
    const COLUMN_AND_PAIR: [Real; 8] = [0.3, 2.5, 4.7, 6.9, 9.1, 11.3, 40.0, 42.2];

    #[test]
    fn anchoring_runs_along_chains_of_drag_neighbours() {
        let kinds = KindRegistry::paper();
        let c = ["C"; 8];
        let held = [false, false, false, false, false, false, true, true];
        assert_eq!(free(&COLUMN_AND_PAIR, &c, true, &kinds), held);
        // without the floor nothing holds the column either
        assert_eq!(free(&COLUMN_AND_PAIR, &c, false, &kinds), [true; 8]);
    }

    #[test]
    fn fixed_particles_and_medium_drag_anchor_and_no_drag_cuts_the_chain() {
        let last_n = |i: usize| {
            let mut k = ["C"; 8];
            k[i] = "N";
            k
        };
        // a fixed particle at the column's top holds it in place of the floor
        let fixed = with_n(|n| n.fixed = true);
        let held = [false, false, false, false, false, false, true, true];
        assert_eq!(free(&COLUMN_AND_PAIR, &last_n(5), false, &fixed), held);
        // a medium drag holds the pair above
        let medium = with_n(|n| n.medium_drag = 1e-9);
        let above = [true, true, true, true, true, true, false, false];
        assert_eq!(free(&COLUMN_AND_PAIR, &last_n(7), false, &medium), above);
        // a particle with no relative drag holds nothing beyond it (and counts no neighbour)
        let no_drag = with_n(|n| n.drag = 0.0);
        let cut = [false, false, false, true, true, true, true, true];
        assert_eq!(free(&COLUMN_AND_PAIR, &last_n(2), true, &no_drag), cut);
    }

    #[test]
    fn anchoring_follows_the_side_that_counts() {
        // 1.9 um apart at the surfaces: C (delta 2 um) counts N, N (delta 0.25 um) does not count C
        let short_n = with_n(|n| n.influence_radius = 0.25e-6);
        let height = [0.3, 2.7];
        // C on the floor; N counts no neighbour, so it is not counted either
        assert_eq!(free(&height, &["C", "N"], true, &short_n), [false, false]);
        // the pair off the floor: C counts N, and nothing holds it
        assert_eq!(free(&height, &["C", "N"], false, &short_n), [true, false]);
        // N on the floor holds C, which counts it
        assert_eq!(free(&height, &["N", "C"], true, &short_n), [false, false]);
    }
}
