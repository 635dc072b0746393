//! Placement of many particles: random sequential placement with a minimum
//! distance in a box or a shell, and points spread evenly on a circle or a
//! sphere.

use rand::RngExt;
use tessera_core::{CellId, Real, Vector, rng};
use tessera_sim::ParticleSpec;

use super::{MAX_PARTICLES, RANDOM_BOX};
use crate::SceneError;
use crate::validate::err;

/// Random placement in the shell (annulus in 2D) `inner <= |x - centre| <= outer`.
pub(super) fn fill_shell<const D: usize>(
    seed: u64,
    stream: u64,
    centre: Vector<D>,
    (inner, outer): (Real, Real),
    count: usize,
    d_min: Real,
) -> Result<Vec<Vector<D>>, usize> {
    let inside = |x: &Vector<D>| {
        let d = (x - centre).norm();
        d <= outer && d >= inner
    };
    let corner = Vector::<D>::repeat(outer);
    random_region::<D>(seed, stream, (centre - corner, centre + corner), inside, count, d_min)
}

/// Checks the particle count of a random builder.
pub(super) fn random_count(path: &str, count: u32) -> Result<(), SceneError> {
    if count == 0 || u64::from(count) > MAX_PARTICLES {
        return Err(err(format!("{path}.count"), count, format!("must lie in [1, {MAX_PARTICLES}]")));
    }
    Ok(())
}

pub(super) fn min_distance(path: &str, given: Option<f64>, particle_radius: Real) -> Result<Real, SceneError> {
    match given {
        Some(d) if !(d.is_finite() && d >= 0.0) => {
            Err(err(format!("{path}.min_distance"), d, "must be finite and >= 0"))
        }
        Some(d) => Ok(d),
        None => Ok(1.6 * particle_radius),
    }
}

pub(super) fn too_dense(path: &str, count: u32, placed: usize, d_min: Real) -> SceneError {
    err(
        format!("{path}.count"),
        count,
        format!(
            "only {placed} particles fit {d_min:e} m apart in the region; lower `count` or `min_distance`, or enlarge the region"
        ),
    )
}

/// `n` unit vectors spread evenly: on the circle at equal angles (2D), on the
/// sphere by the golden-angle spiral (3D).
pub(super) fn sphere_points<const D: usize>(n: usize) -> Vec<Vector<D>> {
    (0..n)
        .map(|k| {
            if D == 2 {
                let a = std::f64::consts::TAU * k as f64 / n as f64;
                Vector::<D>::from_fn(|d, _| if d == 0 { a.cos() } else { a.sin() })
            } else {
                let z = 1.0 - (2.0 * k as f64 + 1.0) / n as f64;
                let r = (1.0 - z * z).sqrt();
                let a = std::f64::consts::PI * (3.0 - 5f64.sqrt()) * k as f64;
                Vector::<D>::from_fn(|d, _| [r * a.cos(), r * a.sin(), z][d])
            }
        })
        .collect()
}

pub(super) fn with_options<const D: usize>(
    mut p: ParticleSpec<D>,
    radius: Option<Real>,
    cell: Option<u64>,
) -> ParticleSpec<D> {
    if let Some(r) = radius {
        p = p.with_radius(r);
    }
    if let Some(c) = cell {
        p = p.in_cell(CellId(c));
    }
    p
}

/// Random sequential placement with a minimum distance, on a hash grid; `Err`
/// with the count placed when 10 000 consecutive draws fail.
pub(super) fn random_region<const D: usize>(
    seed: u64,
    stream: u64,
    (min, max): (Vector<D>, Vector<D>),
    inside: impl Fn(&Vector<D>) -> bool,
    count: usize,
    d_min: Real,
) -> Result<Vec<Vector<D>>, usize> {
    use std::collections::HashMap;
    let mut rng = rng::stream(seed, stream, 0, RANDOM_BOX);
    // buckets of at least d_min (neighbours within it lie in adjacent ones),
    // and no finer than a millionth of the region, so that a tiny or zero
    // d_min neither overflows the keys nor puts every point in one bucket
    let extent = (0..D).map(|d| max[d] - min[d]).fold(0.0, Real::max);
    let cell = d_min.max(extent * 1e-6).max(Real::MIN_POSITIVE);
    let key = |x: &Vector<D>| -> [i64; 3] {
        let mut k = [0i64; 3];
        for d in 0..D {
            k[d] = ((x[d] - min[d]) / cell).floor() as i64;
        }
        k
    };
    let mut grid: HashMap<[i64; 3], Vec<usize>> = HashMap::new();
    let mut out: Vec<Vector<D>> = Vec::with_capacity(count);
    let mut failures = 0u32;
    while out.len() < count {
        let x = Vector::<D>::from_fn(|d, _| min[d] + (max[d] - min[d]) * rng.random::<f64>());
        let k = key(&x);
        let mut free = inside(&x);
        'search: for dx in -1..=1i64 {
            // a zero d_min keeps every point inside: nothing to compare
            if !free || d_min <= 0.0 {
                break;
            }
            for dy in -1..=1i64 {
                for dz in if D == 3 { -1..=1i64 } else { 0..=0 } {
                    if let Some(list) = grid.get(&[k[0] + dx, k[1] + dy, k[2] + dz])
                        && list.iter().any(|&j| (out[j] - x).norm() < d_min)
                    {
                        free = false;
                        break 'search;
                    }
                }
            }
        }
        if free {
            grid.entry(k).or_default().push(out.len());
            out.push(x);
            failures = 0;
        } else {
            failures += 1;
            if failures > 10_000 {
                return Err(out.len());
            }
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn random_placement_with_a_tiny_or_zero_minimum_distance_stays_linear_and_exact() {
        let region = (Vector::<2>::zeros(), Vector::<2>::new(1e-4, 1e-4));
        let placed = random_region::<2>(3, 0, region, |_| true, 100_000, 0.0).unwrap();
        assert_eq!(placed.len(), 100_000);
        for d_min in [1e-15, 1e-300] {
            let placed = random_region::<2>(3, 0, region, |_| true, 2_000, d_min).unwrap();
            for (i, a) in placed.iter().enumerate() {
                assert!(placed[i + 1..].iter().all(|b| (a - b).norm() >= d_min));
            }
        }
        // d_min above a millionth of the region: the buckets are d_min, as before
        let placed = random_region::<2>(3, 0, region, |_| true, 500, 2e-6).unwrap();
        for (i, a) in placed.iter().enumerate() {
            assert!(placed[i + 1..].iter().all(|b| (a - b).norm() >= 2e-6));
        }
    }
}
