//! The force on a compression plate as the paper reports it: a 2D section's
//! contact forces scaled up to the axisymmetric 3D cell (eq 13), and the
//! geometrically consistent count beside it (docs/units.md, "eq 13").
//!
//! Eq 13 weights each contact force F_I with 2 pi |x_I - x_C| / R_I, where
//! x_C is the axis of symmetry on the plate. A ring of touching particles of
//! radius R_I at distance r from the axis holds pi r / R_I particles, and a
//! section through the axis meets every ring twice (once on each side), so the
//! geometric count weights F_I with pi r / (2 R_I): exactly a quarter of eq 13.

use tessera_core::{Real, Vector};

/// One particle's contact with the plate.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlateContact<const D: usize> {
    /// Particle centre, m.
    pub position: Vector<D>,
    /// Particle radius R_I, m.
    pub radius: Real,
    /// The contact force F_I along the plate normal, N.
    pub force: Real,
}

/// Distance of `x` from the axis through `axis` along the plate normal `normal`
/// (a unit vector): the length of the part of `x - axis` in the plate's plane.
fn distance_from_axis<const D: usize>(x: &Vector<D>, axis: &Vector<D>, normal: &Vector<D>) -> Real {
    let d = x - axis;
    (d - normal * d.dot(normal)).norm()
}

/// Eq 13, literally: `F_plate = sum_I F_I 2 pi |x_I - x_C| / R_I`, with
/// `|x_I - x_C|` the distance from the axis of symmetry (through `axis`, along
/// the unit plate normal `normal`).
///
/// ```
/// use tessera_cells::{PlateContact, plate_force_eq13, plate_force_geometric};
/// use tessera_core::Vector;
/// // one particle of radius 1 at 3 from the axis, pressing with 2 N
/// let c = PlateContact { position: Vector::<2>::new(3.0, 5.0), radius: 1.0, force: 2.0 };
/// let (axis, normal) = (Vector::<2>::zeros(), Vector::<2>::new(0.0, -1.0));
/// let eq13 = plate_force_eq13(&[c], &axis, &normal);
/// assert!((eq13 - 2.0 * 2.0 * std::f64::consts::PI * 3.0).abs() < 1e-12);
/// assert!((plate_force_geometric(&[c], &axis, &normal) - eq13 / 4.0).abs() < 1e-12);
/// ```
pub fn plate_force_eq13<const D: usize>(contacts: &[PlateContact<D>], axis: &Vector<D>, normal: &Vector<D>) -> Real {
    weighted(contacts, axis, normal, 2.0 * std::f64::consts::PI)
}

/// The geometric count: `sum_I F_I pi |x_I - x_C| / (2 R_I)`, each ring of
/// touching particles counted once (a quarter of [`plate_force_eq13`]).
pub fn plate_force_geometric<const D: usize>(
    contacts: &[PlateContact<D>],
    axis: &Vector<D>,
    normal: &Vector<D>,
) -> Real {
    weighted(contacts, axis, normal, 0.5 * std::f64::consts::PI)
}

fn weighted<const D: usize>(contacts: &[PlateContact<D>], axis: &Vector<D>, normal: &Vector<D>, factor: Real) -> Real {
    contacts.iter().map(|c| c.force * factor * distance_from_axis(&c.position, axis, normal) / c.radius).sum()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Validation case 10: eq 13's arithmetic on contacts at known positions,
    /// to a few rounding errors (1e-12 relative).
    #[test]
    fn eq13_sums_the_weighted_contacts() {
        let axis = Vector::<2>::new(1.0e-6, 4.0e-6);
        let normal = Vector::<2>::new(0.0, -1.0);
        let contacts: Vec<PlateContact<2>> = [(-2.0e-6, 1e-9), (0.5e-6, 3e-9), (4.0e-6, 2e-9)]
            .iter()
            .map(|&(x, f)| PlateContact { position: Vector::<2>::new(x, 3.9e-6), radius: 0.15e-6, force: f })
            .collect();
        let expected: f64 = [(3.0e-6, 1e-9), (0.5e-6, 3e-9), (3.0e-6, 2e-9)]
            .iter()
            .map(|&(r, f)| f * 2.0 * std::f64::consts::PI * r / 0.15e-6)
            .sum();
        let got = plate_force_eq13(&contacts, &axis, &normal);
        assert!(((got - expected) / expected).abs() < 1e-12, "{got} vs {expected}");
        let geometric = plate_force_geometric(&contacts, &axis, &normal);
        assert!(((geometric - expected / 4.0) / expected).abs() < 1e-12);
    }

    #[test]
    fn the_axis_distance_ignores_the_normal_component() {
        let normal = Vector::<3>::new(0.0, 0.0, 1.0);
        let d = distance_from_axis(&Vector::<3>::new(3.0, 4.0, 100.0), &Vector::<3>::zeros(), &normal);
        assert!((d - 5.0).abs() < 1e-12);
    }
}
