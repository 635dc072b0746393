//! The shape of an epithelial layer on a basement-membrane plane: each cell's
//! apical height, the attached baseline, the buckles and the detached cells
//! (the paper's Figs 10 and 11; validation case 15 of the model notes).
//!
//! - Apical height of a cell: the largest distance from the basement plane of
//!   the far side of its membrane particles (all its particles when it has no
//!   membrane kind).
//! - Baseline: the median apical height of the cells touching the basement
//!   membrane (of all cells when none does).
//! - Buckles: with the cells ordered along the layer, the runs of consecutive
//!   cells whose apical height stands more than [`BUCKLE_THRESHOLD`] above the
//!   baseline. A run is one local maximum of the apical profile above the
//!   threshold, counted robustly: noise inside a lifted run does not split it.
//! - Detached cells: cells with no basement-membrane contact.

use std::collections::BTreeMap;

use tessera_core::{KindId, Real, Vector};

use crate::{CellMeasure, ParticleView};

/// How far above the attached baseline an apical height must stand to belong
/// to a buckle, m (1 um, as validation case 15 counts them).
pub const BUCKLE_THRESHOLD: Real = 1.0e-6;

/// The layer's shape.
#[derive(Clone, Debug, PartialEq)]
pub struct LayerShape {
    /// Every cell, ordered along the layer: (cell id, position along the layer,
    /// apical height), m.
    pub apical: Vec<(u64, Real, Real)>,
    /// The attached baseline, m.
    pub baseline: Real,
    /// Buckles.
    pub buckles: usize,
    /// The largest apical height, m.
    pub max_height: Real,
    /// Cells with no basement-membrane contact.
    pub detached_cells: usize,
}

/// A unit vector along the layer: the first axis, less its part along the
/// plane normal (the second axis when the first is the normal).
fn along_layer<const D: usize>(normal: &Vector<D>) -> Vector<D> {
    for axis in 0..D {
        let mut e = Vector::<D>::zeros();
        e[axis] = 1.0;
        let t = e - normal * e.dot(normal);
        if t.norm() > 1e-6 {
            return t.normalize();
        }
    }
    Vector::<D>::zeros()
}

/// The layer shape of the cells `cells` measured in `view`, on the basement
/// plane through `point` with unit normal `normal` (towards the cells);
/// `membrane` is the outer membrane's kind. `None` when there are no cells.
///
/// ```
/// use tessera_cells::{Anatomy, Basement, ParticleView, layer_shape, measure};
/// use tessera_core::{KindId, Vector};
/// // three ring cells (12 particles of radius 0.5 um on a 2 um circle) on the
/// // floor y = 0, 10 um apart; the middle one lifted by 3 um
/// let m = KindId(0);
/// let (mut x, mut cell) = (Vec::new(), Vec::new());
/// for (k, lift) in [0.0, 3e-6, 0.0].into_iter().enumerate() {
///     for j in 0..12 {
///         let a = j as f64 * std::f64::consts::TAU / 12.0;
///         x.push(Vector::<2>::new(10e-6 * k as f64 + 2e-6 * a.cos(), 2.5e-6 + lift + 2e-6 * a.sin()));
///         cell.push(Some(k as u64));
///     }
/// }
/// let view = ParticleView { position: &x, radius: &[0.5e-6; 36], kind: &[m; 36], cell: &cell };
/// let floor = (Vector::<2>::zeros(), Vector::<2>::new(0.0, 1.0));
/// let anatomy = Anatomy { membrane: Some(m), interior: vec![], nuclear_membrane: None, nucleus: vec![] };
/// let basement = Basement { walls: vec![floor], particles: vec![] };
/// let cells = measure(&view, &anatomy, &basement, 2);
/// let shape = layer_shape(&view, &cells, Some(m), floor).unwrap();
/// assert_eq!((shape.buckles, shape.detached_cells), (1, 1));
/// // tops at 5 um (attached) and 8 um (lifted)
/// assert!((shape.baseline - 5e-6).abs() < 1e-12 && (shape.max_height - 8e-6).abs() < 1e-12);
/// ```
pub fn layer_shape<const D: usize>(
    view: &ParticleView<D>,
    cells: &[CellMeasure<D>],
    membrane: Option<KindId>,
    (point, normal): (Vector<D>, Vector<D>),
) -> Option<LayerShape> {
    if cells.is_empty() {
        return None;
    }
    let tangent = along_layer(&normal);
    // one pass: each cell's highest membrane particle and highest particle of any kind
    let mut tops: BTreeMap<u64, (Real, Real)> = BTreeMap::new();
    for i in 0..view.position.len() {
        let Some(id) = view.cell[i] else { continue };
        let top = (view.position[i] - point).dot(&normal) + view.radius[i];
        let entry = tops.entry(id).or_insert((Real::NEG_INFINITY, Real::NEG_INFINITY));
        if Some(view.kind[i]) == membrane {
            entry.0 = entry.0.max(top);
        }
        entry.1 = entry.1.max(top);
    }
    let apical_of = |id: u64| {
        let (of_membrane, of_any) = tops.get(&id).copied().unwrap_or((Real::NEG_INFINITY, Real::NEG_INFINITY));
        if of_membrane.is_finite() { of_membrane } else { of_any }
    };
    let mut apical: Vec<(u64, Real, Real)> =
        cells.iter().map(|c| (c.cell, (c.centroid - point).dot(&tangent), apical_of(c.cell))).collect();
    apical.sort_by(|a, b| a.1.total_cmp(&b.1).then(a.0.cmp(&b.0)));
    let attached: Vec<Real> = cells.iter().filter(|c| c.basement_contact > 0.0).map(|c| apical_of(c.cell)).collect();
    let mut reference = if attached.is_empty() { apical.iter().map(|a| a.2).collect() } else { attached };
    reference.sort_by(Real::total_cmp);
    let baseline = median(&reference);
    let lifted: Vec<bool> = apical.iter().map(|a| a.2 > baseline + BUCKLE_THRESHOLD).collect();
    let buckles = lifted.iter().enumerate().filter(|&(i, &up)| up && (i == 0 || !lifted[i - 1])).count();
    Some(LayerShape {
        max_height: apical.iter().map(|a| a.2).fold(Real::NEG_INFINITY, Real::max),
        detached_cells: cells.iter().filter(|c| c.basement_contact <= 0.0).count(),
        apical,
        baseline,
        buckles,
    })
}

