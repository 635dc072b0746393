//! Which membrane particles of a cell are neighbours: the edges on which the
//! rule looks for gaps.
//!
//! - 2D: the ring, ordered by angle about the centroid (the paper's cells are
//!   star-shaped); an edge joins consecutive particles.
//! - 3D: the triangulated shell. The particles' directions from the centroid
//!   are points on the unit sphere, and their convex hull is the spherical
//!   Delaunay triangulation of the shell (exact for star-shaped cells); an edge
//!   is a side of one of its triangles. A hole in the shell is spanned by long
//!   edges, which the rule then splits.

use std::collections::{BTreeSet, HashMap};

use tessera::prelude::*;

/// The neighbouring pairs (indices into `points`, smaller first, ascending) of
/// one cell's membrane; none for fewer points than a ring or shell needs, or
/// for a shell whose directions are degenerate (all in one plane).
pub fn membrane_edges<const D: usize>(points: &[Vector<D>]) -> Vec<(usize, usize)> {
    if points.len() < D + 1 {
        return Vec::new();
    }
    let centre = points.iter().fold(Vector::<D>::zeros(), |a, p| a + p) / points.len() as Real;
    let edges = if D == 2 { ring_edges(points, &centre) } else { shell_edges(points, &centre) };
    edges.into_iter().collect()
}

fn ring_edges<const D: usize>(points: &[Vector<D>], centre: &Vector<D>) -> BTreeSet<(usize, usize)> {
    let mut order: Vec<usize> = (0..points.len()).collect();
    let angle = |i: usize| {
        let d = points[i] - centre;
        d[1].atan2(d[0])
    };
    order.sort_by(|&a, &b| angle(a).total_cmp(&angle(b)).then(a.cmp(&b)));
    (0..order.len()).map(|k| ordered(order[k], order[(k + 1) % order.len()])).collect()
}

fn shell_edges<const D: usize>(points: &[Vector<D>], centre: &Vector<D>) -> BTreeSet<(usize, usize)> {
    use parry3d_f64::math::Vector3;
    let directions: Vec<Vector3> = points
        .iter()
        .map(|p| {
            let d = (p - centre).normalize();
            Vector3::new(d[0], d[1], d[2])
        })
        .collect();
    if directions.iter().any(|d| !d.is_finite()) {
        return BTreeSet::new();
    }
    let Ok((vertices, triangles)) = parry3d_f64::transformation::try_convex_hull(&directions) else {
        return BTreeSet::new();
    };
    // the hull's vertices are copies of its input points: map them back by their bits
    let key = |v: &Vector3| [v.x.to_bits(), v.y.to_bits(), v.z.to_bits()];
    let index: HashMap<[u64; 3], usize> = directions.iter().enumerate().map(|(i, d)| (key(d), i)).collect();
    let original: Vec<Option<usize>> = vertices.iter().map(|v| index.get(&key(v)).copied()).collect();
    let mut edges = BTreeSet::new();
    for t in &triangles {
        for (a, b) in [(t[0], t[1]), (t[1], t[2]), (t[2], t[0])] {
            if let (Some(Some(a)), Some(Some(b))) = (original.get(a as usize), original.get(b as usize)) {
                edges.insert(ordered(*a, *b));
            }
        }
    }
    edges
}

fn ordered(a: usize, b: usize) -> (usize, usize) {
    (a.min(b), a.max(b))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_ring_has_one_edge_per_particle() {
        let ring: Vec<Vector<2>> = (0..12)
            .map(|k| {
                let a = std::f64::consts::TAU * k as f64 / 12.0;
                Vector::<2>::new(a.cos(), a.sin())
            })
            .collect();
        let edges = membrane_edges(&ring);
        assert_eq!(edges.len(), 12);
        assert!(edges.contains(&(0, 1)) && edges.contains(&(0, 11)));
    }

    #[test]
    fn an_octahedron_has_twelve_edges_and_no_diagonal() {
        let mut shell = Vec::new();
        for axis in 0..3 {
            for sign in [1.0, -1.0] {
                shell.push(Vector::<3>::from_fn(|d, _| if d == axis { 2.0 * sign } else { 0.0 }));
            }
        }
        let edges = membrane_edges(&shell);
        // 12 edges (Euler: V - E + F = 2 with V = 6, F = 8); opposite vertices never join
        assert_eq!(edges.len(), 12);
        assert!(!edges.contains(&(0, 1)) && !edges.contains(&(2, 3)) && !edges.contains(&(4, 5)));
    }

    #[test]
    fn too_few_points_have_no_edges() {
        assert!(membrane_edges(&[Vector::<3>::zeros(), Vector::<3>::x(), Vector::<3>::y()]).is_empty());
    }
}
