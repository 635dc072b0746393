//! Parallel passes over every listed pair once, adding to both particles,
//! with results that do not depend on the thread count.
//!
//! The particles are split into index segments. A particle's forward
//! partners lie within the list's forward span, so within its own segment
//! and the next `m` (cyclically), where `m` is the span over the segment
//! length, rounded up. A task takes one segment's particles and may write
//! that segment and the `m` after it. The segments are coloured by their
//! index modulo `m + 1`, and the colours run one after another, the tasks of
//! one colour in parallel: two tasks of one colour never write the same
//! value. Each task walks its particles and their rows in order, so every
//! per-particle value receives its terms in an order fixed by the list alone.
//! The layout (segment count and `m`) depends only on the particle count and
//! the span: the fewest colours that give each colour [`ENOUGH_TASKS`]
//! tasks, or where none does, as many tasks as it can. Each colour sweeps
//! over all the values a pass writes, so that a large state, out of the
//! caches, is read from memory once per colour: the fewest colours that
//! keep the threads busy are the cheapest.
//!
//! On one thread the tasks run one after another, in an order that keeps
//! each value's terms in the order of the colours (the same sums, to the
//! bit) but runs each task soon after the tasks next to it: the values it
//! writes are then still in the caches ([`Layout::serial_order`]).
//!
//! A compact blob (a 3D spheroid with long interaction ranges) can have a
//! forward span of half its particles: no colour then has two tasks. And a
//! colour of a few tasks keeps threads idle at its end (five tasks on two
//! threads take three rounds). A pass whose colours would have fewer than
//! [`LANES`] tasks splits the particles into [`LANES`] fixed blocks instead. Each block
//! writes into a private buffer that covers what its particles reach, and the
//! buffers are then absorbed into the values block by block, in block order.
//! The buffers cost at most `LANES / 2 + 1` values per particle; the result
//! is again fixed by the list alone.

use std::{cmp::Reverse, collections::BinaryHeap, ops::Range};

use rayon::prelude::*;

use crate::VerletList;

/// The shortest segment worth a task of its own.
const MIN_SEGMENT: usize = 256;

/// The most colours a pass is split into.
const MAX_COLOURS: usize = 16;

/// Tasks per colour that keep the threads of a workstation busy to a
/// colour's end (rayon hands them out as threads free up): the layout of
/// the fewest colours that gives as many is taken.
const ENOUGH_TASKS: usize = 64;

/// The fewest tasks per colour that a layout rounds down to an even count.
const EVEN_FROM: usize = 8;

/// The fixed number of blocks of a pass through private buffers.
pub const LANES: usize = 8;

/// The fewest particles per block worth a pass through private buffers.
const MIN_BLOCK: usize = 64;

/// A per-particle value that can take in another one holding further terms
/// of its sums (how private buffers are folded back).
pub trait Absorb {
    /// Adds the terms `other` holds to `self`.
    fn absorb(&mut self, other: &Self);
}

impl Absorb for u32 {
    fn absorb(&mut self, other: &Self) {
        *self += other;
    }
}

/// The per-particle values one task may write: those from the start of its
/// segment to the end of the segments it reaches, wrapping round to the
/// first particles for the last segments.
pub struct Window<'a, T> {
    start: usize,
    ahead: &'a mut [T],
    wrapped: &'a mut [T],
    particles: Range<usize>,
}

impl<T> Window<'_, T> {
    /// The value of particle `x`, which must be one this window reaches (a
    /// forward partner of one of its particles always is).
    #[inline]
    pub fn at(&mut self, x: usize) -> &mut T {
        if x >= self.start { &mut self.ahead[x - self.start] } else { &mut self.wrapped[x] }
    }
}

