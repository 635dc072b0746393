//! The exact rebuild criterion of a Verlet list with skin.
//!
//! A pair (i, j) is listed when `|x_i - x_j| < cutoff_ij + skin` at build time. It
//! can be missed later only if `disp_i + disp_j + dR_i + dR_j > skin`, where `disp`
//! is the displacement and `dR` the radius growth since the build. Rebuilding when
//! `max_i (disp_i + max(dR_i, 0)) > skin / 2` is therefore exact: no pair is missed.

use rayon::prelude::*;
use tessera_core::{Real, Vector};

use crate::CHUNK;

/// Positions and radii at the last build, and the skin.
#[derive(Clone, Debug)]
pub struct SkinTracker<const D: usize> {
    skin: Real,
    positions: Vec<Vector<D>>,
    radii: Vec<Real>,
}

impl<const D: usize> SkinTracker<D> {
    /// A tracker that asks for a build on first use.
    pub fn new(skin: Real) -> Self {
        Self { skin, positions: Vec::new(), radii: Vec::new() }
    }

    /// The skin, m.
    pub fn skin(&self) -> Real {
        self.skin
    }

    /// Records the state a list was just built from.
    pub fn record(&mut self, positions: &[Vector<D>], radii: &[Real]) {
        self.positions.clear();
        self.positions.par_extend(positions.par_iter().copied());
        self.radii.clear();
        self.radii.par_extend(radii.par_iter().copied());
    }

    /// The positions and radii recorded at the last build.
    pub fn recorded(&self) -> (&[Vector<D>], &[Real]) {
        (&self.positions, &self.radii)
    }

    /// Whether the list built at the recorded state may now miss a pair.
    pub fn needs_rebuild(&self, positions: &[Vector<D>], radii: &[Real]) -> bool {
        if positions.len() != self.positions.len() {
            return true;
        }
        let half = 0.5 * self.skin;
        positions.par_chunks(CHUNK).zip(radii.par_chunks(CHUNK)).enumerate().any(|(c, (x, r))| {
            let at_build = c * CHUNK..c * CHUNK + x.len();
            let (x0, r0) = (&self.positions[at_build.clone()], &self.radii[at_build]);
            // |dx| + grow > half, without a square root, and without a branch
            // per particle (a chunk is tested whole)
            x.iter().zip(r).zip(x0.iter().zip(r0)).fold(false, |past, ((x, r), (x0, r0))| {
                let room = half - (r - r0).max(0.0);
                past | (room < 0.0) | ((x - x0).norm_squared() > room * room)
            })
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rebuild_exactly_past_half_skin() {
        let mut t = SkinTracker::<2>::new(0.2);
        let x = vec![Vector::<2>::zeros(); 3];
        let r = vec![1.0; 3];
        assert!(t.needs_rebuild(&x, &r));
        t.record(&x, &r);
        assert!(!t.needs_rebuild(&x, &r));
        let mut moved = x.clone();
        moved[1].x = 0.099;
        assert!(!t.needs_rebuild(&moved, &r));
        moved[1].x = 0.101;
        assert!(t.needs_rebuild(&moved, &r));
        let mut grown = r.clone();
        grown[2] = 1.11;
        assert!(t.needs_rebuild(&x, &grown));
    }
}
