//! A half Verlet neighbour list in compressed-row form, its full (two-sided)
//! view, and the brute-force reference.
//!
//! Each pair is stored once, in the row of the particle for which it is
//! *forward*: the partner follows it in cyclic index order, at most half way
//! round. On spatially sorted buffers a particle's forward partners lie within
//! a short index window ([`VerletList::forward_span`]), which is what lets
//! [`crate::for_each_pair`] scatter to both particles of a pair in parallel.
//!
//! The rows are kept in the blocks of [`CHUNK`] particles the parallel build
//! makes them in, each block trimmed to its length: no block is copied into
//! one array, so a rebuild holds the new list once (plus the old one until
//! it is replaced), not twice.

use std::ops::Range;
use std::sync::OnceLock;

use rayon::prelude::*;
use tessera_core::{Boundary, Real, Vector};
use wide::f64x4 as Lanes;

use crate::{CHUNK, CellGrid};

/// Every pair of particles within their interaction range plus the skin,
/// each listed once, in the row of the particle it is forward for (see
/// [`Self::forward`]).
///
/// ```
/// use tessera_core::Vector;
/// use tessera_spatial::VerletList;
/// let x: Vec<Vector<2>> = vec![[0.0, 0.0].into(), [1.0, 0.0].into(), [5.0, 0.0].into()];
/// // every pair interacts up to a centre distance of 1.5, skin 0.1
/// let list = VerletList::build(&x, 1.5, 0.1, |_, _| Some(1.5));
/// assert_eq!(list.forward(0), &[1]);
/// assert_eq!(list.pairs(), 1);
/// assert_eq!(list.full().neighbours(1), &[0]);
/// ```
#[derive(Clone, Debug, Default)]
pub struct VerletList {
    /// Per block of `CHUNK` particles, their neighbours back to back.
    blocks: Vec<Vec<u32>>,
    /// Per particle, where its neighbours end in its block.
    ends: Vec<u32>,
    /// One more than the largest cyclic index gap of a forward pair (see
    /// [`Self::forward`]).
    forward_span: usize,
    /// Per particle, whether any of its forward separations crossed a face
    /// of a periodic box when the list was built (see [`Self::crosses_face`]).
    crosses: Vec<bool>,
    /// Both sides of every pair, made on first request.
    full: OnceLock<FullNeighbours>,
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
        Self::build_on_grid(grid, positions, skin, range, grid.is_ordered())
    }

    /// [`Self::build_with_grid`], searching runs of consecutive cells where
    /// `in_runs` (which needs an ordered grid, [`CellGrid::is_ordered`]) and
    /// cell by cell otherwise. Both give the same rows, in the same order.
    fn build_on_grid<const D: usize, F>(
        grid: &CellGrid<D>,
        positions: &[Vector<D>],
        skin: Real,
        range: F,
        in_runs: bool,
    ) -> Self
    where
        F: Fn(usize, usize) -> Option<Real> + Sync,
    {
        let n = positions.len();
        let search = Search { grid, positions, skin, by_cell: grid.images_by_cell(positions) };
        let in_runs = in_runs && search.by_cell;
        let chunks: Vec<BlockRows> = (0..n.div_ceil(CHUNK))
            .into_par_iter()
            .map(|chunk| {
                let start = chunk * CHUNK;
                let end = (start + CHUNK).min(n);
                let mut ends = Vec::with_capacity(end - start);
                let mut crosses = Vec::with_capacity(end - start);
                let mut found = Vec::new();
                let mut span = 1;
                let mut cells = AdjacentCells::default();
                for i in start..end {
                    let reach = forward_reach(n, i);
                    let row_start = found.len();
                    let crossed = if in_runs {
                        search.forward_in_runs(&range, i, reach, cells.runs_around(grid, i), &mut found)
                    } else {
                        let mut crossed = false;
                        let forward = |j: usize| (1..=reach).contains(&cyclic_gap(n, i, j));
                        // from a cell's first and last members (ascending): all in
                        // i's forward window, none (skip the cell), or some
                        let may_hold = |first: usize, last: usize| {
                            if (first > i && last <= i + reach) || (i + reach >= n && last <= i + reach - n) {
                                Members::All
                            } else if (last > i && first <= i + reach) || (i + reach >= n && first <= i + reach - n) {
                                Members::Some
                            } else {
                                Members::None
                            }
                        };
                        let add = |j: u32, imaged: bool| {
                            crossed |= imaged;
                            found.push(j)
                        };
                        search.neighbours(&range, i, cells.around(grid, i), may_hold, forward, add);
                        crossed
                    };
                    for &j in &found[row_start..] {
                        span = span.max(cyclic_gap(n, i, j as usize) + 1);
                    }
                    ends.push(found.len() as u32);
                    crosses.push(crossed);
                }
                found.shrink_to_fit();
                BlockRows { ends, found, crosses, span }
            })
            .collect();
        let mut ends = Vec::with_capacity(n);
        let mut crosses = Vec::with_capacity(n);
        let mut blocks = Vec::with_capacity(chunks.len());
        let mut forward_span = 1;
        for block in chunks {
            ends.extend_from_slice(&block.ends);
            crosses.extend_from_slice(&block.crosses);
            blocks.push(block.found);
            forward_span = forward_span.max(block.span);
        }
        Self { blocks, ends, forward_span, crosses, full: OnceLock::new() }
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
        let search = Search { grid: &grid, positions, skin, by_cell: grid.images_by_cell(positions) };
        (0..positions.len())
            .into_par_iter()
            .map_init(AdjacentCells::default, |cells, i| {
                let mut n = 0;
                let adjacent = cells.around(&grid, i);
                search.neighbours(&range, i, adjacent, |_, _| Members::Some, |j| j != i, |_, _| n += 1);
                n
            })
            .sum()
    }

    /// The partners of particle `i` for which the pair is forward (`j - i`
    /// mod n in `1..=n/2`, the pair half way round belonging to the particle
    /// in the first half), in the grid's cell order (fixed by the positions
    /// alone). Every listed pair is in exactly one row.
    ///
    /// ```
    /// use tessera_core::Vector;
    /// use tessera_spatial::VerletList;
    /// let x: Vec<Vector<2>> = (0..4).map(|k| [k as f64 * 0.1, 0.0].into()).collect();
    /// let list = VerletList::build(&x, 1.0, 0.0, |_, _| Some(1.0));
    /// // the six pairs (0,1) (0,2) (1,2) (1,3) (2,3) (3,0), each once
    /// let rows: Vec<Vec<u32>> = (0..4).map(|i| {
    ///     let mut row = list.forward(i).to_vec();
    ///     row.sort();
    ///     row
    /// }).collect();
    /// assert_eq!(rows, vec![vec![1, 2], vec![2, 3], vec![3], vec![0]]);
    /// assert_eq!(list.forward_span(), 3);
    /// ```
    #[inline]
    pub fn forward(&self, i: usize) -> &[u32] {
        let start = if i.is_multiple_of(CHUNK) { 0 } else { self.ends[i - 1] as usize };
        &self.blocks[i / CHUNK][start..self.ends[i] as usize]
    }

    /// One more than the largest cyclic gap `j - i` (mod n) of any forward
    /// pair: particle `i`'s forward neighbours all lie in `i + 1 .. i + span`
    /// (mod n), so passes over index windows of that width never collide.
    pub fn forward_span(&self) -> usize {
        self.forward_span
    }

    /// Whether any forward separation of particle `i` crossed a face of a
    /// periodic box when the list was built, so that its row needs minimum
    /// images. Positions are wrapped only when the list is rebuilt, so a row
    /// that crossed no face then is made of plain differences until the next
    /// rebuild. Past the end, and in open space, false.
    ///
    /// ```
    /// use tessera_core::{Boundary, Vector};
    /// use tessera_spatial::VerletList;
    /// let b = Boundary::Periodic { origin: Vector::<2>::zeros(), lengths: Vector::<2>::new(10.0, 10.0) };
    /// let x: Vec<Vector<2>> = vec![[0.5, 5.0].into(), [5.0, 5.0].into(), [9.5, 5.0].into()];
    /// let list = VerletList::build_in(&x, 1.5, 0.1, &b, |_, _| Some(1.5));
    /// // 0 and 2 are 1.0 apart across the face at x = 0
    /// assert_eq!(list.pairs(), 1);
    /// let row = (0..3).find(|&i| !list.forward(i).is_empty()).unwrap();
    /// assert!(list.crosses_face(row));
    /// assert!(!list.crosses_face(1));
    /// ```
    #[inline]
    pub fn crosses_face(&self, i: usize) -> bool {
        self.crosses.get(i).copied().unwrap_or(false)
    }

    /// Number of particles the list was built for.
    pub fn len(&self) -> usize {
        self.ends.len()
    }

    /// Whether the list holds no particle.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Number of listed pairs (each once).
    pub fn pairs(&self) -> usize {
        self.blocks.iter().map(Vec::len).sum()
    }

    /// Both sides of every pair: each particle's row holds all its listed
    /// neighbours, ascending (for readers that ask about one particle, such as
    /// sensing; the passes over pairs never need it). Made on the first call
    /// and kept with the list.
    pub fn full(&self) -> &FullNeighbours {
        self.full.get_or_init(|| self.transpose())
    }

    fn transpose(&self) -> FullNeighbours {
        let n = self.len();
        let mut start = vec![0u32; n + 1];
        for i in 0..n {
            for &j in self.forward(i) {
                start[i + 1] += 1;
                start[j as usize + 1] += 1;
            }
        }
        for i in 0..n {
            start[i + 1] += start[i];
        }
        let mut fill = start.clone();
        let mut entries = vec![0u32; start[n] as usize];
        for i in 0..n {
            for &j in self.forward(i) {
                for (row, other) in [(i, j), (j as usize, i as u32)] {
                    entries[fill[row] as usize] = other;
                    fill[row] += 1;
                }
            }
        }
        for i in 0..n {
            entries[start[i] as usize..start[i + 1] as usize].sort_unstable();
        }
        FullNeighbours { start, entries }
    }
}

