//! Parallel passes over every listed pair once, adding to both particles,
//! with results that do not depend on the thread count.
//!
//! The particles are split into an even number of index segments, each at
//! least the list's forward span long, so the partner of a pair taken from a
//! particle lies in that particle's segment or the next one (cyclically). The
//! even segments run in parallel, then the odd ones: the two segments one
//! task writes are never written by another task of its phase. Each task
//! walks its particles and their rows in order, so every per-particle value
//! receives its terms in an order fixed by the list alone.

use rayon::prelude::*;

use crate::{CHUNK, VerletList};

/// The per-particle values one task may write: those of its own segment and
/// of the next one.
pub struct Window<'a, T> {
    start: usize,
    own: &'a mut [T],
    next_start: usize,
    next: &'a mut [T],
}

impl<T> Window<'_, T> {
    /// The value of particle `x`, which must be in this window's own segment
    /// or the next one (a forward partner of one of its particles always is).
    #[inline]
    pub fn at(&mut self, x: usize) -> &mut T {
        if x.wrapping_sub(self.start) < self.own.len() {
            &mut self.own[x - self.start]
        } else {
            &mut self.next[x - self.next_start]
        }
    }
}

/// Calls `visit(i, window)` for every particle `i` of `list`, with a window
/// holding `out[i]` and the values of all of `i`'s forward partners
/// ([`VerletList::forward`]). Particles run in ascending order within a
/// segment; segments run in parallel in two phases. `out` has one value per
/// particle of the list.
///
/// ```
/// use tessera_core::Vector;
/// use tessera_spatial::{VerletList, for_each_pair};
/// let x: Vec<Vector<2>> = (0..1000).map(|k| [k as f64, 0.0].into()).collect();
/// let list = VerletList::build(&x, 1.5, 0.0, |_, _| Some(1.5));
/// // count each particle's neighbours from the pairs, both sides at once
/// let mut count = vec![0u32; x.len()];
/// for_each_pair(&list, &mut count, |i, window| {
///     for &j in list.forward(i) {
///         *window.at(i) += 1;
///         *window.at(j as usize) += 1;
///     }
/// });
/// assert_eq!((count[0], count[500], count[999]), (1, 2, 1));
/// ```
pub fn for_each_pair<T: Send>(list: &VerletList, out: &mut [T], visit: impl Fn(usize, &mut Window<T>) + Sync) {
    debug_assert_eq!(out.len(), list.len());
    let bounds = segment_bounds(out.len(), list.forward_span());
    for phase in 0..2.min(bounds.len() - 1) {
        windows(out, &bounds, phase).into_par_iter().for_each(|mut window| {
            for i in window.start..window.start + window.own.len() {
                visit(i, &mut window);
            }
        });
    }
}

/// Boundaries of the segments: each at least `span` (and [`CHUNK`]) long,
/// and an even number of them; one segment when there are too few particles
/// for two.
fn segment_bounds(n: usize, span: usize) -> Vec<usize> {
    let mut segments = n / span.max(CHUNK);
    if segments < 2 {
        return vec![0, n];
    }
    segments -= segments % 2;
    (0..=segments).map(|k| k * n / segments).collect()
}

/// The windows of one phase: segments `phase, phase + 2, ...`, each with the
/// segment after it (the last odd segment wraps round to the first).
fn windows<'a, T>(out: &'a mut [T], bounds: &[usize], phase: usize) -> Vec<Window<'a, T>> {
    let segments = bounds.len() - 1;
    let (first, mut rest) = out.split_at_mut(bounds[phase]);
    let mut first = Some(first);
    let mut found = Vec::with_capacity(segments / 2 + 1);
    for k in (phase..segments).step_by(2) {
        let (own, tail) = std::mem::take(&mut rest).split_at_mut(bounds[k + 1] - bounds[k]);
        let (next_start, next) = if k + 1 < segments {
            let (next, tail) = tail.split_at_mut(bounds[k + 2] - bounds[k + 1]);
            rest = tail;
            (bounds[k + 1], next)
        } else {
            (0, first.take().unwrap_or_default())
        };
        found.push(Window { start: bounds[k], own, next_start, next });
    }
    found
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn segments_are_even_and_long_enough() {
        assert_eq!(segment_bounds(10, 3), vec![0, 10]);
        // 10000 / 2000 = 5 segments, made even: 4
        let b = segment_bounds(10_000, 2000);
        assert_eq!(b.len() - 1, 4);
        assert!(b.windows(2).all(|w| w[1] - w[0] >= 2000));
        // never shorter than a chunk: 10000 / 1024 = 9, made even: 8
        assert_eq!(segment_bounds(10_000, 10).len() - 1, 8);
        assert_eq!((b[0], *b.last().unwrap()), (0, 10_000));
    }

    #[test]
    fn windows_of_both_phases_cover_every_particle_once() {
        let bounds = segment_bounds(6 * CHUNK + 5, CHUNK);
        let mut out = vec![0usize; 6 * CHUNK + 5];
        for phase in 0..2 {
            for mut w in windows(&mut out, &bounds, phase) {
                for i in w.start..w.start + w.own.len() {
                    *w.at(i) += 1;
                }
            }
        }
        assert!(out.iter().all(|&c| c == 1));
        // the last odd segment writes into the first
        let mut last = windows(&mut out, &bounds, 1).pop().unwrap();
        *last.at(0) = 7;
        assert_eq!(out[0], 7);
    }
}
