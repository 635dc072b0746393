//! Counter-based random streams.
//!
//! Every random draw site derives its own generator from
//! `(scene seed, stable id, step, purpose)`, so results do not depend on thread
//! count, iteration order or entity storage, and never on the clock.

use rand_pcg::Pcg64Mcg;

/// SplitMix64 finaliser: a bijective 64-bit mixer with good avalanche.
#[inline]
pub fn mix64(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// A generator for one draw site, keyed by `(seed, id, step, purpose)`.
///
/// ```
/// use rand::RngExt;
/// use tessera_core::rng::stream;
/// let a: f64 = stream(7, 42, 0, 1).random();
/// let b: f64 = stream(7, 42, 0, 1).random();
/// assert_eq!(a, b);
/// ```
pub fn stream(seed: u64, id: u64, step: u64, purpose: u64) -> Pcg64Mcg {
    let hi = mix64(seed ^ mix64(purpose.wrapping_add(0x9e37_79b9_7f4a_7c15)));
    let lo = mix64(id ^ mix64(step ^ hi));
    Pcg64Mcg::new(((hi as u128) << 64) | (lo as u128) | 1)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::RngExt;

    #[test]
    fn streams_differ_by_every_key_component() {
        let base: u64 = stream(1, 2, 3, 4).random();
        assert_ne!(base, stream(0, 2, 3, 4).random::<u64>());
        assert_ne!(base, stream(1, 0, 3, 4).random::<u64>());
        assert_ne!(base, stream(1, 2, 0, 4).random::<u64>());
        assert_ne!(base, stream(1, 2, 3, 0).random::<u64>());
    }
}
