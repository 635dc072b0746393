//! One integration step over packed buffers.

use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use tessera_core::{InstabilityQuantity, PARALLEL_CHUNK, Real, Vector};

use crate::{Guard, GuardViolation};

/// The time-integration scheme.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Integrator {
    /// The paper's Verlet with velocities one step behind the positions.
    #[default]
    PaperVerlet,
    /// Velocity Verlet (kick-drift-kick), drag on the half-step velocity.
    VelocityVerlet,
    /// The paper's Verlet with the drag on the new velocity: eq 10's kick
    /// `m (v' - v) / dt = F + beta (mean - v') - gamma v'`, solved for `v'`,
    /// with the neighbours' mean velocity one step behind as in
    /// [`Self::PaperVerlet`]. The drag then bounds no step: only the
    /// stiffness does (`omega dt < 2`), where the lagged drag of
    /// [`Self::PaperVerlet`] also asks `dt < 2 m / (beta + gamma)` per body.
    /// A numerical choice for drag-dominated scenes, not a reading of the
    /// paper: the equations of motion are the same.
    ImplicitDrag,
    /// First-order overdamped dynamics; requires a medium drag on every mobile kind.
    Overdamped,
}

impl Integrator {
    /// Whether the scheme is first order in time.
    pub fn is_overdamped(self) -> bool {
        matches!(self, Self::Overdamped)
    }

    /// The scheme's name in a scene (`numerics.integrator`).
    pub fn name(self) -> &'static str {
        match self {
            Self::PaperVerlet => "paper_verlet",
            Self::VelocityVerlet => "velocity_verlet",
            Self::ImplicitDrag => "implicit_drag",
            Self::Overdamped => "overdamped",
        }
    }

    /// Whether the drag acts at the particle's velocity at the end of the
    /// step rather than at its start.
    pub fn drags_at_end(self) -> bool {
        matches!(self, Self::ImplicitDrag | Self::Overdamped)
    }
}

/// Mass and drag of a kind, as the integrator needs them.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct KindMotion {
    /// 1 / m, 1/kg.
    pub inverse_mass: Real,
    /// Relative drag beta, kg/s.
    pub drag: Real,
    /// Absolute drag gamma, kg/s.
    pub medium_drag: Real,
    /// Whether particles of the kind move.
    pub mobile: bool,
}

/// The forces gathered for each particle, as the integrator reads them.
pub trait GatheredForces<const D: usize>: Sync {
    /// Sum of pair and wall forces on particle `i`, N.
    fn pair_force(&self, i: usize) -> Vector<D>;
    /// Mean velocity of the drag neighbours of `i`, or `None` when it has none
    /// (or drag is off), m/s.
    fn neighbour_mean_velocity(&self, i: usize) -> Option<Vector<D>>;
}

/// The packed state one step advances. The step reads the state at its start
/// and writes the new state beside it, so that a step that fails leaves the
/// state at its start untouched (the caller swaps the two on success). The
/// step's total and drag forces are not stored: [`step_forces`] gives them,
/// from the same inputs and the two states, to a reader that asks.
#[derive(Debug)]
pub struct StepState<'a, const D: usize> {
    /// Positions at the start of the step, m.
    pub position: &'a [Vector<D>],
    /// Integrator velocity at the start of the step (see the crate docs for
    /// its meaning per scheme), m/s.
    pub velocity: &'a [Vector<D>],
    /// Output: positions at the end of the step, m.
    pub next_position: &'a mut [Vector<D>],
    /// Output: integrator velocity at the end of the step, m/s.
    pub next_velocity: &'a mut [Vector<D>],
}

/// What a step reads besides the forces and the state it advances.
#[derive(Clone, Copy, Debug)]
pub struct StepInputs<'a, const D: usize> {
    /// The scheme.
    pub integrator: Integrator,
    /// The time step, s.
    pub dt: Real,
    /// Whether this is the first step of a run (velocity Verlet starts with a half kick).
    pub first_step: bool,
    /// Mass and drag by kind.
    pub motion: &'a [KindMotion],
    /// Each particle's kind.
    pub kind: &'a [u16],
    /// Each particle's radius, m (the guard's step limit is a fraction of it).
    pub radius: &'a [Real],
    /// External force on each particle, N; empty when there is none.
    pub external: &'a [Vector<D>],
    /// The guard's limits.
    pub guard: &'a Guard,
}

