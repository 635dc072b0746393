//! Which membrane particles of a cell are neighbours: the edges on which the
//! rule looks for gaps.
//!
//! - 2D: the ring; an edge joins consecutive particles. The ring is first
//!   ordered by angle about the centroid (the paper's cells are built
//!   star-shaped) and then kept ([`ring_order`]): a particle inserted since
//!   joins at the edge it was inserted into. A flattened or folded membrane,
//!   such as the contact zone of a spreading cell, is no longer star-shaped,
//!   and ordering it by angle again would join particles across the fold.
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
    let edges = if D == 2 {
        // a ring seen for the first time: ordered by angle
        let ids: Vec<u64> = (0..points.len() as u64).collect();
        ring_order(&ids, points, &[]).1
    } else {
        shell_edges(points, &centre)
    };
    edges.into_iter().collect()
}

/// Indices of `points` in the order of their angle about `centre` (ties by index).
fn by_angle<const D: usize>(points: &[Vector<D>], centre: &Vector<D>) -> Vec<usize> {
    let mut order: Vec<usize> = (0..points.len()).collect();
    let angle = |i: usize| {
        let d = points[i] - centre;
        d[1].atan2(d[0])
    };
    order.sort_by(|&a, &b| angle(a).total_cmp(&angle(b)).then(a.cmp(&b)));
    order
}

/// One cell's 2D membrane ring now, as particle ids in order round it, and
/// its edges (indices into `ids`, smaller first, ascending). `ids` ascend,
/// with `points` beside them. `known` is the ring as last seen: its particles
/// that are still here keep their order, and each particle not in it joins
/// at the edge whose midpoint is nearest (where the rule inserted it), in
/// ascending id. With fewer than three known particles left, the ring is
/// ordered by angle about the centroid. The ring is written from its
/// smallest id.
pub fn ring_order<const D: usize>(
    ids: &[u64],
    points: &[Vector<D>],
    known: &[u64],
) -> (Vec<u64>, BTreeSet<(usize, usize)>) {
    let index = |id: &u64| ids.binary_search(id).ok();
    let mut ring: Vec<usize> = known.iter().filter_map(index).collect();
    if ring.len() < 3 {
        let centre = points.iter().fold(Vector::<D>::zeros(), |a, p| a + p) / points.len().max(1) as Real;
        ring = by_angle(points, &centre);
    } else {
        let mut placed = vec![false; ids.len()];
        for &i in &ring {
            placed[i] = true;
        }
        for new in (0..ids.len()).filter(|&i| !placed[i]) {
            let distance =
                |k: usize| (0.5 * (points[ring[k]] + points[ring[(k + 1) % ring.len()]]) - points[new]).norm();
            let nearest = (0..ring.len()).min_by(|&a, &b| distance(a).total_cmp(&distance(b)).then(a.cmp(&b)));
            ring.insert(nearest.map_or(0, |k| k + 1), new);
        }
    }
    // one cyclic order, written from its smallest id
    if let Some(first) = (0..ring.len()).min_by_key(|&k| ring[k]) {
        ring.rotate_left(first);
    }
    let edges = if ring.len() < 3 {
        BTreeSet::new()
    } else {
        (0..ring.len()).map(|k| ordered(ring[k], ring[(k + 1) % ring.len()])).collect()
    };
    (ring.iter().map(|&i| ids[i]).collect(), edges)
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
    fn a_kept_ring_stays_joined_across_a_fold_and_takes_new_particles_where_inserted() {
        // a ring of 12 whose particles 3 and 4 are then folded in past the
        // centre: by angle they would join other neighbours
        let mut points: Vec<Vector<2>> = (0..12)
            .map(|k| {
                let a = std::f64::consts::TAU * k as f64 / 12.0;
                Vector::<2>::new(a.cos(), a.sin())
            })
            .collect();
        let ids: Vec<u64> = (0..12).collect();
        let (ring, _) = ring_order(&ids, &points, &[]);
        assert_eq!(ring, ids, "built by angle");
        points[3] = Vector::<2>::new(0.1, -0.3);
        points[4] = Vector::<2>::new(-0.1, -0.3);
        let (kept, edges) = ring_order(&ids, &points, &ring);
        assert_eq!(kept, ids, "the fold keeps the ring");
        assert!(edges.contains(&(2, 3)) && edges.contains(&(3, 4)) && edges.contains(&(4, 5)));
        // particle 12 appears next to the midpoint of 7 and 8
        let mut with_new = points.clone();
        with_new.push(0.5 * (points[7] + points[8]));
        let ids: Vec<u64> = (0..13).collect();
        let (grown, edges) = ring_order(&ids, &with_new, &kept);
        assert_eq!(&grown[7..10], &[7, 12, 8]);
        assert_eq!(edges.len(), 13);
        assert!(edges.contains(&(7, 12)) && edges.contains(&(8, 12)) && !edges.contains(&(7, 8)));
    }

    #[test]
    fn too_few_points_have_no_edges() {
        assert!(membrane_edges(&[Vector::<3>::zeros(), Vector::<3>::x(), Vector::<3>::y()]).is_empty());
    }
}
