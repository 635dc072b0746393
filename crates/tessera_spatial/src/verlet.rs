//! A full Verlet neighbour list in compressed-row form, and its brute-force reference.
//!
//! The rows are kept in the blocks of [`CHUNK`] particles the parallel build
//! makes them in, each block trimmed to its length: no block is copied into
//! one array, so a rebuild holds the new list once (plus the old one until
//! it is replaced), not twice.

use rayon::prelude::*;
use tessera_core::{Boundary, Real, Vector};

use crate::{CHUNK, CellGrid};

/// For each particle, the indices of every particle within its interaction
/// range plus the skin, ascending.
///
/// ```
/// use tessera_core::Vector;
/// use tessera_spatial::VerletList;
/// let x: Vec<Vector<2>> = vec![[0.0, 0.0].into(), [1.0, 0.0].into(), [5.0, 0.0].into()];
/// // every pair interacts up to a centre distance of 1.5, skin 0.1
/// let list = VerletList::build(&x, 1.5, 0.1, |_, _| Some(1.5));
/// assert_eq!(list.neighbours(0), &[1]);
/// assert_eq!(list.neighbours(2), &[] as &[u32]);
/// ```
#[derive(Clone, Debug, Default)]
pub struct VerletList {
    /// Per block of `CHUNK` particles, their neighbours back to back.
    blocks: Vec<Vec<u32>>,
    /// Per particle, where its neighbours end in its block.
    ends: Vec<u32>,
}

impl VerletList {
    /// Builds the list. `range(i, j)` is the centre distance below which `i` and
    /// `j` interact, or `None` when they never do (blank interaction-table cells
    /// are never listed, so the force pass never visits them). `max_range` bounds
    /// every `range`.
    pub fn build<const D: usize, F>(positions: &[Vector<D>], max_range: Real, skin: Real, range: F) -> Self
    where
        F: Fn(usize, usize) -> Option<Real> + Sync,
    {
        Self::build_in(positions, max_range, skin, &Boundary::Open, range)
    }

    /// [`Self::build`] within `boundary`: in a periodic box, distances are
    /// minimum images (each box length must be at least twice `max_range + skin`).
    pub fn build_in<const D: usize, F>(
        positions: &[Vector<D>],
        max_range: Real,
        skin: Real,
        boundary: &Boundary<D>,
        range: F,
    ) -> Self
    where
        F: Fn(usize, usize) -> Option<Real> + Sync,
    {
        let grid = CellGrid::build_in(positions, max_range + skin, boundary);
        Self::build_with_grid(&grid, positions, skin, range)
    }

    /// Builds the list on an existing grid whose cells are at least
    /// `max_range + skin` wide (distances as the grid's boundary sees them).
    pub fn build_with_grid<const D: usize, F>(grid: &CellGrid<D>, positions: &[Vector<D>], skin: Real, range: F) -> Self
    where
        F: Fn(usize, usize) -> Option<Real> + Sync,
    {
        let chunks: Vec<(Vec<u32>, Vec<u32>)> = (0..positions.len().div_ceil(CHUNK))
            .into_par_iter()
            .map(|chunk| {
                let start = chunk * CHUNK;
                let end = (start + CHUNK).min(positions.len());
                let mut ends = Vec::with_capacity(end - start);
                let mut found = Vec::new();
                for i in start..end {
                    let before = found.len();
                    for_each_neighbour(grid, positions, skin, &range, i, |j| found.push(j));
                    found[before..].sort_unstable();
                    ends.push(found.len() as u32);
                }
                found.shrink_to_fit();
                (ends, found)
            })
            .collect();
        let mut ends = Vec::with_capacity(positions.len());
        let mut blocks = Vec::with_capacity(chunks.len());
        for (block_ends, found) in chunks {
            ends.extend_from_slice(&block_ends);
            blocks.push(found);
        }
        Self { blocks, ends }
    }

    /// The number of directed (i, j) entries [`Self::build_in`] would list,
    /// counted without storing them.
    ///
    /// ```
    /// use tessera_core::{Boundary, Vector};
    /// use tessera_spatial::VerletList;
    /// let x: Vec<Vector<2>> = vec![[0.0, 0.0].into(), [1.0, 0.0].into(), [5.0, 0.0].into()];
    /// assert_eq!(VerletList::count_in(&x, 1.5, 0.1, &Boundary::Open, |_, _| Some(1.5)), 2);
    /// ```
    pub fn count_in<const D: usize, F>(
        positions: &[Vector<D>],
        max_range: Real,
        skin: Real,
        boundary: &Boundary<D>,
        range: F,
    ) -> usize
    where
        F: Fn(usize, usize) -> Option<Real> + Sync,
    {
        let grid = CellGrid::build_in(positions, max_range + skin, boundary);
        (0..positions.len())
            .into_par_iter()
            .map(|i| {
                let mut n = 0;
                for_each_neighbour(&grid, positions, skin, &range, i, |_| n += 1);
                n
            })
            .sum()
    }

