//! Per-cell measurements of one state.
//!
//! - Membrane outline: in 2D the polygon of the membrane particles' centres,
//!   ordered by angle about their centroid (exact for star-shaped cells, which
//!   the paper's cells are); in 3D the membrane is read radially: a particle is
//!   inside when it is nearer the centroid than the membrane particle in the
//!   nearest direction, and the volume is that of the sphere of the membrane's
//!   mean radius (an estimate until shells are triangulated).
//! - Aspect ratio: sqrt(largest / smallest eigenvalue) of the membrane's
//!   gyration tensor (1 for a circle or sphere; the ratio of the axes of an
//!   ellipse).
//! - Height: the extent of the cell's particle surfaces along the last axis
//!   (y in 2D, z in 3D).
//! - Basement-membrane contact: the membrane particles within one radius of a
//!   basement membrane (a wall or particles of its kind), times the membrane
//!   length (2D, m) or area (3D, m^2) per membrane particle.

use std::collections::BTreeMap;

use tessera_core::{KindId, KindRegistry, Real, Vector};

/// Which kinds bound which compartments.
#[derive(Clone, Debug, PartialEq)]
pub struct Anatomy {
    /// The outer membrane's kind (the paper's M).
    pub membrane: Option<KindId>,
    /// The kinds that belong inside the outer membrane (C).
    pub interior: Vec<KindId>,
    /// The nuclear membrane's kind (NM).
    pub nuclear_membrane: Option<KindId>,
    /// The kinds that belong inside the nuclear membrane (N).
    pub nucleus: Vec<KindId>,
}

impl Anatomy {
    /// The paper's anatomy (M around C, NM around N), for the kinds a registry has.
    ///
    /// ```
    /// use tessera_cells::Anatomy;
    /// let kinds = tessera_core::KindRegistry::paper();
    /// let a = Anatomy::paper(&kinds);
    /// assert_eq!(a.membrane, kinds.id("M"));
    /// assert_eq!(a.nucleus, vec![kinds.id("N").unwrap()]);
    /// ```
    pub fn paper(kinds: &KindRegistry) -> Self {
        Self {
            membrane: kinds.id("M"),
            interior: kinds.id("C").into_iter().collect(),
            nuclear_membrane: kinds.id("NM"),
            nucleus: kinds.id("N").into_iter().collect(),
        }
    }
}

/// The basement membranes of a state.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Basement<const D: usize> {
    /// Planes: a point and the unit normal.
    pub walls: Vec<(Vector<D>, Vector<D>)>,
    /// Particles: centre and radius.
    pub particles: Vec<(Vector<D>, Real)>,
}

impl<const D: usize> Basement<D> {
    /// The basement membranes of a state: the walls (kind, a point, the unit
    /// normal) and the particles of kind `bm`; none without a `bm` kind.
    pub fn of_kind(
        bm: Option<KindId>,
        walls: impl IntoIterator<Item = (KindId, Vector<D>, Vector<D>)>,
        view: &ParticleView<D>,
    ) -> Self {
        let Some(bm) = bm else { return Self::default() };
        Self {
            walls: walls.into_iter().filter(|w| w.0 == bm).map(|(_, point, normal)| (point, normal)).collect(),
            particles: (0..view.kind.len())
                .filter(|&i| view.kind[i] == bm)
                .map(|i| (view.position[i], view.radius[i]))
                .collect(),
        }
    }
}

/// Measures every cell of a state with the paper's anatomy (M around C, NM
/// around N), the walls and particles of kind `BM` being basement membranes.
///
/// ```
/// use tessera_cells::{ParticleView, measure_paper};
/// use tessera_core::{KindRegistry, Vector};
/// let kinds = KindRegistry::paper();
/// let c = kinds.id("C").unwrap();
/// let x = [Vector::<2>::zeros()];
/// let view = ParticleView { position: &x, radius: &[0.25e-6], kind: &[c], cell: &[Some(3)] };
/// let cells = measure_paper(&view, &kinds, []);
/// assert_eq!(cells[0].cell, 3);
/// ```
pub fn measure_paper<const D: usize>(
    view: &ParticleView<D>,
    kinds: &KindRegistry,
    walls: impl IntoIterator<Item = (KindId, Vector<D>, Vector<D>)>,
) -> Vec<CellMeasure<D>> {
    let basement = Basement::of_kind(kinds.id("BM"), walls, view);
    measure(view, &Anatomy::paper(kinds), &basement, D)
}