/// Every particle's listed neighbours, both sides of each pair of a
/// [`VerletList`], in compressed rows.
#[derive(Clone, Debug, Default)]
pub struct FullNeighbours {
    start: Vec<u32>,
    entries: Vec<u32>,
}

impl FullNeighbours {
    /// The listed neighbours of particle `i`, ascending; empty past the end.
    pub fn neighbours(&self, i: usize) -> &[u32] {
        match (self.start.get(i), self.start.get(i + 1)) {
            (Some(&a), Some(&b)) => &self.entries[a as usize..b as usize],
            _ => &[],
        }
    }
}

/// The rows of one block of `CHUNK` particles, as the parallel build makes them.
struct BlockRows {
    /// Per particle, where its neighbours end in `found`.
    ends: Vec<u32>,
    /// The block's neighbours back to back.
    found: Vec<u32>,
    /// Per particle, whether a forward separation crossed a face.
    crosses: Vec<bool>,
    /// The block's largest forward gap, plus one.
    span: usize,
}

/// Candidates [`Search::scan_range`] tests side by side.
const LANES: usize = 4;

/// How far round the index cycle particle `i` of `n` owns its pairs: gaps
/// `1..=reach` are forward. With n even, the pair half way round belongs to
/// the particle in the first half.
#[inline]
fn forward_reach(n: usize, i: usize) -> usize {
    if n.is_multiple_of(2) && i >= n / 2 { (n / 2).saturating_sub(1) } else { n / 2 }
}