    /// The neighbours of particle `i`, ascending.
    #[inline]
    pub fn neighbours(&self, i: usize) -> &[u32] {
        let start = if i.is_multiple_of(CHUNK) { 0 } else { self.ends[i - 1] as usize };
        &self.blocks[i / CHUNK][start..self.ends[i] as usize]
    }

    /// Number of particles the list was built for.
    pub fn len(&self) -> usize {
        self.ends.len()
    }

    /// Whether the list holds no particle.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Total number of directed (i, j) entries.
    pub fn entries(&self) -> usize {
        self.blocks.iter().map(Vec::len).sum()
    }
}

/// Calls `found(j)` for every `j` within `range(i, j) + skin` of particle `i`,
/// in the grid's cell order.
#[inline]
fn for_each_neighbour<const D: usize, F>(
    grid: &CellGrid<D>,
    positions: &[Vector<D>],
    skin: Real,
    range: &F,
    i: usize,
    mut found: impl FnMut(u32),
) where
    F: Fn(usize, usize) -> Option<Real>,
{
    let xi = positions[i];
    grid.for_each_adjacent_cell(grid.cell_of(&xi), |cell| {
        for &j in grid.members(cell) {
            let j_index = j as usize;
            if j_index == i {
                continue;
            }
            if let Some(r) = range(i, j_index) {
                let reach = r + skin;
                if grid.separation(positions[j_index] - xi).norm_squared() < reach * reach {
                    found(j);
                }
            }
        }
    });
}

/// The O(N^2) reference: for each `i`, every `j` with `|x_i - x_j| < range(i, j) + skin`
/// (the minimum image of `x_j - x_i` in a periodic `boundary`).
pub fn brute_force_neighbours<const D: usize>(
    positions: &[Vector<D>],
    skin: Real,
    boundary: &Boundary<D>,
    range: impl Fn(usize, usize) -> Option<Real>,
) -> Vec<Vec<u32>> {
    (0..positions.len())
        .map(|i| {
            (0..positions.len())
                .filter(|&j| {
                    let d = boundary.separation(positions[j] - positions[i]);
                    j != i && range(i, j).is_some_and(|r| d.norm_squared() < (r + skin) * (r + skin))
                })
                .map(|j| j as u32)
                .collect()
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{RngExt, SeedableRng};

    fn random_cloud<const D: usize>(n: usize, box_side: Real, seed: u64) -> (Vec<Vector<D>>, Vec<Real>) {
        let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(seed);
        let x = (0..n).map(|_| Vector::<D>::from_fn(|_, _| rng.random::<Real>() * box_side)).collect();
        let r = (0..n).map(|_| 0.1 + 0.2 * rng.random::<Real>()).collect();
        (x, r)
    }

    fn matches_brute_force<const D: usize>() {
        // open space, and a periodic box of side 6 (the cloud fills it; particles
        // also placed beyond it are binned by their image)
        let periodic = Boundary::Periodic { origin: Vector::<D>::zeros(), lengths: Vector::<D>::repeat(6.0) };
        for boundary in [Boundary::Open, periodic] {
            for (seed, skin) in [(1, 0.0), (2, 0.05), (3, 0.25)] {
                let (mut x, r) = random_cloud::<D>(600, 6.0, seed);
                if boundary.is_periodic() {
                    x[0][0] += 12.0;
                    x[1][D - 1] -= 6.0;
                }
                // kinds by index parity; odd-odd pairs are "blank" (never interact)
                let range =
                    |i: usize, j: usize| (i.is_multiple_of(2) || j.is_multiple_of(2)).then(|| r[i] + r[j] + 0.4);
                let list = VerletList::build_in(&x, 0.6 + 0.4, skin, &boundary, range);
                let reference = brute_force_neighbours(&x, skin, &boundary, range);
                for (i, expected) in reference.iter().enumerate() {
                    assert_eq!(list.neighbours(i), expected.as_slice(), "particle {i}, skin {skin}, {boundary:?}");
                }
            }
        }
    }

    #[test]
    fn list_matches_brute_force_2d() {
        matches_brute_force::<2>();
    }

    #[test]
    fn list_matches_brute_force_3d() {
        matches_brute_force::<3>();
    }
}