/// The particles of a state, as parallel slices.
#[derive(Clone, Copy, Debug)]
pub struct ParticleView<'a, const D: usize> {
    /// Centres, m.
    pub position: &'a [Vector<D>],
    /// Radii, m.
    pub radius: &'a [Real],
    /// Kinds.
    pub kind: &'a [KindId],
    /// Cells (None: in no cell).
    pub cell: &'a [Option<u64>],
}

/// The measurements of one cell.
#[derive(Clone, Debug, PartialEq)]
pub struct CellMeasure<const D: usize> {
    /// Cell id.
    pub cell: u64,
    /// Particles by kind.
    pub count: BTreeMap<KindId, usize>,
    /// Mean position of the cell's particles, m.
    pub centroid: Vector<D>,
    /// Area inside the membrane (2D, m^2) or its volume estimate (3D, m^3).
    pub size: Real,
    /// Aspect ratio of the membrane (>= 1).
    pub aspect_ratio: Real,
    /// Extent along the last axis, m.
    pub height: Real,
    /// Extent along the first axis, m: with `height`, the cell's shape in a
    /// layer (height over width above 1: columnar; below 1: squamous).
    pub width: Real,
    /// Contact with a basement membrane: length (2D, m) or area (3D, m^2).
    pub basement_contact: Real,
    /// Compartment particles outside their membrane.
    pub seepage: usize,
    /// Mean distance between neighbouring membrane particles, m (2D: perimeter
    /// over count; 3D: the spacing of a hexagonal covering of the membrane's
    /// sphere); 0 without a membrane. Over twice the membrane radius, the
    /// membrane is stretched: its tension.
    pub membrane_spacing: Real,
    /// Membrane strain: the spacing over the membrane particles' mean diameter,
    /// less 1 (0 at touching, > 0 stretched, < 0 compressed; 0 without a
    /// membrane). The paper stops growth at a membrane-tension threshold; with
    /// the ring's pair law the tension is a function of this strain.
    pub membrane_strain: Real,
}

/// An outline of one membrane, for inside tests and sizes.
struct Outline<const D: usize> {
    centre: Vector<D>,
    /// Membrane centres, ordered by angle in 2D.
    points: Vec<Vector<D>>,
    /// 3D: each membrane particle's unit direction from the centre and its
    /// distance, computed once for the inside tests.
    directions: Vec<(Vector<D>, Real)>,
}

impl<const D: usize> Outline<D> {
    fn new(mut points: Vec<Vector<D>>) -> Option<Self> {
        if points.len() < D + 1 {
            return None;
        }
        let centre = points.iter().fold(Vector::<D>::zeros(), |a, p| a + p) / points.len() as Real;
        if D == 2 {
            points.sort_by(|a, b| {
                let (da, db) = (a - centre, b - centre);
                da[1].atan2(da[0]).total_cmp(&db[1].atan2(db[0]))
            });
        }
        let directions = if D == 2 {
            Vec::new()
        } else {
            points
                .iter()
                .map(|p| {
                    let d = p - centre;
                    let r = d.norm();
                    (if r > 0.0 { d / r } else { d }, r)
                })
                .collect()
        };
        Some(Self { centre, points, directions })
    }

    /// Polygon area (2D) or mean-radius sphere volume (3D).
    fn size(&self) -> Real {
        if D == 2 {
            let n = self.points.len();
            let twice: Real = (0..n)
                .map(|i| {
                    let (a, b) = (self.points[i], self.points[(i + 1) % n]);
                    a[0] * b[1] - b[0] * a[1]
                })
                .sum();
            0.5 * twice.abs()
        } else {
            let r = self.mean_radius();
            4.0 / 3.0 * std::f64::consts::PI * r * r * r
        }
    }

    fn mean_radius(&self) -> Real {
        self.points.iter().map(|p| (p - self.centre).norm()).sum::<Real>() / self.points.len() as Real
    }