/// Advances every particle by `inputs.dt` under `forces`. Returns the first
/// guard violation, by packed index; the new state is then partly written and
/// must not be kept.
///
/// ```
/// use tessera_core::Vector;
/// use tessera_integrate::{GatheredForces, Guard, Integrator, KindMotion, StepInputs, StepState, advance};
/// struct Push;
/// impl GatheredForces<2> for Push {
///     fn pair_force(&self, _: usize) -> Vector<2> { Vector::<2>::new(1.0, 0.0) }
///     fn neighbour_mean_velocity(&self, _: usize) -> Option<Vector<2>> { None }
/// }
/// let motion = [KindMotion { inverse_mass: 1.0, drag: 0.0, medium_drag: 0.0, mobile: true }];
/// let inputs = StepInputs {
///     integrator: Integrator::PaperVerlet, dt: 0.1, first_step: true, motion: &motion,
///     kind: &[0], radius: &[1.0], external: &[], guard: &Guard::default(),
/// };
/// let (x, v) = ([Vector::<2>::zeros()], [Vector::<2>::zeros()]);
/// let (mut nx, mut nv) = ([Vector::<2>::zeros()], [Vector::<2>::zeros()]);
/// let state = StepState { position: &x, velocity: &v, next_position: &mut nx, next_velocity: &mut nv };
/// advance(&inputs, &Push, state).unwrap();
/// // v = a dt = 0.1, x = v dt = 0.01
/// assert!((nx[0].x - 0.01).abs() < 1e-15 && (nv[0].x - 0.1).abs() < 1e-15);
/// ```
pub fn advance<const D: usize, G: GatheredForces<D>>(
    inputs: &StepInputs<D>,
    forces: &G,
    state: StepState<D>,
) -> Result<(), GuardViolation> {
    // one loop per scheme, with its branches decided outside it
    match inputs.integrator {
        Integrator::PaperVerlet => inputs.run::<FullKick, G>(forces, state),
        Integrator::VelocityVerlet if inputs.first_step => inputs.run::<HalfKicks<true>, G>(forces, state),
        Integrator::VelocityVerlet => inputs.run::<HalfKicks<false>, G>(forces, state),
        Integrator::ImplicitDrag => inputs.run::<ImplicitKick, G>(forces, state),
        Integrator::Overdamped => inputs.run::<Overdamped, G>(forces, state),
    }
}

/// How a scheme turns the forces on a mobile particle into its new velocity.
trait Scheme {
    /// The new velocity from the pair force `pair`, the neighbours' mean
    /// velocity `mean` and the velocity `v` at the start of the step.
    fn kick<const D: usize>(
        pair: Vector<D>,
        mean: Option<Vector<D>>,
        m: &KindMotion,
        v: Vector<D>,
        dt: Real,
    ) -> Vector<D>;
}

/// The drag of eqs 8 and 11 on a particle moving at `v`: relative (towards
/// the neighbours' mean velocity) and medium.
#[inline]
fn drag_at<const D: usize>(mean: Option<Vector<D>>, m: &KindMotion, v: &Vector<D>) -> Vector<D> {
    relative_drag(mean, m, v) - v * m.medium_drag
}

/// The relative drag of eq 11 alone, towards the neighbours' mean velocity
/// (none without neighbours).
#[inline]
fn relative_drag<const D: usize>(mean: Option<Vector<D>>, m: &KindMotion, v: &Vector<D>) -> Vector<D> {
    mean.map_or_else(Vector::zeros, |mean| (mean - v) * m.drag)
}

/// [`Integrator::PaperVerlet`]: eq 10 in its velocity form, one whole kick
/// with the force at the start.
struct FullKick;

impl Scheme for FullKick {
    #[inline]
    fn kick<const D: usize>(
        pair: Vector<D>,
        mean: Option<Vector<D>>,
        m: &KindMotion,
        v: Vector<D>,
        dt: Real,
    ) -> Vector<D> {
        let drag = drag_at(mean, m, &v);
        v + (pair + drag) * m.inverse_mass * dt
    }
}