/// `j - i` modulo `n` (both below `n`).
#[inline]
fn cyclic_gap(n: usize, i: usize, j: usize) -> usize {
    if j >= i { j - i } else { j + n - i }
}

/// The cells adjacent to the last cell asked about, with their image shifts
/// ([`CellGrid::adjacent_cells_shifted`]), kept while consecutive particles
/// (sorted by cell) ask about the same one; or, on an ordered grid, the
/// particles they hold as runs.
#[derive(Default)]
struct AdjacentCells<const D: usize> {
    /// The cell `adjacent` is of.
    cell: Option<usize>,
    adjacent: Vec<(usize, Vector<D>)>,
    /// The cell `runs` is of.
    runs_cell: Option<usize>,
    /// The adjacent cells in the same order, each run of consecutive cells
    /// with one shift merged into the range of particles they hold.
    runs: Vec<(Range<usize>, Vector<D>)>,
}

impl<const D: usize> AdjacentCells<D> {
    /// The cells adjacent to particle `i`'s cell.
    fn around(&mut self, grid: &CellGrid<D>, i: usize) -> &[(usize, Vector<D>)] {
        let linear = grid.cell_of_particle(i);
        if self.cell != Some(linear) {
            grid.adjacent_cells_shifted(grid.coordinates(linear), &mut self.adjacent);
            self.cell = Some(linear);
        }
        &self.adjacent
    }