fn median(sorted: &[Real]) -> Real {
    match sorted.len() {
        0 => 0.0,
        n if n % 2 == 1 => sorted[n / 2],
        n => 0.5 * (sorted[n / 2 - 1] + sorted[n / 2]),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Anatomy, Basement, measure};

    /// A row of ring cells (12 particles of radius 0.5 um on a 2 um circle)
    /// 10 um apart on the floor y = 0, cell k lifted so that its top stands
    /// at `tops[k]` (5 um when it rests on the floor); ids run against the
    /// order along the layer.
    fn row(tops: &[f64]) -> LayerShape {
        let m = KindId(0);
        let (mut x, mut cell) = (Vec::new(), Vec::new());
        for (k, &top) in tops.iter().enumerate() {
            for j in 0..12 {
                let a = j as f64 * std::f64::consts::TAU / 12.0;
                x.push(Vector::<2>::new(10e-6 * k as f64 + 2e-6 * a.cos(), top - 2.5e-6 + 2e-6 * a.sin()));
                cell.push(Some(100 - k as u64));
            }
        }
        let n = x.len();
        let view = ParticleView { position: &x, radius: &vec![0.5e-6; n], kind: &vec![m; n], cell: &cell };
        let floor = (Vector::<2>::zeros(), Vector::<2>::new(0.0, 1.0));
        let anatomy = Anatomy { membrane: Some(m), interior: vec![], nuclear_membrane: None, nucleus: vec![] };
        let cells = measure(&view, &anatomy, &Basement { walls: vec![floor], particles: vec![] }, 2);
        layer_shape(&view, &cells, Some(m), floor).unwrap()
    }

    #[test]
    fn runs_of_lifted_cells_are_buckles() {
        let flat = 5e-6;
        let lift = flat + 1.5e-6;
        let s = row(&[flat, lift, lift + 1e-6, flat, flat, lift, flat, lift, flat]);
        assert_eq!(s.buckles, 3);
        assert!((s.baseline - flat).abs() < 1e-15);
        // the cells are ordered along the layer, not by id
        assert!(s.apical.windows(2).all(|w| w[0].1 < w[1].1));
        assert_eq!((s.detached_cells, row(&[flat; 6]).buckles), (4, 0));
    }

    #[test]
    fn a_lift_of_at_most_the_threshold_is_no_buckle() {
        let flat = 5e-6;
        assert_eq!(row(&[flat, flat + 0.99e-6, flat]).buckles, 0);
        assert_eq!(row(&[flat, flat + 1.01e-6, flat]).buckles, 1);
    }
}