/// [`Integrator::ImplicitDrag`]: one whole kick with the pair force at the
/// start and the drag at the new velocity, `v' = (v + (F + beta mean) dt / m)
/// / (1 + (beta + gamma) dt / m)` (beta only with drag neighbours).
struct ImplicitKick;

impl Scheme for ImplicitKick {
    #[inline]
    fn kick<const D: usize>(
        pair: Vector<D>,
        mean: Option<Vector<D>>,
        m: &KindMotion,
        v: Vector<D>,
        dt: Real,
    ) -> Vector<D> {
        let rate = m.inverse_mass * dt;
        match mean {
            Some(mean) => (v + (pair + mean * m.drag) * rate) / (1.0 + (m.drag + m.medium_drag) * rate),
            None => (v + pair * rate) / (1.0 + m.medium_drag * rate),
        }
    }
}

/// [`Integrator::VelocityVerlet`]: the half kick that ends the last step
/// (none on the first step of a run), then the half kick that starts this one.
struct HalfKicks<const FIRST: bool>;

impl<const FIRST: bool> Scheme for HalfKicks<FIRST> {
    #[inline]
    fn kick<const D: usize>(
        pair: Vector<D>,
        mean: Option<Vector<D>>,
        m: &KindMotion,
        v: Vector<D>,
        dt: Real,
    ) -> Vector<D> {
        let drag = drag_at(mean, m, &v);
        let half = (pair + drag) * m.inverse_mass * (0.5 * dt);
        let synchronised = if FIRST { v } else { v + half };
        synchronised + half
    }
}

/// [`Integrator::Overdamped`]: the velocity at which drag balances the force.
struct Overdamped;

impl Scheme for Overdamped {
    #[inline]
    fn kick<const D: usize>(
        pair: Vector<D>,
        mean: Option<Vector<D>>,
        m: &KindMotion,
        _: Vector<D>,
        _: Real,
    ) -> Vector<D> {
        match mean {
            Some(mean) => (pair + mean * m.drag) / (m.drag + m.medium_drag),
            None => pair / m.medium_drag,
        }
    }
}

impl<const D: usize> StepInputs<'_, D> {
    fn run<S: Scheme, G: GatheredForces<D>>(&self, forces: &G, state: StepState<D>) -> Result<(), GuardViolation> {
        let StepState { position, velocity, next_position, next_velocity } = state;
        let violations: Vec<Option<GuardViolation>> = next_position
            .par_chunks_mut(PARALLEL_CHUNK)
            .zip(next_velocity.par_chunks_mut(PARALLEL_CHUNK))
            .enumerate()
            .map(|(chunk, (nx, nv))| {
                let start = chunk * PARALLEL_CHUNK;
                let chunk = start..start + nx.len();
                let (x, v) = (&position[chunk.clone()], &velocity[chunk.clone()]);
                let (kind, radius) = (&self.kind[chunk.clone()], &self.radius[chunk]);
                let mut first = None;
                for k in 0..x.len() {
                    let i = start + k;
                    let m = &self.motion[kind[k] as usize];
                    let pair = self.applied(forces, i);
                    if !m.mobile {
                        nx[k] = x[k];
                        nv[k] = Vector::zeros();
                        continue;
                    }
                    let vk = S::kick(pair, forces.neighbour_mean_velocity(i), m, v[k], self.dt);
                    nv[k] = vk;
                    nx[k] = x[k] + vk * self.dt;
                    // one comparison in the common case: a non-finite force or
                    // velocity makes the step non-finite, which fails it too
                    // (a drag that is not finite comes of a velocity that is not)
                    let limit = self.guard.max_step_fraction * radius[k];
                    let step2 = (nx[k] - x[k]).norm_squared();
                    if !(step2 <= limit * limit) && first.is_none() {
                        first = Some(violation(i, step2, &[nx[k], nv[k], pair], limit));
                    }
                }
                first
            })
            .collect();
        match violations.into_iter().flatten().next() {
            Some(v) => Err(v),
            None => Ok(()),
        }
    }

    /// The pair and wall forces on `i` and its external force, N.
    #[inline]
    fn applied<G: GatheredForces<D>>(&self, forces: &G, i: usize) -> Vector<D> {
        forces.pair_force(i) + self.external.get(i).copied().unwrap_or_else(Vector::zeros)
    }
}

