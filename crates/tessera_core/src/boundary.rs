//! The domain's boundary: open space, or a periodic box.
//!
//! In a periodic box a particle near one face interacts with the images of the
//! particles near the opposite face. Every separation is taken as its minimum
//! image, which is exact as long as every box length is at least twice the
//! longest listed distance (the builder checks this). The engine brings
//! positions into the box when it builds a simulation and at every
//! neighbour-list rebuild (as LAMMPS does when it re-neighbours); between
//! rebuilds a particle moves less than the skin, so a separation is then never
//! more than one box length from its image, and [`near_image`] (one compare per
//! axis, no rounding) finds it.

use serde::{Deserialize, Serialize};

use crate::{Real, Vector};

/// Open space or a box periodic along every axis.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Boundary<const D: usize> {
    /// No boundary: separations are plain differences.
    #[default]
    Open,
    /// A box `[origin, origin + lengths)` repeated along every axis.
    Periodic {
        /// The box's lowest corner, m.
        origin: Vector<D>,
        /// Its side lengths, m (each > 0).
        lengths: Vector<D>,
    },
}

impl<const D: usize> Boundary<D> {
    /// The separation `d = x_j - x_i` as the boundary sees it: `d` itself in open
    /// space, its minimum image in a periodic box.
    ///
    /// ```
    /// use tessera_core::{Boundary, Vector};
    /// let b = Boundary::Periodic { origin: Vector::<2>::zeros(), lengths: Vector::<2>::new(10.0, 10.0) };
    /// assert_eq!(b.separation(Vector::<2>::new(9.0, -1.0)), Vector::<2>::new(-1.0, -1.0));
    /// assert_eq!(Boundary::<2>::Open.separation(Vector::<2>::new(9.0, 0.0)), Vector::<2>::new(9.0, 0.0));
    /// ```
    #[inline]
    pub fn separation(&self, d: Vector<D>) -> Vector<D> {
        match self {
            Self::Open => d,
            Self::Periodic { lengths, .. } => minimum_image(d, lengths),
        }
    }

    /// `x` brought into the box (unchanged in open space).
    #[inline]
    pub fn wrap(&self, x: Vector<D>) -> Vector<D> {
        match self {
            Self::Open => x,
            Self::Periodic { origin, lengths } => {
                Vector::<D>::from_fn(|d, _| origin[d] + offset_in_box(x[d] - origin[d], lengths[d]))
            }
        }
    }

    /// Whether the box repeats.
    pub fn is_periodic(&self) -> bool {
        matches!(self, Self::Periodic { .. })
    }
}

/// `offset.rem_euclid(length)`, the same bits, without the library's `fmod`
/// for an offset within one box length of the box (as every offset is at a
/// rebuild, a particle having moved less than the skin since the last one):
/// there the subtraction or addition of `length` is what `fmod` computes
/// (exactly, in `[length, 2 length)`, by Sterbenz's lemma).
#[inline]
fn offset_in_box(offset: Real, length: Real) -> Real {
    if (0.0..length).contains(&offset) {
        offset
    } else if (length..2.0 * length).contains(&offset) {
        offset - length
    } else if offset > -length && offset < 0.0 {
        offset + length
    } else {
        offset.rem_euclid(length)
    }
}

/// The minimum image of `d` in a box of side `lengths`, for `|d|` below 1.5
/// box lengths along each axis (positions in the box, moved less than the
/// skin since): one correction per axis, without the rounding of
/// [`minimum_image`].
///
/// ```
/// use tessera_core::{Vector, boundary::near_image};
/// let l = Vector::<2>::new(10.0, 10.0);
/// assert_eq!(near_image(Vector::<2>::new(9.0, -6.0), &l), Vector::<2>::new(-1.0, 4.0));
/// ```
#[inline]
pub fn near_image<const D: usize>(d: Vector<D>, lengths: &Vector<D>) -> Vector<D> {
    Vector::<D>::from_fn(|k, _| {
        let (x, l) = (d[k], lengths[k]);
        if x > 0.5 * l {
            x - l
        } else if x < -0.5 * l {
            x + l
        } else {
            x
        }
    })
}

/// The minimum image of `d` in a box of side `lengths`, for any `d` (the
/// common case, within 1.5 box lengths, without rounding).
#[inline]
pub fn minimum_image<const D: usize>(d: Vector<D>, lengths: &Vector<D>) -> Vector<D> {
    let near = near_image(d, lengths);
    Vector::<D>::from_fn(|k, _| {
        let (x, l) = (d[k], lengths[k]);
        if x.abs() <= 1.5 * l { near[k] } else { x - l * (x / l).round() }
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wrapping_lands_in_the_box_and_images_are_shortest() {
        let b =
            Boundary::Periodic { origin: Vector::<3>::new(-1.0, 0.0, 0.0), lengths: Vector::<3>::new(4.0, 2.0, 1.0) };
        let x = b.wrap(Vector::<3>::new(-5.5, 2.5, -0.25));
        assert_eq!(x, Vector::<3>::new(-1.5 + 4.0, 0.5, 0.75));
        let d = b.separation(Vector::<3>::new(3.0, 1.5, 0.4));
        assert_eq!(d, Vector::<3>::new(-1.0, -0.5, 0.4));
    }

    /// The wrap without `fmod` gives `rem_euclid`'s bits, at the edges of each
    /// of its cases and across offsets from -3 to 3 box lengths.
    #[test]
    fn offsets_are_wrapped_to_the_bits_of_rem_euclid() {
        let length = 0.7;
        let edges = [0.0, -0.0, length, 2.0 * length, -length, 1e-300, -1e-300];
        let nudged = edges.iter().flat_map(|&e: &Real| [e, e.next_up(), e.next_down()]);
        let sweep = (-3000..=3000).map(|k| k as Real * length / 997.0);
        for offset in nudged.chain(sweep) {
            assert_eq!(offset_in_box(offset, length).to_bits(), offset.rem_euclid(length).to_bits(), "{offset:e}");
        }
    }
}
