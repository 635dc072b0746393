//! A uniform cell list, built by counting sort: over the bounding box of the
//! particles in open space, over the box itself (with wrap-around adjacency)
//! in a periodic one.

use std::ops::Range;

use rayon::prelude::*;
use tessera_core::{Boundary, Real, Vector};

/// Most cells per particle the grid allocates before it widens its cells
/// (keeps memory bounded when a few particles drift far away).
const MAX_CELLS_PER_PARTICLE: usize = 4;

/// Particles binned into cubic cells of side at least `cell_size`.
///
/// ```
/// use tessera_core::Vector;
/// use tessera_spatial::CellGrid;
/// let x: Vec<Vector<2>> = vec![[0.0, 0.0].into(), [0.5, 0.0].into(), [3.0, 3.0].into()];
/// let grid = CellGrid::build(&x, 1.0);
/// assert_eq!(grid.cell_of(&x[0]), grid.cell_of(&x[1]));
/// assert_ne!(grid.cell_of(&x[0]), grid.cell_of(&x[2]));
/// ```
#[derive(Clone, Debug)]
pub struct CellGrid<const D: usize> {
    origin: Vector<D>,
    inv_cell: [Real; D],
    dims: [usize; D],
    /// Box lengths when the grid wraps around (periodic boundary).
    periodic: Option<Vector<D>>,
    /// `cell_start[c]..cell_start[c+1]` indexes `members` for cell `c`.
    cell_start: Vec<u32>,
    members: Vec<u32>,
    /// Per particle, the linear index of its cell.
    cell_of_particle: Vec<u32>,
    /// The linear offsets of the 3^D cells of a block around a cell inside
    /// the grid on every axis, in the order of the general walk.
    interior_block: Vec<isize>,
    /// Whether the particles are in cell order (see [`Self::is_ordered`]).
    ordered: bool,
}

impl<const D: usize> CellGrid<D> {
    /// Bins `positions` (all finite) into cells of side >= `cell_size` (> 0).
    pub fn build(positions: &[Vector<D>], cell_size: Real) -> Self {
        Self::build_in(positions, cell_size, &Boundary::Open)
    }

    /// Bins `positions` within `boundary`: in a periodic box the grid covers the
    /// box (cells of side >= `cell_size`, as many as fit along each axis) and
    /// its cells wrap around.
    ///
    /// ```
    /// use tessera_core::{Boundary, Vector};
    /// use tessera_spatial::CellGrid;
    /// let b = Boundary::Periodic { origin: Vector::<2>::zeros(), lengths: Vector::<2>::new(10.0, 10.0) };
    /// let x: Vec<Vector<2>> = vec![[0.5, 5.0].into(), [9.5, 5.0].into(), [15.5, 5.0].into()];
    /// let grid = CellGrid::build_in(&x, 2.0, &b);
    /// // 15.5 lies in the box's image of 5.5
    /// assert_eq!(grid.cell_of(&x[2])[0], 2);
    /// // the first and last columns are adjacent across the boundary
    /// let mut seen = Vec::new();
    /// grid.for_each_adjacent_cell(grid.cell_of(&x[0]), |c| seen.push(c));
    /// assert!(seen.contains(&grid.linear(grid.cell_of(&x[1]))));
    /// ```
    pub fn build_in(positions: &[Vector<D>], cell_size: Real, boundary: &Boundary<D>) -> Self {
        let max_cells = (positions.len() * MAX_CELLS_PER_PARTICLE).max(64);
        let mut side = cell_size.max(Real::MIN_POSITIVE);
        let (origin, extent, periodic) = match boundary {
            Boundary::Open => {
                let (lo, hi) = bounding_box(positions);
                (lo, hi - lo, None)
            }
            Boundary::Periodic { origin, lengths } => (*origin, *lengths, Some(*lengths)),
        };
        let dims_at = |side: Real| match periodic {
            None => dims_for(&extent, side),
            Some(l) => std::array::from_fn(|d| {
                let n = (l[d] / side).floor();
                if n.is_finite() && n >= 1.0 { n as usize } else { 1 }
            }),
        };
        let mut dims = dims_at(side);
        while dims.iter().product::<usize>() > max_cells {
            side *= 2.0;
            dims = dims_at(side);
        }
        let inv_cell = std::array::from_fn(|d| match periodic {
            None => 1.0 / side,
            Some(l) => dims[d] as Real / l[d],
        });
        let mut grid = Self {
            origin,
            inv_cell,
            dims,
            periodic,
            cell_start: Vec::new(),
            members: Vec::new(),
            cell_of_particle: Vec::new(),
            interior_block: interior_block(&dims),
            ordered: false,
        };
        let n_cells = dims.iter().product::<usize>();
        let cells: Vec<u32> = positions.par_iter().map(|x| grid.linear(grid.cell_of(x)) as u32).collect();
        let mut start = vec![0u32; n_cells + 1];
        for &c in &cells {
            start[c as usize + 1] += 1;
        }
        for c in 0..n_cells {
            start[c + 1] += start[c];
        }
        let mut fill = start.clone();
        let mut members = vec![0u32; positions.len()];
        for (i, &c) in cells.iter().enumerate() {
            members[fill[c as usize] as usize] = i as u32;
            fill[c as usize] += 1;
        }
        grid.ordered = cells.par_windows(2).all(|pair| pair[0] <= pair[1]);
        grid.cell_start = start;
        grid.members = members;
        grid.cell_of_particle = cells;
        grid
    }