/// The forces of one step on particle `i`, as [`advance`] applied them:
/// the total force (pair, wall, external and drag) and the drag part of it
/// (relative and medium; the relative drag alone on a particle that does
/// not move), N. `start` and `end` are the particle's integrator velocity at
/// the start and at the end of the step (the drag acts at the end in the
/// overdamped and implicit-drag schemes, at the start in the others), and `inputs` and
/// `forces` are those the step read. The step stores neither force, so a
/// scene that reads none pays for none.
///
/// ```
/// use tessera_core::Vector;
/// use tessera_integrate::{GatheredForces, Guard, Integrator, KindMotion, StepInputs, step_forces};
/// struct Push;
/// impl GatheredForces<2> for Push {
///     fn pair_force(&self, _: usize) -> Vector<2> { Vector::<2>::new(1.0, 0.0) }
///     fn neighbour_mean_velocity(&self, _: usize) -> Option<Vector<2>> { None }
/// }
/// let motion = [KindMotion { inverse_mass: 1.0, drag: 0.0, medium_drag: 0.5, mobile: true }];
/// let inputs = StepInputs {
///     integrator: Integrator::PaperVerlet, dt: 0.1, first_step: false, motion: &motion,
///     kind: &[0], radius: &[1.0], external: &[], guard: &Guard::default(),
/// };
/// let (start, end) = (Vector::<2>::new(2.0, 0.0), Vector::<2>::new(2.0, 0.0));
/// let (total, drag) = step_forces(&inputs, &Push, 0, start, end);
/// // medium drag -gamma v = -1 at the start velocity
/// assert_eq!((total.x, drag.x), (0.0, -1.0));
/// ```
pub fn step_forces<const D: usize, G: GatheredForces<D>>(
    inputs: &StepInputs<D>,
    forces: &G,
    i: usize,
    start: Vector<D>,
    end: Vector<D>,
) -> (Vector<D>, Vector<D>) {
    let m = &inputs.motion[inputs.kind[i] as usize];
    let pair = inputs.applied(forces, i);
    let mean = forces.neighbour_mean_velocity(i);
    let drag = if !m.mobile {
        relative_drag(mean, m, &start)
    } else if inputs.integrator.drags_at_end() {
        drag_at(mean, m, &end)
    } else {
        drag_at(mean, m, &start)
    };
    (pair + drag, drag)
}