/// Calls `visit(rows, window)` for consecutive ranges of particles that
/// together cover every particle of `list` once, with a window holding
/// `out[i]` and the values of all forward partners ([`VerletList::forward`])
/// of each `i` in `rows`. `visit` walks `rows` in ascending order (one call
/// per range lets it keep what every row reads out of the loop over rows);
/// ranges run in parallel, colour by colour. `out` has one value
/// per particle of the list; each starts from `T::default()` (the first
/// colour's windows cover every value once and reset theirs as they start,
/// so the reset takes no pass of its own) and ends with the terms `visit`
/// added to it.
///
/// ```
/// use tessera_core::Vector;
/// use tessera_spatial::{VerletList, for_each_pair};
/// let x: Vec<Vector<2>> = (0..1000).map(|k| [k as f64, 0.0].into()).collect();
/// let list = VerletList::build(&x, 1.5, 0.0, |_, _| Some(1.5));
/// // count each particle's neighbours from the pairs, both sides at once
/// let mut count = vec![7u32; x.len()]; // reset to 0 by the pass
/// for_each_pair(&list, &mut count, |rows, window| {
///     for i in rows {
///         for &j in list.forward(i) {
///             *window.at(i) += 1;
///             *window.at(j as usize) += 1;
///         }
///     }
/// });
/// assert_eq!((count[0], count[500], count[999]), (1, 2, 1));
/// ```
pub fn for_each_pair<T>(list: &VerletList, out: &mut [T], visit: impl Fn(Range<usize>, &mut Window<T>) + Sync)
where
    T: Absorb + Clone + Default + Send + Sync,
{
    debug_assert_eq!(out.len(), list.len());
    let layout = Layout::new(out.len(), list.forward_span());
    if layout.tasks_per_colour() < LANES && out.len() >= LANES * MIN_BLOCK {
        return through_buffers(list.forward_span(), out, visit);
    }
    let start = |window: &mut Window<T>, colour: usize| {
        if colour == 0 {
            // the first colour's windows partition the values
            window.ahead.fill(T::default());
        }
        visit(window.particles.clone(), window);
    };
    if rayon::current_num_threads() == 1 {
        // one thread: the same tasks in an order that gives every value its
        // terms in the same order, with each task close to the last
        for task in layout.serial_order() {
            start(&mut layout.window(out, task), layout.colour(task));
        }
        return;
    }
    for colour in 0..layout.colours() {
        layout.windows(out, colour).into_par_iter().for_each(|mut window| start(&mut window, colour));
    }
}

/// The pass of a compact blob: [`LANES`] blocks, each into a private buffer
/// covering its particles and the span after them (cyclically), absorbed
/// into `out` (reset first) in block order.
fn through_buffers<T>(span: usize, out: &mut [T], visit: impl Fn(Range<usize>, &mut Window<T>) + Sync)
where
    T: Absorb + Clone + Default + Send + Sync,
{
    let n = out.len();
    let bounds: Vec<usize> = (0..=LANES).map(|k| k * n / LANES).collect();
    let cover = |k: usize| (bounds[k + 1] - bounds[k] + span).min(n);
    let buffers: Vec<Vec<T>> = (0..LANES)
        .into_par_iter()
        .map(|k| {
            let start = bounds[k];
            let mut buffer = vec![T::default(); cover(k)];
            let split = (n - start).min(buffer.len());
            let (ahead, wrapped) = buffer.split_at_mut(split);
            let mut window = Window { start, ahead, wrapped, particles: start..bounds[k + 1] };
            visit(window.particles.clone(), &mut window);
            buffer
        })
        .collect();
    out.par_chunks_mut(MIN_SEGMENT).enumerate().for_each(|(c, values)| {
        for (offset, value) in values.iter_mut().enumerate() {
            let x = c * MIN_SEGMENT + offset;
            *value = T::default();
            for (k, buffer) in buffers.iter().enumerate() {
                let at = (x + n - bounds[k]) % n;
                if at < buffer.len() {
                    value.absorb(&buffer[at]);
                }
            }
        }
    });
}

/// Segment boundaries, and how many segments after its own a task reaches.
#[derive(Debug, PartialEq)]
struct Layout {
    bounds: Vec<usize>,
    reach: usize,
}

impl Layout {
    /// The layout of the fewest colours with [`ENOUGH_TASKS`] tasks per
    /// colour, or where none has as many, of the most tasks per colour (the
    /// fewest colours on a tie); tasks rounded down to an even count from
    /// [`EVEN_FROM`] on: `reach + 1` colours, a segment count that is a
    /// multiple of it, and segments at least `span / reach` and
    /// [`MIN_SEGMENT`] long. One segment when no layout gives a colour two
    /// tasks.
    fn new(n: usize, span: usize) -> Self {
        let mut best = (1, 0, 0); // (tasks per colour, segments, reach)
        for reach in 1..MAX_COLOURS {
            let length = span.div_ceil(reach).max(MIN_SEGMENT);
            let segments = n / length;
            // an even number of tasks, where there are enough to spare one:
            // two (or four) threads then end a colour together
            let tasks = segments / (reach + 1);
            let tasks = if tasks >= EVEN_FROM { tasks - tasks % 2 } else { tasks };
            let segments = tasks * (reach + 1);
            if tasks > best.0 {
                best = (tasks, segments, reach);
            }
            if tasks >= ENOUGH_TASKS {
                // more colours would only sweep the values more often
                break;
            }
        }
        match best {
            (1, ..) => Self { bounds: vec![0, n], reach: 0 },
            (_, segments, reach) => Self { bounds: (0..=segments).map(|k| k * n / segments).collect(), reach },
        }
    }