    /// Whether the particles lie in cell order: each cell's members are
    /// consecutive particles and the cells follow each other in their linear
    /// order (particle `k` is the `k`-th member), as after
    /// [`Self::reorder_spatially`] or on buffers sorted by it before. The
    /// members of consecutive cells are then one range of particles
    /// ([`Self::members_of_cells`]).
    #[inline]
    pub(crate) fn is_ordered(&self) -> bool {
        self.ordered
    }

    /// On an ordered grid ([`Self::is_ordered`]), calls `visit` with the
    /// particles of the block of cells around the cell `c` as runs of three
    /// consecutive cells along the last axis, in the order of the walk
    /// ([`Self::adjacent_cells`]), and returns true, where `c` lies inside
    /// the grid on every axis (the block then has no shift); returns false
    /// and visits nothing elsewhere.
    #[inline]
    pub(crate) fn interior_runs(&self, c: [usize; D], mut visit: impl FnMut(Range<usize>)) -> bool {
        if !(self.ordered && (0..D).all(|d| c[d] >= 1 && c[d] + 1 < self.dims[d])) {
            return false;
        }
        let centre = self.linear(c) as isize;
        for offsets in self.interior_block.chunks_exact(3) {
            let first = (centre + offsets[0]) as usize;
            visit(self.members_of_cells(first..first + 3));
        }
        true
    }

    /// The particles of the consecutive cells `cells` (linear indices) of an
    /// ordered grid ([`Self::is_ordered`]), as one range.
    #[inline]
    pub(crate) fn members_of_cells(&self, cells: Range<usize>) -> Range<usize> {
        debug_assert!(self.ordered);
        self.cell_start[cells.start] as usize..self.cell_start[cells.end] as usize
    }

    /// Grid coordinates of the cell holding `x` (clamped to the grid; in a
    /// periodic box, of `x`'s image in the box).
    #[inline]
    pub fn cell_of(&self, x: &Vector<D>) -> [usize; D] {
        let mut c = [0usize; D];
        for (d, slot) in c.iter_mut().enumerate() {
            let offset = match &self.periodic {
                None => x[d] - self.origin[d],
                Some(l) => {
                    // inside the box (as after a wrap) needs no division
                    let offset = x[d] - self.origin[d];
                    if (0.0..l[d]).contains(&offset) { offset } else { offset.rem_euclid(l[d]) }
                }
            };
            // truncation is the floor for f > 0 (and `floor` is a library
            // call on the baseline x86-64 target)
            let f = offset * self.inv_cell[d];
            *slot = if f <= 0.0 { 0 } else { (f as usize).min(self.dims[d] - 1) };
        }
        c
    }

