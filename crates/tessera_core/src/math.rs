//! Scalar and vector types shared by all of Tessera.
//!
//! Positions, forces and velocities are `nalgebra` static vectors over a const
//! dimension `D` (2 or 3), so one code path serves 2D and 3D simulations.

/// The floating-point type of every physical quantity (SI units).
pub type Real = f64;

/// A `D`-dimensional vector of [`Real`] (metres, m/s, newtons, ...).
///
/// ```
/// use tessera_core::Vector;
/// let x = Vector::<2>::new(1.0e-6, 2.0e-6);
/// assert_eq!(x.norm(), (5.0f64).sqrt() * 1.0e-6);
/// ```
pub type Vector<const D: usize> = nalgebra::SVector<Real, D>;

/// One micrometre in metres; scenes and examples write lengths as `2.0 * MICROMETRE`.
pub const MICROMETRE: Real = 1.0e-6;

/// Compile-time check that a dimension is supported (2 or 3).
///
/// Use as `const { assert_supported_dimension::<D>() }` in generic code.
pub const fn assert_supported_dimension<const D: usize>() {
    assert!(D == 2 || D == 3, "Tessera simulates in 2 or 3 dimensions");
}

/// Particles per parallel work chunk. Fixed, so that work splitting and every
/// chunked reduction never depend on the thread count.
pub const PARALLEL_CHUNK: usize = 1024;