    fn segments(&self) -> usize {
        self.bounds.len() - 1
    }

    /// Tasks in each colour (one for a single segment).
    fn tasks_per_colour(&self) -> usize {
        self.segments() / self.colours()
    }

    fn colours(&self) -> usize {
        (self.reach + 1).min(self.segments())
    }

    /// The colour of task (and segment) `task`.
    fn colour(&self, task: usize) -> usize {
        task % (self.reach + 1)
    }

    /// The values task `task` may write: from the start of its segment to
    /// the end of the `reach` segments after it, and where those run past
    /// the last particle, the first particles up to where they end.
    fn reach_of(&self, task: usize) -> (Range<usize>, usize) {
        let (segments, step) = (self.segments(), self.reach + 1);
        let ahead = self.bounds[task]..self.bounds[(task + step).min(segments)];
        let wrapped = if task + step > segments { self.bounds[task + step - segments] } else { 0 };
        (ahead, wrapped)
    }

    /// The window of task `task` alone.
    fn window<'a, T>(&self, out: &'a mut [T], task: usize) -> Window<'a, T> {
        let (ahead, wrapped) = self.reach_of(task);
        let (head, rest) = out.split_at_mut(ahead.start);
        Window {
            start: ahead.start,
            ahead: &mut rest[..ahead.len()],
            wrapped: &mut head[..wrapped],
            particles: self.bounds[task]..self.bounds[task + 1],
        }
    }

    /// The windows of one colour: segments `colour, colour + reach + 1, ...`,
    /// each reaching `reach` segments ahead (the last ones wrap round to the
    /// first particles).
    fn windows<'a, T>(&self, out: &'a mut [T], colour: usize) -> Vec<Window<'a, T>> {
        let (head, mut rest) = out.split_at_mut(self.bounds[colour]);
        let mut head = Some(head);
        let mut found = Vec::with_capacity(self.tasks_per_colour() + 1);
        for task in (colour..self.segments()).step_by(self.reach + 1) {
            let (ahead, wrapped) = self.reach_of(task);
            let (mine, tail) = std::mem::take(&mut rest).split_at_mut(ahead.len());
            rest = tail;
            // one window of the colour wraps, over the segments before the colour's first
            let wrapped = if wrapped > 0 { head.take().unwrap_or_default() } else { Default::default() };
            found.push(Window {
                start: ahead.start,
                ahead: mine,
                wrapped,
                particles: self.bounds[task]..self.bounds[task + 1],
            });
        }
        found
    }

    /// The tasks in an order one thread can run them in with the sums the
    /// colours give: the tasks that write a common value (those at most
    /// `reach` segments apart, cyclically) in the order of their colours.
    /// Of the tasks whose turn has come, the next is the one of the least
    /// `task + (reach + 1) * colour`: no task then waits on one more than
    /// `reach * (reach + 1)` segments ahead, so the values a task writes
    /// were written last a few segments before and are still in the caches,
    /// where the colours one after another sweep all the values `reach + 1`
    /// times.
    fn serial_order(&self) -> Vec<usize> {
        let (segments, step) = (self.segments(), self.reach + 1);
        // the tasks sharing a value with `task`, ahead and behind (a pair
        // twice where it is near both ways round, on both sides alike)
        let sharing = move |task: usize| {
            (1..=self.reach)
                .flat_map(move |gap| [(task + gap) % segments, (task + segments - gap) % segments])
                .filter(move |&other| other != task)
        };
        let mut waiting: Vec<usize> = (0..segments)
            .map(|task| sharing(task).filter(|&other| self.colour(other) < self.colour(task)).count())
            .collect();
        let turn = |task: usize| Reverse((task + step * self.colour(task), task));
        let mut due: BinaryHeap<_> = (0..segments).filter(|&t| waiting[t] == 0).map(turn).collect();
        let mut order = Vec::with_capacity(segments);
        while let Some(Reverse((_, task))) = due.pop() {
            order.push(task);
            for next in sharing(task).filter(|&other| self.colour(other) > self.colour(task)) {
                waiting[next] -= 1;
                if waiting[next] == 0 {
                    due.push(turn(next));
                }
            }
        }
        order
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn layouts_give_each_colour_enough_tasks_or_the_most() {
        // too few particles for two tasks of a colour: one segment
        assert_eq!(Layout::new(300, 10), Layout { bounds: vec![0, 300], reach: 0 });
        // a short span: reach 1, segments of MIN_SEGMENT; 39 fit, 19 tasks a
        // colour, rounded down to 18
        let l = Layout::new(10_000, 100);
        assert_eq!((l.reach, l.segments()), (1, 36));
        // a span of a third of the particles (a compact 3D blob): a longer
        // reach splits it into more tasks than two segments could
        let l = Layout::new(15_000, 5_000);
        assert!(l.segments() / (l.reach + 1) >= 2, "{l:?}");
        for (n, span) in [(10_000, 100), (15_000, 5_000), (1_000_000, 5_000)] {
            let l = Layout::new(n, span);
            assert!(l.segments().is_multiple_of(l.reach + 1));
            let tasks = l.segments() / (l.reach + 1);
            assert!(tasks < EVEN_FROM || tasks.is_multiple_of(2), "{l:?}");
            // the segments a task reaches ahead hold the whole span
            let shortest = l.bounds.windows(2).map(|w| w[1] - w[0]).min().unwrap();
            assert!(shortest * l.reach >= span && shortest >= MIN_SEGMENT, "{l:?}");
        }
        // a large state: the fewest colours with enough tasks, not the most
        // tasks (the forward span of the peer workload W1 at 1e6: reach 1
        // gives 312 segments of 3206, 156 tasks a colour, where reach 12
        // would give 288 tasks in thirteen sweeps over the values a pass)
        let l = Layout::new(1_000_000, 3_190);
        assert_eq!((l.reach, l.segments()), (1, 312));
        // enough tasks only at reach 2: not at 1 (55), and not the most (reach 3's 82)
        let l = Layout::new(100_000, 900);
        assert_eq!((l.reach, l.segments() / (l.reach + 1)), (2, 74));
    }

    /// Whether `order` runs every task once and, for each value, the tasks
    /// that write it in the order of their colours, as the colours one
    /// after another do; and the most segments a task runs behind the
    /// task before it in index order.
    fn lag_of_a_colour_faithful_order(l: &Layout, order: &[usize]) -> usize {
        let segments = l.segments();
        let mut position = vec![usize::MAX; segments];
        for (at, &task) in order.iter().enumerate() {
            assert_eq!(position[task], usize::MAX, "task {task} twice in {order:?}");
            position[task] = at;
        }
        assert!(position.iter().all(|&p| p != usize::MAX), "a task left out of {order:?}");
        for value_segment in 0..segments {
            // the writers of a segment: the reach segments before it and itself
            let mut writers: Vec<usize> =
                (0..=l.reach).map(|back| (value_segment + segments - back) % segments).collect();
            writers.sort_by_key(|&t| l.colour(t));
            writers.dedup();
            assert!(
                writers.windows(2).all(|w| position[w[0]] < position[w[1]]),
                "segment {value_segment}: {writers:?}"
            );
        }
        order.iter().enumerate().map(|(at, &task)| at.abs_diff(task)).max().unwrap_or(0)
    }

    #[test]
    fn one_thread_runs_the_tasks_in_the_colours_order_for_each_value_and_close_to_index_order() {
        for (n, span) in [(10_000, 100), (20 * MIN_SEGMENT + 5, 3 * MIN_SEGMENT), (1_000_000, 5_000), (300, 10)] {
            let l = Layout::new(n, span);
            let lag = lag_of_a_colour_faithful_order(&l, &l.serial_order());
            assert!(lag <= l.reach * (l.reach + 1), "{l:?}: lag {lag}");
        }
        // the colours one after another lag by a share of all the segments
        let l = Layout::new(1_000_000, 5_000);
        let by_colour: Vec<usize> = (0..l.colours()).flat_map(|c| (c..l.segments()).step_by(l.reach + 1)).collect();
        assert!(lag_of_a_colour_faithful_order(&l, &by_colour) >= l.segments() / (l.reach + 1) - 1);
    }

    /// The sums of a coloured pass (not through buffers) are the same bits
    /// on one thread, where the tasks run in the serial order, and on two.
    #[test]
    fn a_coloured_pass_gives_the_same_bits_on_one_thread_and_on_two() {
        use tessera_core::Vector;
        // a line of 12000 points, each in range of the 600 on either side:
        // too few for enough tasks at any reach, the most at a reach of 3
        let x: Vec<Vector<2>> = (0..12_000).map(|k| [k as f64 * 0.01, 0.0].into()).collect();
        let list = VerletList::build(&x, 5.995, 0.0, |_, _| Some(5.995));
        let layout = Layout::new(x.len(), list.forward_span());
        assert!(layout.reach >= 2 && layout.tasks_per_colour() >= LANES, "{layout:?}");
        let term = |i: usize, j: usize| 1.0 / (1.0 + i.abs_diff(j) as f64 + i as f64 * 1e-7);
        assert_eq!(sums_on(1, &list, term), sums_on(2, &list, term));
    }

    #[test]
    fn a_compact_blob_goes_through_buffers_with_the_sums_of_a_serial_pass() {
        use tessera_core::Vector;
        // a dense 2D blob: every particle in range of every other, span n/2
        let side = 48;
        let x: Vec<Vector<2>> =
            (0..side * side).map(|k| [(k % side) as f64 * 0.01, (k / side) as f64 * 0.01].into()).collect();
        let list = VerletList::build(&x, 1.0, 0.0, |_, _| Some(1.0));
        assert_eq!(Layout::new(x.len(), list.forward_span()).segments(), 1);
        let mut count = vec![0u32; x.len()];
        for_each_pair(&list, &mut count, |rows, window| {
            for i in rows {
                for &j in list.forward(i) {
                    *window.at(i) += 1;
                    *window.at(j as usize) += 1;
                }
            }
        });
        assert!(count.iter().all(|&c| c as usize == x.len() - 1));
    }

    /// A floating-point sum per particle, as the passes' tests add.
    #[derive(Clone, Default)]
    struct Sum(f64);

    impl Absorb for Sum {
        fn absorb(&mut self, other: &Self) {
            self.0 += other.0;
        }
    }

    /// The bits of each particle's sum of `term(i, j)` over its pairs, from
    /// a pass on `threads` threads.
    fn sums_on(threads: usize, list: &VerletList, term: impl Fn(usize, usize) -> f64 + Sync) -> Vec<u64> {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        let mut sums = vec![Sum::default(); list.len()];
        pool.install(|| {
            for_each_pair(list, &mut sums, |rows, window| {
                for i in rows {
                    for &j in list.forward(i) {
                        let t = term(i, j as usize);
                        window.at(i).0 += t;
                        window.at(j as usize).0 += t;
                    }
                }
            })
        });
        sums.iter().map(|s| s.0.to_bits()).collect()
    }

    /// A pass whose colours would hold five tasks goes through the private
    /// buffers, and its floating-point sums are the same bits on one thread
    /// and on two.
    #[test]
    fn a_pass_of_few_tasks_per_colour_goes_through_buffers_alike_on_any_thread_count() {
        use tessera_core::Vector;
        // a line of 4000 points, each in range of the 399 on either side
        let x: Vec<Vector<2>> = (0..4000).map(|k| [k as f64 * 0.01, 0.0].into()).collect();
        let list = VerletList::build(&x, 3.995, 0.0, |_, _| Some(3.995));
        let layout = Layout::new(x.len(), list.forward_span());
        assert!((2..LANES).contains(&layout.tasks_per_colour()), "{layout:?}");
        let term = |i: usize, j: usize| 1.0 / (1.0 + i.abs_diff(j) as f64);
        let two = sums_on(2, &list, term);
        assert_eq!(sums_on(1, &list, term), two);
        // and they are the sums: the middle point has 399 partners each side
        let middle = f64::from_bits(two[2000]);
        let expected: f64 = (1..=399).map(|g| 2.0 / (1.0 + g as f64)).sum();
        // 798 terms, each sum rounding by at most 2.2e-16 relative
        assert!((middle - expected).abs() < 798.0 * f64::EPSILON * expected, "{middle} vs {expected}");
    }

    #[test]
    fn windows_of_all_colours_visit_every_particle_once_and_reach_far_enough() {
        let n = 20 * MIN_SEGMENT + 5;
        let l = Layout::new(n, 3 * MIN_SEGMENT);
        assert!(l.reach >= 2);
        let mut visits = vec![0usize; n];
        for colour in 0..l.colours() {
            for mut w in l.windows(&mut visits, colour) {
                for i in w.particles.clone() {
                    *w.at(i) += 1;
                    // the farthest forward partner the span allows, cyclically
                    let _ = w.at((i + 3 * MIN_SEGMENT - 1) % n);
                }
            }
        }
        assert!(visits.iter().all(|&c| c == 1));
    }
}