    /// The runs of particles in the cells adjacent to particle `i`'s cell,
    /// on an ordered grid ([`CellGrid::is_ordered`]): the particles of
    /// [`Self::around`], in its order.
    fn runs_around(&mut self, grid: &CellGrid<D>, i: usize) -> &[(Range<usize>, Vector<D>)] {
        let linear = grid.cell_of_particle(i);
        if self.runs_cell == Some(linear) {
            return &self.runs;
        }
        self.runs_cell = Some(linear);
        self.runs.clear();
        if grid.interior_runs(grid.coordinates(linear), |run| self.runs.push((run, Vector::<D>::zeros()))) {
            return &self.runs;
        }
        self.around(grid, i);
        let mut open: Option<(Range<usize>, Vector<D>)> = None;
        for &(cell, shift) in &self.adjacent {
            match &mut open {
                Some((cells, run_shift)) if cells.end == cell && *run_shift == shift => cells.end += 1,
                _ => {
                    if let Some((cells, run_shift)) = open.replace((cell..cell + 1, shift)) {
                        self.runs.push((grid.members_of_cells(cells), run_shift));
                    }
                }
            }
        }
        if let Some((cells, run_shift)) = open {
            self.runs.push((grid.members_of_cells(cells), run_shift));
        }
        &self.runs
    }
}

/// Which members of a cell can pass a row's `keep` test
/// ([`Search::neighbours`]), as told by the cell's first and last member.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Members {
    /// None: the cell is skipped.
    None,
    /// Some: each member is tested.
    Some,
    /// All: no member is tested.
    All,
}

/// The search for one particle's neighbours on a grid.
struct Search<'a, const D: usize> {
    grid: &'a CellGrid<D>,
    positions: &'a [Vector<D>],
    skin: Real,
    /// Whether each adjacent cell's shift gives the minimum image
    /// ([`CellGrid::images_by_cell`]); otherwise every separation searches
    /// for its image.
    by_cell: bool,
}