    /// Perimeter (2D) or surface estimate (3D) per membrane particle.
    fn share(&self) -> Real {
        let n = self.points.len();
        if D == 2 {
            (0..n).map(|i| (self.points[(i + 1) % n] - self.points[i]).norm()).sum::<Real>() / n as Real
        } else {
            let r = self.mean_radius();
            4.0 * std::f64::consts::PI * r * r / n as Real
        }
    }

    fn contains(&self, x: &Vector<D>) -> bool {
        if D == 2 {
            // even-odd ray casting along +x
            let n = self.points.len();
            let mut inside = false;
            for i in 0..n {
                let (a, b) = (self.points[i], self.points[(i + 1) % n]);
                if (a[1] > x[1]) != (b[1] > x[1]) {
                    let cross = a[0] + (x[1] - a[1]) / (b[1] - a[1]) * (b[0] - a[0]);
                    if x[0] < cross {
                        inside = !inside;
                    }
                }
            }
            inside
        } else {
            let d = x - self.centre;
            let r = d.norm();
            if r == 0.0 {
                return true;
            }
            let nearest = self.directions.iter().max_by(|a, b| a.0.dot(&d).total_cmp(&b.0.dot(&d)));
            nearest.is_some_and(|(_, radius)| r <= *radius)
        }
    }
}

/// The largest and smallest eigenvalue of a symmetric 2x2 or 3x3 matrix.
fn eigen_extremes<const D: usize>(m: &[[Real; 3]; 3]) -> (Real, Real) {
    if D == 2 {
        let (a, b, d) = (m[0][0], m[0][1], m[1][1]);
        let mean = 0.5 * (a + d);
        let half = (0.25 * (a - d) * (a - d) + b * b).sqrt();
        (mean + half, mean - half)
    } else {
        // the trigonometric solution of the characteristic cubic
        let q = (m[0][0] + m[1][1] + m[2][2]) / 3.0;
        let off = m[0][1] * m[0][1] + m[0][2] * m[0][2] + m[1][2] * m[1][2];
        let p2 = (0..3).map(|i| (m[i][i] - q).powi(2)).sum::<Real>() + 2.0 * off;
        let p = (p2 / 6.0).sqrt();
        if p == 0.0 {
            return (q, q);
        }
        let b = |i: usize, j: usize| (m[i][j] - if i == j { q } else { 0.0 }) / p;
        let det = b(0, 0) * (b(1, 1) * b(2, 2) - b(1, 2) * b(2, 1)) - b(0, 1) * (b(1, 0) * b(2, 2) - b(1, 2) * b(2, 0))
            + b(0, 2) * (b(1, 0) * b(2, 1) - b(1, 1) * b(2, 0));
        let phi = (det / 2.0).clamp(-1.0, 1.0).acos() / 3.0;
        let largest = q + 2.0 * p * phi.cos();
        let smallest = q + 2.0 * p * (phi + 2.0 * std::f64::consts::PI / 3.0).cos();
        (largest, smallest)
    }
}

fn aspect_ratio<const D: usize>(points: &[Vector<D>]) -> Real {
    if points.len() < 2 {
        return 1.0;
    }
    let centre = points.iter().fold(Vector::<D>::zeros(), |a, p| a + p) / points.len() as Real;
    let mut m = [[0.0; 3]; 3];
    for p in points {
        let d = p - centre;
        for i in 0..D {
            for j in 0..D {
                m[i][j] += d[i] * d[j];
            }
        }
    }
    let (hi, lo) = eigen_extremes::<D>(&m);
    if lo > 0.0 { (hi / lo).sqrt() } else { Real::INFINITY }
}

/// Gap from a sphere (centre, radius) to the nearest basement membrane.
fn basement_gap<const D: usize>(x: &Vector<D>, r: Real, bm: &Basement<D>) -> Real {
    let walls = bm.walls.iter().map(|(p, n)| (x - p).dot(n) - r);
    let particles = bm.particles.iter().map(|(y, s)| (x - y).norm() - r - s);
    walls.chain(particles).fold(Real::INFINITY, Real::min)
}