    /// The separation `d = x_j - x_i` as the grid's boundary sees it (the
    /// minimum image in a periodic box).
    #[inline]
    pub fn separation(&self, d: Vector<D>) -> Vector<D> {
        match &self.periodic {
            None => d,
            Some(l) => tessera_core::boundary::minimum_image(d, l),
        }
    }

    /// The linear index of the cell particle `i` (of the positions the grid
    /// was built on, or their permutation by [`Self::reorder_spatially`]) is
    /// binned in: what `linear(cell_of(x_i))` gives, looked up.
    ///
    /// ```
    /// use tessera_core::Vector;
    /// use tessera_spatial::CellGrid;
    /// let x: Vec<Vector<2>> = vec![[3.0, 3.0].into(), [0.5, 0.0].into()];
    /// let grid = CellGrid::build(&x, 1.0);
    /// assert_eq!(grid.cell_of_particle(0), grid.linear(grid.cell_of(&x[0])));
    /// assert_eq!(grid.coordinates(grid.cell_of_particle(1)), grid.cell_of(&x[1]));
    /// ```
    #[inline]
    pub fn cell_of_particle(&self, i: usize) -> usize {
        self.cell_of_particle[i] as usize
    }

    /// The grid coordinates of the cell with linear index `linear` (the
    /// inverse of [`Self::linear`]).
    #[inline]
    pub fn coordinates(&self, linear: usize) -> [usize; D] {
        let mut c = [0usize; D];
        let mut rest = linear;
        for d in (0..D).rev() {
            c[d] = rest % self.dims[d];
            rest /= self.dims[d];
        }
        c
    }

    /// Row-major linear index of grid coordinates `c`.
    #[inline]
    pub fn linear(&self, c: [usize; D]) -> usize {
        c.iter().zip(&self.dims).fold(0, |index, (&c, &n)| index * n + c)
    }

    /// Number of cells along each axis.
    pub fn dims(&self) -> [usize; D] {
        self.dims
    }

    /// The particles in the cell with linear index `cell`, ascending.
    #[inline]
    pub fn members(&self, cell: usize) -> &[u32] {
        &self.members[self.cell_start[cell] as usize..self.cell_start[cell + 1] as usize]
    }

    /// Calls `visit` with the linear index of every cell within one cell of `c`
    /// (the 3^D block: clipped at the grid edges in open space, wrapped around
    /// in a periodic box), each cell once.
    #[inline]
    pub fn for_each_adjacent_cell(&self, c: [usize; D], mut visit: impl FnMut(usize)) {
        self.for_each_adjacent_cell_shifted(c, |cell, _| visit(cell));
    }

    /// [`Self::for_each_adjacent_cell`], with each cell the shift that takes
    /// a member's position to its image beside `c`: `-L` along an axis where
    /// the block wraps from the first cell to the last, `+L` the other way,
    /// zero elsewhere. The shift is the image only where the axis has at
    /// least three cells ([`Self::images_by_cell`]).
    #[inline]
    fn for_each_adjacent_cell_shifted(&self, c: [usize; D], mut visit: impl FnMut(usize, Vector<D>)) {
        if (0..D).all(|d| c[d] >= 1 && c[d] + 1 < self.dims[d]) {
            // inside on every axis: fixed offsets, no wrap, no shift
            let centre = self.linear(c) as isize;
            for &offset in &self.interior_block {
                visit((centre + offset) as usize, Vector::<D>::zeros());
            }
        } else {
            self.walk_block_shifted(c, visit)
        }
    }

