//! A uniform cell list over the bounding box of the particles, built by counting sort.

use tessera_core::{Real, Vector};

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
    inv_cell: Real,
    dims: [usize; D],
    /// `cell_start[c]..cell_start[c+1]` indexes `members` for cell `c`.
    cell_start: Vec<u32>,
    members: Vec<u32>,
}

impl<const D: usize> CellGrid<D> {
    /// Bins `positions` (all finite) into cells of side >= `cell_size` (> 0).
    pub fn build(positions: &[Vector<D>], cell_size: Real) -> Self {
        let (lo, hi) = bounding_box(positions);
        let extent = hi - lo;
        let mut side = cell_size.max(Real::MIN_POSITIVE);
        let max_cells = (positions.len() * MAX_CELLS_PER_PARTICLE).max(64);
        let mut dims = dims_for(&extent, side);
        while dims.iter().product::<usize>() > max_cells {
            side *= 2.0;
            dims = dims_for(&extent, side);
        }
        let mut grid = Self { origin: lo, inv_cell: 1.0 / side, dims, cell_start: Vec::new(), members: Vec::new() };
        let n_cells = dims.iter().product::<usize>();
        let cells: Vec<usize> = positions.iter().map(|x| grid.linear(grid.cell_of(x))).collect();
        let mut start = vec![0u32; n_cells + 1];
        for &c in &cells {
            start[c + 1] += 1;
        }
        for c in 0..n_cells {
            start[c + 1] += start[c];
        }
        let mut fill = start.clone();
        let mut members = vec![0u32; positions.len()];
        for (i, &c) in cells.iter().enumerate() {
            members[fill[c] as usize] = i as u32;
            fill[c] += 1;
        }
        grid.cell_start = start;
        grid.members = members;
        grid
    }

    /// Grid coordinates of the cell holding `x` (clamped to the grid).
    #[inline]
    pub fn cell_of(&self, x: &Vector<D>) -> [usize; D] {
        let mut c = [0usize; D];
        for (d, slot) in c.iter_mut().enumerate() {
            let f = ((x[d] - self.origin[d]) * self.inv_cell).floor();
            *slot = if f <= 0.0 { 0 } else { (f as usize).min(self.dims[d] - 1) };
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
    /// (the 3^D block, clipped at the grid edges), in ascending linear order.
    #[inline]
    pub fn for_each_adjacent_cell(&self, c: [usize; D], mut visit: impl FnMut(usize)) {
        let lo: [usize; D] = std::array::from_fn(|d| c[d].saturating_sub(1));
        let hi: [usize; D] = std::array::from_fn(|d| (c[d] + 1).min(self.dims[d] - 1));
        let mut cur = lo;
        loop {
            visit(self.linear(cur));
            let mut d = D;
            loop {
                if d == 0 {
                    return;
                }
                d -= 1;
                if cur[d] < hi[d] {
                    cur[d] += 1;
                    break;
                }
                cur[d] = lo[d];
            }
        }
    }

    /// The permutation that sorts particles by (cell, then `key`): applied to the
    /// packed buffers it puts spatial neighbours next to each other in memory.
    pub fn spatial_order(&self, positions: &[Vector<D>], key: &[u64]) -> Vec<u32> {
        let mut order: Vec<(usize, u64, u32)> =
            positions.iter().enumerate().map(|(i, x)| (self.linear(self.cell_of(x)), key[i], i as u32)).collect();
        order.sort_unstable();
        order.into_iter().map(|(_, _, i)| i).collect()
    }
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