/// Measures every cell of the state (cells in ascending id; particles of no
/// cell are ignored). `dimension` must equal `D`.
pub fn measure<const D: usize>(
    view: &ParticleView<D>,
    anatomy: &Anatomy,
    basement: &Basement<D>,
    dimension: usize,
) -> Vec<CellMeasure<D>> {
    debug_assert_eq!(dimension, D);
    let mut members: BTreeMap<u64, Vec<usize>> = BTreeMap::new();
    for (i, c) in view.cell.iter().enumerate() {
        if let Some(c) = c {
            members.entry(*c).or_default().push(i);
        }
    }
    members
        .into_iter()
        .map(|(cell, idx)| {
            let of_kind = |k: Option<KindId>| -> Vec<Vector<D>> {
                idx.iter().filter(|&&i| Some(view.kind[i]) == k).map(|&i| view.position[i]).collect()
            };
            let mut count = BTreeMap::new();
            for &i in &idx {
                *count.entry(view.kind[i]).or_insert(0) += 1;
            }
            let centroid = idx.iter().fold(Vector::<D>::zeros(), |a, &i| a + view.position[i]) / idx.len() as Real;
            let membrane = of_kind(anatomy.membrane);
            let membrane_radius = {
                let r: Vec<Real> =
                    idx.iter().filter(|&&i| Some(view.kind[i]) == anatomy.membrane).map(|&i| view.radius[i]).collect();
                r.iter().sum::<Real>() / r.len().max(1) as Real
            };
            let outer = Outline::new(membrane.clone());
            let inner = Outline::new(of_kind(anatomy.nuclear_membrane));
            let outside = |outline: &Option<Outline<D>>, kinds: &[KindId]| {
                outline.as_ref().map_or(0, |o| {
                    idx.iter().filter(|&&i| kinds.contains(&view.kind[i]) && !o.contains(&view.position[i])).count()
                })
            };
            let seepage = outside(&outer, &anatomy.interior) + outside(&inner, &anatomy.nucleus);
            let extent = |axis: usize| {
                let (lo, hi) = idx.iter().fold((Real::INFINITY, Real::NEG_INFINITY), |(lo, hi), &i| {
                    (lo.min(view.position[i][axis] - view.radius[i]), hi.max(view.position[i][axis] + view.radius[i]))
                });
                hi - lo
            };
            let touching = idx
                .iter()
                .filter(|&&i| Some(view.kind[i]) == anatomy.membrane)
                .filter(|&&i| basement_gap(&view.position[i], view.radius[i], basement) <= view.radius[i])
                .count();
            let membrane_spacing =
                outer.as_ref().map_or(0.0, |o| if D == 2 { o.share() } else { (o.share() / 0.75f64.sqrt()).sqrt() });
            CellMeasure {
                cell,
                count,
                centroid,
                size: outer.as_ref().map_or(0.0, Outline::size),
                aspect_ratio: aspect_ratio(if membrane.len() > D { &membrane } else { &[] }),
                height: extent(D - 1),
                width: extent(0),
                basement_contact: outer.as_ref().map_or(0.0, |o| touching as Real * o.share()),
                seepage,
                membrane_spacing,
                membrane_strain: if membrane_spacing > 0.0 && membrane_radius > 0.0 {
                    membrane_spacing / (2.0 * membrane_radius) - 1.0
                } else {
                    0.0
                },
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ring<const D: usize>(n: usize, a: Real, b: Real) -> Vec<Vector<D>> {
        (0..n)
            .map(|k| {
                let t = std::f64::consts::TAU * k as Real / n as Real;
                Vector::<D>::from_fn(|d, _| [a * t.cos(), b * t.sin(), 0.0][d])
            })
            .collect()
    }

    #[test]
    fn an_ellipse_has_its_axis_ratio_and_polygon_area() {
        let points = ring::<2>(400, 3.0, 1.0);
        assert!((aspect_ratio(&points) - 3.0).abs() < 1e-9);
        let outline = Outline::new(points).unwrap();
        // a 400-gon inscribed in the ellipse: area pi a b (1 - (2 pi / n)^2 / 6) to leading order
        let exact = std::f64::consts::PI * 3.0;
        assert!((outline.size() - exact).abs() / exact < 5e-5);
        assert!(outline.contains(&Vector::<2>::new(2.9, 0.0)));
        assert!(!outline.contains(&Vector::<2>::new(3.1, 0.0)));
        assert!(!outline.contains(&Vector::<2>::new(0.0, 1.1)));
    }

    #[test]
    fn eigenvalues_of_a_3x3_diagonal_and_rotated_matrix() {
        let m = [[4.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 2.0]];
        let (hi, lo) = eigen_extremes::<3>(&m);
        assert!((hi - 4.0).abs() < 1e-12 && (lo - 1.0).abs() < 1e-12);
        // rotate by 45 degrees about z: eigenvalues unchanged
        let m = [[2.5, 1.5, 0.0], [1.5, 2.5, 0.0], [0.0, 0.0, 2.0]];
        let (hi, lo) = eigen_extremes::<3>(&m);
        assert!((hi - 4.0).abs() < 1e-12 && (lo - 1.0).abs() < 1e-12);
    }

    #[test]
    fn seepage_counts_compartment_particles_outside_their_membrane() {
        let (m, c, nm, n) = (KindId(0), KindId(1), KindId(2), KindId(3));
        let anatomy = Anatomy { membrane: Some(m), interior: vec![c], nuclear_membrane: Some(nm), nucleus: vec![n] };
        let mut x = ring::<2>(60, 5.0, 5.0);
        x.extend(ring::<2>(30, 2.0, 2.0));
        let mut kind = vec![m; 60];
        kind.extend(vec![nm; 30]);
        // C inside, C outside the cell, N inside the nucleus, N in the cytoplasm
        for (p, k) in [([3.5, 0.0], c), ([6.0, 0.0], c), ([0.5, 0.5], n), ([3.0, 0.0], n)] {
            x.push(Vector::<2>::from(p));
            kind.push(k);
        }
        let radius = vec![0.1; x.len()];
        let cell = vec![Some(1); x.len()];
        let view = ParticleView { position: &x, radius: &radius, kind: &kind, cell: &cell };
        // a floor touching the bottom of the membrane
        let floor =
            Basement { walls: vec![(Vector::<2>::new(0.0, -5.15), Vector::<2>::new(0.0, 1.0))], particles: vec![] };
        let cells = measure(&view, &anatomy, &floor, 2);
        assert_eq!(cells.len(), 1);
        assert_eq!(cells[0].seepage, 2);
        let chord = 2.0 * 5.0 * (std::f64::consts::PI / 60.0).sin();
        assert!((cells[0].membrane_spacing - chord).abs() < 1e-12);
        // the chord over the particles' diameter 0.2, less one
        assert!((cells[0].membrane_strain - (chord / 0.2 - 1.0)).abs() < 1e-12);
        assert_eq!(cells[0].count[&m], 60);
        assert!((cells[0].aspect_ratio - 1.0).abs() < 1e-9);
        assert!((cells[0].height - 10.2).abs() < 1e-9, "{}", cells[0].height);
        // the width spans the ring and the C outside it at x = 6 (radius 0.1)
        assert!((cells[0].width - 11.2).abs() < 1e-9, "{}", cells[0].width);
        // within one radius of the floor: the particle at the bottom (gap 0.05)
        // and its two neighbours (gap ~0.077); three shares of the perimeter
        let share = 2.0 * 5.0 * (std::f64::consts::PI / 60.0).sin();
        assert!((cells[0].basement_contact - 3.0 * share).abs() < 1e-9, "{}", cells[0].basement_contact);
    }

    #[test]
    fn a_sphere_in_3d() {
        let n = 400;
        let points: Vec<Vector<3>> = (0..n)
            .map(|k| {
                let z = 1.0 - (2.0 * k as Real + 1.0) / n as Real;
                let r = (1.0 - z * z).sqrt();
                let a = std::f64::consts::PI * (3.0 - 5f64.sqrt()) * k as Real;
                Vector::<3>::new(2.0 * r * a.cos(), 2.0 * r * a.sin(), 2.0 * z)
            })
            .collect();
        assert!((aspect_ratio(&points) - 1.0).abs() < 0.02);
        let outline = Outline::new(points).unwrap();
        // the spiral's centroid is off the centre by O(R/n), which changes the
        // mean radius at second order, O(R/n^2): 1e-4 relative bounds it
        let exact = 4.0 / 3.0 * std::f64::consts::PI * 8.0;
        assert!((outline.size() - exact).abs() / exact < 1e-4, "{}", outline.size());
        assert!(outline.contains(&Vector::<3>::new(0.0, 1.5, 0.5)));
        assert!(!outline.contains(&Vector::<3>::new(0.0, 2.2, 0.0)));
    }
}