    /// The block of [`Self::for_each_adjacent_cell_shifted`] for any cell,
    /// by walking the axes.
    fn walk_block_shifted(&self, c: [usize; D], mut visit: impl FnMut(usize, Vector<D>)) {
        // per axis, the (at most 3) distinct coordinates of the block and their shifts
        let mut axis = [[(0usize, 0.0); 3]; D];
        let mut count = [0usize; D];
        for d in 0..D {
            let n = self.dims[d];
            match self.periodic {
                Some(_) if n < 3 => {
                    count[d] = n;
                    for (k, slot) in axis[d].iter_mut().take(n).enumerate() {
                        *slot = (k, 0.0);
                    }
                }
                Some(l) => {
                    let below = if c[d] == 0 { (n - 1, -l[d]) } else { (c[d] - 1, 0.0) };
                    let above = if c[d] + 1 == n { (0, l[d]) } else { (c[d] + 1, 0.0) };
                    axis[d] = [below, (c[d], 0.0), above];
                    count[d] = 3;
                }
                None => {
                    let (lo, hi) = (c[d].saturating_sub(1), (c[d] + 1).min(n - 1));
                    count[d] = hi - lo + 1;
                    for (k, slot) in axis[d].iter_mut().take(count[d]).enumerate() {
                        *slot = (lo + k, 0.0);
                    }
                }
            }
        }
        let mut pick = [0usize; D];
        loop {
            let cell = self.linear(std::array::from_fn(|d| axis[d][pick[d]].0));
            visit(cell, Vector::<D>::from_fn(|d, _| axis[d][pick[d]].1));
            let mut d = D;
            loop {
                if d == 0 {
                    return;
                }
                d -= 1;
                if pick[d] + 1 < count[d] {
                    pick[d] += 1;
                    break;
                }
                pick[d] = 0;
            }
        }
    }

    /// The linear indices of the cells [`Self::for_each_adjacent_cell`] visits
    /// around `c`, into `out` (cleared first): particles of one cell share
    /// them, so a pass in cell order computes them once per cell.
    pub fn adjacent_cells(&self, c: [usize; D], out: &mut Vec<usize>) {
        out.clear();
        self.for_each_adjacent_cell(c, |cell| out.push(cell));
    }

    /// The cells of [`Self::adjacent_cells`] with their image shifts (see
    /// [`Self::images_by_cell`]), into `out` (cleared first).
    pub fn adjacent_cells_shifted(&self, c: [usize; D], out: &mut Vec<(usize, Vector<D>)>) {
        out.clear();
        self.for_each_adjacent_cell_shifted(c, |cell, shift| out.push((cell, shift)));
    }

    /// Whether the shifts of [`Self::adjacent_cells_shifted`] give minimum
    /// images for these positions: in open space always; in a periodic box
    /// when every axis has at least three cells (so a cell side is at most a
    /// third of the box) and every position lies inside the box, as after a
    /// wrap. A separation shorter than a cell side is then `x_j + shift - x_i`
    /// for the adjacent cell `j` lies in, with no image to search for.
    ///
    /// ```
    /// use tessera_core::{Boundary, Vector};
    /// use tessera_spatial::CellGrid;
    /// let b = Boundary::Periodic { origin: Vector::<2>::zeros(), lengths: Vector::<2>::new(10.0, 10.0) };
    /// let x: Vec<Vector<2>> = vec![[0.5, 5.0].into(), [9.5, 5.0].into()];
    /// let grid = CellGrid::build_in(&x, 2.0, &b);
    /// assert!(grid.images_by_cell(&x));
    /// let mut cells = Vec::new();
    /// grid.adjacent_cells_shifted(grid.cell_of(&x[0]), &mut cells);
    /// let beside = grid.linear(grid.cell_of(&x[1]));
    /// let (_, shift) = cells.iter().find(|(c, _)| *c == beside).unwrap();
    /// assert_eq!(x[1] + shift - x[0], Vector::<2>::new(-1.0, 0.0));
    /// // a position outside the box has no image by cell
    /// assert!(!grid.images_by_cell(&[[10.5, 5.0].into()]));
    /// ```
    pub fn images_by_cell(&self, positions: &[Vector<D>]) -> bool {
        match self.periodic {
            None => true,
            Some(l) => {
                self.dims.iter().all(|&n| n >= 3)
                    && positions.par_iter().all(|x| (0..D).all(|d| (0.0..l[d]).contains(&(x[d] - self.origin[d]))))
            }
        }
    }