impl<const D: usize> Search<'_, D> {
    /// Calls `found(j, imaged)` for every `j` in the `adjacent` cells of particle
    /// `i`'s cell that passes `keep` (tested first: it is the cheaper test)
    /// and lies within `range(i, j) + skin` of `i`, in the grid's cell order;
    /// `imaged` says whether the separation is an image across a face.
    /// `may_hold(first, last)`, given a cell's first and last (smallest and
    /// largest) member, says whether none, some or all of its members pass
    /// `keep`: a cell of none is skipped whole, and the members of a cell of
    /// all are not tested one by one.
    #[inline]
    fn neighbours<F>(
        &self,
        range: &F,
        i: usize,
        adjacent: &[(usize, Vector<D>)],
        may_hold: impl Fn(usize, usize) -> Members,
        keep: impl Fn(usize) -> bool,
        mut found: impl FnMut(u32, bool),
    ) where
        F: Fn(usize, usize) -> Option<Real>,
    {
        let xi = self.positions[i];
        for &(cell, shift) in adjacent {
            let members = self.grid.members(cell);
            let (Some(&first), Some(&last)) = (members.first(), members.last()) else {
                continue;
            };
            match may_hold(first as usize, last as usize) {
                Members::None => {}
                Members::Some => self.cell_members(range, i, &xi, members, shift, &keep, &mut found),
                Members::All => self.cell_members(range, i, &xi, members, shift, &|_| true, &mut found),
            }
        }
    }

    /// [`Self::neighbours`] on an ordered grid for a list build: pushes onto
    /// `found` every forward partner `j` of `i` (cyclic gap `1..=reach`) in
    /// the `runs` of particles around `i`'s cell ([`AdjacentCells::runs_around`])
    /// within `range(i, j) + skin`, in the same order, and tells whether any
    /// of them is an image across a face. A run's forward partners are at
    /// most two ranges, found from its ends: no member is tested for being
    /// forward.
    #[inline]
    fn forward_in_runs<F>(
        &self,
        range: &F,
        i: usize,
        reach: usize,
        runs: &[(Range<usize>, Vector<D>)],
        found: &mut Vec<u32>,
    ) -> bool
    where
        F: Fn(usize, usize) -> Option<Real>,
    {
        let n = self.positions.len();
        let xi = self.positions[i];
        // the forward window is i + 1 .. window_end, cyclically
        let window_end = i + reach + 1;
        let mut crossed = false;
        for (run, shift) in runs {
            let before = found.len();
            if window_end > n {
                // the part wrapped round to the start, below i: first, as members ascend
                let wrapped = run.start..run.end.min(window_end - n);
                self.scan_range(range, i, &xi, wrapped, shift, found);
            }
            let ahead = run.start.max(i + 1)..run.end.min(window_end);
            self.scan_range(range, i, &xi, ahead, shift, found);
            crossed |= found.len() > before && *shift != Vector::<D>::zeros();
        }
        crossed
    }

    /// The particles `candidates` of [`Self::forward_in_runs`], by the
    /// operations of [`Self::scan`], so that the two give the same list:
    /// [`LANES`] candidates at a time, their squared distances side by side
    /// (a pair that never interacts has a reach of NaN, which no distance is
    /// within), the last few one by one.
    #[inline(always)]
    fn scan_range<F>(
        &self,
        range: &F,
        i: usize,
        xi: &Vector<D>,
        candidates: Range<usize>,
        shift: &Vector<D>,
        found: &mut Vec<u32>,
    ) where
        F: Fn(usize, usize) -> Option<Real>,
    {
        let lanes_end = candidates.start + (candidates.len() / LANES) * LANES;
        for first in (candidates.start..lanes_end).step_by(LANES) {
            let reach =
                Lanes::from_array(std::array::from_fn(|l| range(i, first + l).map_or(Real::NAN, |r| r + self.skin)));
            let r2 = (0..D).fold(Lanes::ZERO, |r2, k| {
                let x = Lanes::from_array(std::array::from_fn(|l| self.positions[first + l][k]));
                let d = (x - Lanes::splat(xi[k])) + Lanes::splat(shift[k]);
                r2 + d * d
            });
            let mut within = r2.simd_lt(reach * reach).to_bitmask();
            while within != 0 {
                found.push((first + within.trailing_zeros() as usize) as u32);
                within &= within - 1;
            }
        }
        for j in lanes_end..candidates.end {
            let Some(r) = range(i, j) else {
                continue;
            };
            let d = (self.positions[j] - xi) + shift;
            let reach = r + self.skin;
            if d.norm_squared() < reach * reach {
                found.push(j as u32);
            }
        }
    }

    /// One adjacent cell of [`Self::neighbours`], with its `shift`: one loop
    /// per way of imaging.
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    fn cell_members<F>(
        &self,
        range: &F,
        i: usize,
        xi: &Vector<D>,
        members: &[u32],
        shift: Vector<D>,
        keep: &impl Fn(usize) -> bool,
        found: &mut impl FnMut(u32, bool),
    ) where
        F: Fn(usize, usize) -> Option<Real>,
    {
        if self.by_cell {
            let shifted = shift != Vector::<D>::zeros();
            self.scan(range, i, xi, members, keep, |plain| (plain + shift, shifted), found);
        } else {
            let image = |plain: Vector<D>| {
                let d = self.grid.separation(plain);
                (d, d != plain)
            };
            self.scan(range, i, xi, members, keep, image, found);
        }
    }

    /// The members of one cell for [`Self::neighbours`]: `image` maps a plain
    /// difference to the separation and whether it is an image.
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    fn scan<F>(
        &self,
        range: &F,
        i: usize,
        xi: &Vector<D>,
        members: &[u32],
        keep: &impl Fn(usize) -> bool,
        image: impl Fn(Vector<D>) -> (Vector<D>, bool),
        found: &mut impl FnMut(u32, bool),
    ) where
        F: Fn(usize, usize) -> Option<Real>,
    {
        for &j in members {
            let j_index = j as usize;
            if !keep(j_index) {
                continue;
            }
            let Some(r) = range(i, j_index) else {
                continue;
            };
            let (d, imaged) = image(self.positions[j_index] - xi);
            let reach = r + self.skin;
            if d.norm_squared() < reach * reach {
                found(j, imaged);
            }
        }
    }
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
                let full = list.full();
                for (i, expected) in reference.iter().enumerate() {
                    assert_eq!(full.neighbours(i), expected.as_slice(), "particle {i}, skin {skin}, {boundary:?}");
                }
                // each pair once, within the forward span
                assert_eq!(2 * list.pairs(), reference.iter().map(Vec::len).sum::<usize>());
                for i in 0..x.len() {
                    for &j in list.forward(i) {
                        let gap = (j as usize + x.len() - i) % x.len();
                        assert!(gap >= 1 && gap < list.forward_span() && gap <= x.len() / 2, "pair ({i}, {j})");
                    }
                }
            }
        }
    }

    /// On buffers in cell order, the search by runs of cells gives the rows
    /// of the search cell by cell, in the same order, with the same marks.
    fn runs_give_the_rows_of_cells<const D: usize>() {
        let periodic = Boundary::Periodic { origin: Vector::<D>::zeros(), lengths: Vector::<D>::repeat(6.0) };
        for boundary in [Boundary::Open, periodic] {
            for (seed, skin) in [(4, 0.0), (5, 0.05), (6, 0.25)] {
                let (x, r) = random_cloud::<D>(900, 6.0, seed);
                let mut grid = CellGrid::build_in(&x, 0.6 + 0.4 + skin, &boundary);
                let ids: Vec<u64> = (0..x.len() as u64).rev().collect();
                let order = grid.reorder_spatially(&ids);
                let x: Vec<Vector<D>> = order.iter().map(|&o| x[o as usize]).collect();
                let r: Vec<Real> = order.iter().map(|&o| r[o as usize]).collect();
                assert!(grid.is_ordered() && CellGrid::build_in(&x, 0.6 + 0.4 + skin, &boundary).is_ordered());
                let range =
                    |i: usize, j: usize| (i.is_multiple_of(3) || j.is_multiple_of(2)).then(|| r[i] + r[j] + 0.4);
                let by_runs = VerletList::build_on_grid(&grid, &x, skin, range, true);
                let by_cells = VerletList::build_on_grid(&grid, &x, skin, range, false);
                assert!(by_cells.pairs() > x.len(), "a cloud dense enough to test");
                for i in 0..x.len() {
                    assert_eq!(by_runs.forward(i), by_cells.forward(i), "particle {i}, skin {skin}, {boundary:?}");
                    assert_eq!(by_runs.crosses_face(i), by_cells.crosses_face(i), "particle {i}");
                }
                assert_eq!(by_runs.forward_span(), by_cells.forward_span());
            }
        }
    }

    #[test]
    fn runs_give_the_rows_of_cells_2d() {
        runs_give_the_rows_of_cells::<2>();
    }

    #[test]
    fn runs_give_the_rows_of_cells_3d() {
        runs_give_the_rows_of_cells::<3>();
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