/// What broke the guard for particle `i`, whose step (squared) `step2`
/// failed the comparison with `limit`: a non-finite position, velocity or
/// force, or else a step too long.
#[cold]
fn violation<const D: usize>(i: usize, step2: Real, state: &[Vector<D>], limit: Real) -> GuardViolation {
    if state.iter().any(|w| w.iter().any(|c| !c.is_finite())) {
        GuardViolation { index: i, quantity: InstabilityQuantity::NonFinite, value: Real::NAN, limit: Real::MAX }
    } else {
        GuardViolation { index: i, quantity: InstabilityQuantity::StepDisplacement, value: step2.sqrt(), limit }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    struct Spring(Real);
    impl GatheredForces<2> for Spring {
        fn pair_force(&self, _: usize) -> Vector<2> {
            Vector::<2>::new(self.0, 0.0)
        }
        fn neighbour_mean_velocity(&self, _: usize) -> Option<Vector<2>> {
            None
        }
    }

    fn one_step(integrator: Integrator, first: bool, force: Real) -> (Real, Real) {
        let motion = [KindMotion { inverse_mass: 0.5, drag: 0.0, medium_drag: 1.0, mobile: true }];
        let (x, v) = (vec![Vector::<2>::new(1.0, 0.0)], vec![Vector::<2>::new(2.0, 0.0)]);
        let (mut nx, mut nv) = (vec![Vector::zeros()], vec![Vector::zeros()]);
        let state = StepState { position: &x, velocity: &v, next_position: &mut nx, next_velocity: &mut nv };
        let inputs = StepInputs {
            integrator,
            dt: 0.1,
            first_step: first,
            motion: &motion,
            kind: &[0],
            radius: &[100.0],
            external: &[],
            guard: &Guard::default(),
        };
        advance(&inputs, &Spring(force), state).unwrap();
        (nx[0].x, nv[0].x)
    }

    #[test]
    fn each_scheme_is_named_as_a_scene_names_it() {
        for integrator in
            [Integrator::PaperVerlet, Integrator::VelocityVerlet, Integrator::ImplicitDrag, Integrator::Overdamped]
        {
            assert_eq!(serde_json::to_string(&integrator).unwrap(), format!("\"{}\"", integrator.name()));
        }
    }

    #[test]
    fn schemes_take_their_documented_first_step() {
        // a = (F - gamma v) / m = (4 - 2) / 2 = 1
        let (x, v) = one_step(Integrator::PaperVerlet, true, 4.0);
        assert!((v - 2.1).abs() < 1e-15 && (x - 1.21).abs() < 1e-15);
        let (x, v) = one_step(Integrator::VelocityVerlet, true, 4.0);
        assert!((v - 2.05).abs() < 1e-15 && (x - 1.205).abs() < 1e-15);
        // overdamped: v = F / gamma = 4
        let (x, v) = one_step(Integrator::Overdamped, true, 4.0);
        assert!((v - 4.0).abs() < 1e-15 && (x - 1.4).abs() < 1e-15);
        // implicit drag: v' = (2 + 4 * 0.05) / (1 + 0.05) = 2.2 / 1.05
        let (x, v) = one_step(Integrator::ImplicitDrag, true, 4.0);
        assert!((v - 2.2 / 1.05).abs() < 1e-15 && (x - (1.0 + 0.22 / 1.05)).abs() < 1e-15);
    }

    /// A body on a spring under a drag 100 times critical, at a step 50
    /// times the lagged drag's limit `2 m / c`: the implicit drag stays stable
    /// and relaxes it as the overdamped law `x = x0 exp(-k t / c)` does, to
    /// within the error of Euler's method at `h = k dt / c = 0.0025` over
    /// the N = 400 steps of one relaxation time (`N h^2 / 2 = 1.25e-3`;
    /// the inertia, `m / (c dt) = 0.01` of the drag per step, adds far
    /// less), where the paper's Verlet at that step diverges.
    #[test]
    fn implicit_drag_relaxes_a_heavily_damped_spring_at_a_long_step() {
        let (k, mass) = (1.0, 1.0);
        let c = 200.0 * (k * mass as Real).sqrt(); // xi = 100
        let dt = 50.0 * 2.0 * mass / c; // 50 times the lagged limit
        let motion = [KindMotion { inverse_mass: 1.0 / mass, drag: 0.0, medium_drag: c, mobile: true }];
        struct Hooke(Real, Real);
        impl GatheredForces<2> for Hooke {
            fn pair_force(&self, _: usize) -> Vector<2> {
                Vector::<2>::new(-self.0 * self.1, 0.0)
            }
            fn neighbour_mean_velocity(&self, _: usize) -> Option<Vector<2>> {
                None
            }
        }
        let relax = |integrator: Integrator| {
            let (mut x, mut v) = (vec![Vector::<2>::new(1.0, 0.0)], vec![Vector::<2>::zeros()]);
            let steps = (c / k / dt).round() as usize; // one relaxation time
            for n in 0..steps {
                let (mut nx, mut nv) = (vec![Vector::zeros()], vec![Vector::zeros()]);
                let inputs = StepInputs {
                    integrator,
                    dt,
                    first_step: n == 0,
                    motion: &motion,
                    kind: &[0],
                    radius: &[Real::MAX],
                    external: &[],
                    guard: &Guard::default(),
                };
                let state = StepState { position: &x, velocity: &v, next_position: &mut nx, next_velocity: &mut nv };
                advance(&inputs, &Hooke(k, x[0].x), state).ok()?;
                (x, v) = (nx, nv);
            }
            Some(x[0].x)
        };
        let implicit = relax(Integrator::ImplicitDrag).unwrap();
        let exact = (-1.0 as Real).exp();
        assert!((implicit / exact - 1.0).abs() < 2e-3, "{implicit} against {exact}");
        assert!(relax(Integrator::PaperVerlet).is_none_or(|x| !x.is_finite() || x.abs() > 1e3));
    }

    #[test]
    fn guard_reports_non_finite_and_large_steps() {
        let motion = [KindMotion { inverse_mass: 1.0, drag: 0.0, medium_drag: 0.0, mobile: true }];
        let run = |force: Real| {
            let (x, v) = (vec![Vector::<2>::zeros(); 3], vec![Vector::zeros(); 3]);
            let (mut nx, mut nv) = (vec![Vector::zeros(); 3], vec![Vector::zeros(); 3]);
            let state = StepState { position: &x, velocity: &v, next_position: &mut nx, next_velocity: &mut nv };
            let inputs = StepInputs {
                integrator: Integrator::PaperVerlet,
                dt: 1.0,
                first_step: true,
                motion: &motion,
                kind: &[0; 3],
                radius: &[1.0; 3],
                external: &[],
                guard: &Guard::default(),
            };
            advance(&inputs, &Spring(force), state)
        };
        let err = run(Real::NAN).unwrap_err();
        assert_eq!((err.index, err.quantity), (0, InstabilityQuantity::NonFinite));
        let err = run(1.0).unwrap_err();
        assert_eq!(err.quantity, InstabilityQuantity::StepDisplacement);
        assert_eq!((err.value, err.limit), (1.0, 0.25));
        assert!(run(0.2).is_ok());
    }

    /// The forces `step_forces` gives are those the step applied: the
    /// velocity change of each explicit scheme is the total force's impulse
    /// (to rounding), the overdamped velocity balances it to zero, and a
    /// fixed particle feels its relative drag alone.
    #[test]
    fn step_forces_are_the_forces_the_step_applied() {
        let motion = [
            KindMotion { inverse_mass: 0.5, drag: 0.3, medium_drag: 1.0, mobile: true },
            KindMotion { inverse_mass: 0.5, drag: 0.3, medium_drag: 1.0, mobile: false },
        ];
        let mean = Vector::<2>::new(-1.0, 0.5);
        struct Pushed(Vector<2>);
        impl GatheredForces<2> for Pushed {
            fn pair_force(&self, _: usize) -> Vector<2> {
                Vector::<2>::new(4.0, -1.0)
            }
            fn neighbour_mean_velocity(&self, _: usize) -> Option<Vector<2>> {
                Some(self.0)
            }
        }
        let (dt, start) = (0.1, Vector::<2>::new(2.0, 1.0));
        for integrator in
            [Integrator::PaperVerlet, Integrator::VelocityVerlet, Integrator::ImplicitDrag, Integrator::Overdamped]
        {
            for first_step in [true, false] {
                let inputs = StepInputs {
                    integrator,
                    dt,
                    first_step,
                    motion: &motion,
                    kind: &[0, 1],
                    radius: &[100.0; 2],
                    external: &[Vector::<2>::new(0.0, 2.0); 2],
                    guard: &Guard::default(),
                };
                let (x, v) = (vec![Vector::<2>::zeros(); 2], vec![start; 2]);
                let (mut nx, mut nv) = (vec![Vector::zeros(); 2], vec![Vector::zeros(); 2]);
                let state = StepState { position: &x, velocity: &v, next_position: &mut nx, next_velocity: &mut nv };
                advance(&inputs, &Pushed(mean), state).unwrap();
                let (total, drag) = step_forces(&inputs, &Pushed(mean), 0, start, nv[0]);
                let pair = Vector::<2>::new(4.0, 1.0);
                assert!((total - drag - pair).norm() < 1e-15, "{integrator:?}: total = pair + external + drag");
                // the impulse of the force the step took: a whole kick, one
                // half kick on a run's first step, two halves after it
                let impulse = match (integrator, first_step) {
                    (Integrator::Overdamped, _) => Vector::zeros(),
                    (Integrator::VelocityVerlet, true) => total * 0.5 * 0.5 * dt,
                    _ => total * 0.5 * dt,
                };
                let expected = if integrator.is_overdamped() { Vector::zeros() } else { nv[0] - start };
                assert!((expected - impulse).norm() < 1e-14, "{integrator:?} {first_step}: {expected} {impulse}");
                if integrator.is_overdamped() {
                    assert!(total.norm() < 1e-14, "the overdamped velocity balances the forces: {total}");
                }
                let (fixed_total, fixed_drag) = step_forces(&inputs, &Pushed(mean), 1, start, nv[1]);
                assert_eq!(fixed_drag, (mean - start) * 0.3, "a fixed particle: relative drag alone");
                assert_eq!(fixed_total, pair + fixed_drag);
            }
        }
    }

    /// A ring of particles joined by springs `k`, each dragged by eq 11
    /// towards its two neighbours' mean velocity, in its alternating mode
    /// (neighbours opposite, the mode of the highest frequency, `2 omega`
    /// with `omega^2 = k / m`). Under the implicit drag the neighbours' mean
    /// lags a step, and the mode's amplification matrix has the bound
    /// `omega dt < 1` (`2 omega dt < 2`) at every drag: the drag taken at
    /// the new velocity does not lift the stiffness's bound, which is why
    /// the critical-step estimate of the scheme counts the stiffness alone.
    /// Just below the bound the mode decays and just above it grows, at
    /// `beta dt / m` = 1, 10 and 100.
    #[test]
    fn implicit_drag_leaves_a_springy_rings_alternating_mode_at_the_stiffness_bound() {
        const N: usize = 16;
        struct Ring<'a> {
            k: Real,
            x: &'a [Vector<2>],
            v: &'a [Vector<2>],
        }
        impl GatheredForces<2> for Ring<'_> {
            fn pair_force(&self, i: usize) -> Vector<2> {
                let (before, after) = (self.x[(i + N - 1) % N], self.x[(i + 1) % N]);
                (before + after - self.x[i] * 2.0) * self.k
            }
            fn neighbour_mean_velocity(&self, i: usize) -> Option<Vector<2>> {
                Some((self.v[(i + N - 1) % N] + self.v[(i + 1) % N]) * 0.5)
            }
        }
        // the largest displacement after `steps` steps from an alternating
        // one of 1, or once it passes 1e3
        let amplitude = |omega_dt: Real, drag_per_step: Real, steps: usize| {
            let (k, mass, dt) = (1.0, 1.0, omega_dt);
            let motion = [KindMotion {
                inverse_mass: 1.0 / mass,
                drag: drag_per_step * mass / dt,
                medium_drag: 0.0,
                mobile: true,
            }];
            let mut x: Vec<Vector<2>> =
                (0..N).map(|i| Vector::<2>::new(if i % 2 == 0 { 1.0 } else { -1.0 }, 0.0)).collect();
            let mut v = vec![Vector::<2>::zeros(); N];
            for _ in 0..steps {
                let (mut nx, mut nv) = (vec![Vector::zeros(); N], vec![Vector::zeros(); N]);
                let inputs = StepInputs {
                    integrator: Integrator::ImplicitDrag,
                    dt,
                    first_step: false,
                    motion: &motion,
                    kind: &[0; N],
                    radius: &[Real::MAX; N],
                    external: &[],
                    guard: &Guard::default(),
                };
                let forces = Ring { k, x: &x, v: &v };
                let state = StepState { position: &x, velocity: &v, next_position: &mut nx, next_velocity: &mut nv };
                advance(&inputs, &forces, state).unwrap();
                (x, v) = (nx, nv);
                if x[0].x.abs() > 1e3 {
                    break; // grown: stop before it overflows
                }
            }
            x.iter().map(|x| x.x.abs()).fold(0.0, Real::max)
        };
        for drag_per_step in [1.0, 10.0, 100.0] {
            // at 1.02 the growth per step is 1.0008 at the heaviest drag
            // (eigenvalue of the mode's 2x2 matrix), e^32 over 4e4 steps
            let (below, above) = (amplitude(0.98, drag_per_step, 40_000), amplitude(1.02, drag_per_step, 40_000));
            assert!(below < 1.0, "omega dt 0.98, beta dt / m {drag_per_step}: {below}");
            assert!(above > 100.0, "omega dt 1.02, beta dt / m {drag_per_step}: {above}");
        }
    }
}