    /// The permutation that sorts particles by (cell, then `key`): applied to the
    /// packed buffers it puts spatial neighbours next to each other in memory.
    /// The grid is re-labelled for the permuted buffers (its members become
    /// `0..n` in cell order), so it serves them without being built again.
    ///
    /// ```
    /// use tessera_core::Vector;
    /// use tessera_spatial::CellGrid;
    /// let x: Vec<Vector<2>> = vec![[3.0, 3.0].into(), [0.5, 0.0].into(), [0.0, 0.0].into()];
    /// let mut grid = CellGrid::build(&x, 1.0);
    /// let order = grid.reorder_spatially(&[7, 9, 8]);
    /// assert_eq!(order, vec![2, 1, 0]); // cell (0, 0) first, ids 8 then 9
    /// let permuted: Vec<_> = order.iter().map(|&o| x[o as usize]).collect();
    /// assert_eq!(grid.members(grid.linear(grid.cell_of(&permuted[0]))), &[0, 1]);
    /// ```
    pub fn reorder_spatially(&mut self, key: &[u64]) -> Vec<u32> {
        let cell_of = &self.cell_of_particle;
        // a cell's members are a run of equal cells: the runs sort in parallel
        self.members
            .par_chunk_by_mut(|&a, &b| cell_of[a as usize] == cell_of[b as usize])
            .for_each(|members| members.sort_unstable_by_key(|&i| (key[i as usize], i)));
        // the permuted particle k is the particle members[k] was, in the same cell
        let permuted_cells = self.members.par_iter().map(|&old| cell_of[old as usize]).collect();
        self.cell_of_particle = permuted_cells;
        self.ordered = true;
        std::mem::replace(&mut self.members, (0..key.len() as u32).into_par_iter().collect())
    }
}

/// The linear offsets of the block of cells around a cell that lies inside a
/// grid of `dims` on every axis: each axis in turn from below to above, the
/// first axis slowest, as [`CellGrid::for_each_adjacent_cell_shifted`] walks
/// every other block.
fn interior_block<const D: usize>(dims: &[usize; D]) -> Vec<isize> {
    // the stride of each axis in the row-major linear index
    let mut stride = [1isize; D];
    for d in (0..D.saturating_sub(1)).rev() {
        stride[d] = stride[d + 1] * dims[d + 1] as isize;
    }
    let count = 3usize.pow(D as u32);
    (0..count)
        .map(|k| {
            let mut rest = k;
            let mut offset = 0;
            for d in (0..D).rev() {
                offset += ((rest % 3) as isize - 1) * stride[d];
                rest /= 3;
            }
            offset
        })
        .collect()
}

fn bounding_box<const D: usize>(positions: &[Vector<D>]) -> (Vector<D>, Vector<D>) {
    let mut lo = Vector::<D>::repeat(Real::INFINITY);
    let mut hi = Vector::<D>::repeat(Real::NEG_INFINITY);
    for x in positions {
        lo = lo.inf(x);
        hi = hi.sup(x);
    }
    if positions.is_empty() { (Vector::zeros(), Vector::zeros()) } else { (lo, hi) }
}

fn dims_for<const D: usize>(extent: &Vector<D>, side: Real) -> [usize; D] {
    std::array::from_fn(|d| {
        let n = (extent[d] / side).floor();
        if n.is_finite() && n >= 0.0 { (n as usize).saturating_add(1) } else { 1 }
    })
}

