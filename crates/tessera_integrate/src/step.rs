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
    /// First-order overdamped dynamics; requires a medium drag on every mobile kind.
    Overdamped,
}

impl Integrator {
    /// Whether the scheme is first order in time.
    pub fn is_overdamped(self) -> bool {
        matches!(self, Self::Overdamped)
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
/// state at its start untouched (the caller swaps the two on success).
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
    /// Output: total force on each particle at the start of the step, N.
    pub total_force: &'a mut [Vector<D>],
    /// Output: the drag force (relative and medium) included in `total_force`, N.
    pub drag_force: &'a mut [Vector<D>],
}

/// Advances every particle by `dt`. `first_step` marks the first step of a run
/// (velocity Verlet starts with a half kick). Returns the first guard violation,
/// by packed index; the new state is then partly written and must not be kept.
#[allow(clippy::too_many_arguments)]
pub fn advance<const D: usize, G: GatheredForces<D>>(
    integrator: Integrator,
    dt: Real,
    first_step: bool,
    motion: &[KindMotion],
    kind: &[u16],
    radius: &[Real],
    external: &[Vector<D>],
    forces: &G,
    guard: &Guard,
    state: StepState<D>,
) -> Result<(), GuardViolation> {
    let StepState { position, velocity, next_position, next_velocity, total_force, drag_force } = state;
    let violations: Vec<Option<GuardViolation>> = next_position
        .par_chunks_mut(PARALLEL_CHUNK)
        .zip(next_velocity.par_chunks_mut(PARALLEL_CHUNK))
        .zip(total_force.par_chunks_mut(PARALLEL_CHUNK))
        .zip(drag_force.par_chunks_mut(PARALLEL_CHUNK))
        .enumerate()
        .map(|(chunk, (((nx, nv), f), fd))| {
            let start = chunk * PARALLEL_CHUNK;
            let (x, v) = (&position[start..start + nx.len()], &velocity[start..start + nx.len()]);
            let mut first = None;
            for k in 0..x.len() {
                let i = start + k;
                let m = &motion[kind[i] as usize];
                let ext = external.get(i).copied().unwrap_or_else(Vector::zeros);
                let pair = forces.pair_force(i) + ext;
                let mean = forces.neighbour_mean_velocity(i);
                let relative = |v: &Vector<D>| mean.map_or_else(Vector::zeros, |mean| (mean - v) * m.drag);
                if !m.mobile {
                    fd[k] = relative(&v[k]);
                    f[k] = pair + fd[k];
                    nx[k] = x[k];
                    nv[k] = Vector::zeros();
                    continue;
                }
                let (before, mut vk) = (x[k], v[k]);
                match integrator {
                    Integrator::PaperVerlet | Integrator::VelocityVerlet => {
                        fd[k] = relative(&vk) - vk * m.medium_drag;
                        f[k] = pair + fd[k];
                        let a = f[k] * m.inverse_mass;
                        if integrator == Integrator::PaperVerlet {
                            vk += a * dt;
                        } else {
                            let half = a * (0.5 * dt);
                            let synchronised = if first_step { vk } else { vk + half };
                            vk = synchronised + half;
                        }
                    }
                    Integrator::Overdamped => {
                        let (drive, g) = match mean {
                            Some(mean) => (pair + mean * m.drag, m.drag + m.medium_drag),
                            None => (pair, m.medium_drag),
                        };
                        vk = drive / g;
                        fd[k] = relative(&vk) - vk * m.medium_drag;
                        f[k] = pair + fd[k];
                    }
                }
                nv[k] = vk;
                nx[k] = before + vk * dt;
                if first.is_none() {
                    first = check(i, &before, &nx[k], &nv[k], &f[k], guard.max_step_fraction * radius[i]);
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

#[inline]
fn check<const D: usize>(
    i: usize,
    before: &Vector<D>,
    after: &Vector<D>,
    v: &Vector<D>,
    f: &Vector<D>,
    limit: Real,
) -> Option<GuardViolation> {
    let finite = |w: &Vector<D>| w.iter().all(|c| c.is_finite());
    if !(finite(after) && finite(v) && finite(f)) {
        return Some(GuardViolation {
            index: i,
            quantity: InstabilityQuantity::NonFinite,
            value: Real::NAN,
            limit: Real::MAX,
        });
    }
    // the square root only for a step that fails
    let step2 = (after - before).norm_squared();
    (step2 > limit * limit).then(|| GuardViolation {
        index: i,
        quantity: InstabilityQuantity::StepDisplacement,
        value: step2.sqrt(),
        limit,
    })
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
        let (mut nx, mut nv, mut f, mut fd) =
            (vec![Vector::zeros()], vec![Vector::zeros()], vec![Vector::zeros()], vec![Vector::zeros()]);
        let state = StepState {
            position: &x,
            velocity: &v,
            next_position: &mut nx,
            next_velocity: &mut nv,
            total_force: &mut f,
            drag_force: &mut fd,
        };
        advance(integrator, 0.1, first, &motion, &[0], &[100.0], &[], &Spring(force), &Guard::default(), state)
            .unwrap();
        (nx[0].x, nv[0].x)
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
    }

    #[test]
    fn guard_reports_non_finite_and_large_steps() {
        let motion = [KindMotion { inverse_mass: 1.0, drag: 0.0, medium_drag: 0.0, mobile: true }];
        let run = |force: Real| {
            let (x, v) = (vec![Vector::<2>::zeros(); 3], vec![Vector::zeros(); 3]);
            let mut out = vec![vec![Vector::zeros(); 3]; 4];
            let [nx, nv, f, fd] = &mut out[..] else { unreachable!() };
            let state = StepState {
                position: &x,
                velocity: &v,
                next_position: nx,
                next_velocity: nv,
                total_force: f,
                drag_force: fd,
            };
            advance(
                Integrator::PaperVerlet,
                1.0,
                true,
                &motion,
                &[0; 3],
                &[1.0; 3],
                &[],
                &Spring(force),
                &Guard::default(),
                state,
            )
        };
        let err = run(Real::NAN).unwrap_err();
        assert_eq!((err.index, err.quantity), (0, InstabilityQuantity::NonFinite));
        let err = run(1.0).unwrap_err();
        assert_eq!(err.quantity, InstabilityQuantity::StepDisplacement);
        assert_eq!((err.value, err.limit), (1.0, 0.25));
        assert!(run(0.2).is_ok());
    }
}