#[cfg(test)]
mod tests {
    /// Each particle's looked-up cell is the cell its position falls in, as
    /// built and after the spatial reorder, and coordinates invert `linear`.
    #[test]
    fn looked_up_cells_are_the_cells_of_the_positions() {
        let b = Boundary::Periodic { origin: Vector::<2>::zeros(), lengths: Vector::<2>::new(7.0, 5.0) };
        let x: Vec<Vector<2>> =
            (0..200).map(|k| Vector::<2>::new((k * 37 % 70) as Real * 0.1, (k * 11 % 50) as Real * 0.1)).collect();
        let mut grid = CellGrid::build_in(&x, 1.0, &b);
        let check = |grid: &CellGrid<2>, x: &[Vector<2>]| {
            for (i, xi) in x.iter().enumerate() {
                assert_eq!(grid.cell_of_particle(i), grid.linear(grid.cell_of(xi)), "particle {i}");
                assert_eq!(grid.coordinates(grid.cell_of_particle(i)), grid.cell_of(xi));
            }
        };
        check(&grid, &x);
        let key: Vec<u64> = (0..200).rev().collect();
        let order = grid.reorder_spatially(&key);
        let permuted: Vec<Vector<2>> = order.iter().map(|&o| x[o as usize]).collect();
        check(&grid, &permuted);
    }

    /// Every cell inside a grid gets, from the fixed offsets, the block the
    /// general walk gives it, in the same order.
    #[test]
    fn interior_blocks_are_the_walked_blocks() {
        let b = Boundary::Periodic { origin: Vector::<3>::zeros(), lengths: Vector::<3>::new(5.0, 4.0, 6.0) };
        // enough particles that the grid may have a cell per unit volume
        let grid = CellGrid::build_in(&vec![Vector::<3>::zeros(); 120], 1.0, &b);
        assert_eq!(grid.dims, [5, 4, 6]);
        let mut inside = 0;
        for c in (0..5).flat_map(|x| (0..4).flat_map(move |y| (0..6).map(move |z| [x, y, z]))) {
            let (mut fast, mut walked) = (Vec::new(), Vec::new());
            grid.for_each_adjacent_cell_shifted(c, |cell, shift| fast.push((cell, shift)));
            grid.walk_block_shifted(c, |cell, shift| walked.push((cell, shift)));
            assert_eq!(fast, walked, "cell {c:?}");
            inside += usize::from((0..3).all(|d| c[d] >= 1 && c[d] + 1 < grid.dims[d]));
        }
        assert_eq!(inside, 3 * 2 * 4);
    }

    use super::*;

    #[test]
    fn adjacent_cells_cover_the_block_in_order() {
        let x: Vec<Vector<3>> =
            (0..27).map(|i| Vector::<3>::new((i % 3) as f64, ((i / 3) % 3) as f64, (i / 9) as f64)).collect();
        let grid = CellGrid::build(&x, 1.0);
        assert_eq!(grid.dims(), [3, 3, 3]);
        let mut seen = Vec::new();
        grid.for_each_adjacent_cell([1, 1, 1], |c| seen.push(c));
        assert_eq!(seen, (0..27).collect::<Vec<_>>());
        let mut corner = Vec::new();
        grid.for_each_adjacent_cell([0, 0, 0], |c| corner.push(c));
        assert_eq!(corner.len(), 8);
    }

    #[test]
    fn far_outlier_does_not_explode_memory() {
        let mut x = vec![Vector::<2>::zeros(); 10];
        x.push(Vector::<2>::new(1.0e9, 1.0e9));
        let grid = CellGrid::build(&x, 1.0);
        assert!(grid.dims().iter().product::<usize>() <= 64);
        let total: usize = (0..grid.dims().iter().product()).map(|c| grid.members(c).len()).sum();
        assert_eq!(total, 11);
    }
}
