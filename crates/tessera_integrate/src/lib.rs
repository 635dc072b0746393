//! # tessera_integrate
//!
//! Time integration on packed slices, and the stability guard.
//!
//! * [`Integrator::PaperVerlet`]: the paper's Verlet (eq 10) with the drag velocity
//!   one step behind the positions, `v_n = (x_n - x_{n-1}) / dt`. Written in its
//!   equivalent velocity form `v_{n+1} = v_n + a_n dt; x_{n+1} = x_n + v_{n+1} dt`,
//!   which is `x_{n+1} = 2 x_n - x_{n-1} + a_n dt^2` with `x_{-1} = x_0 - v_0 dt`.
//! * [`Integrator::VelocityVerlet`]: kick-drift-kick with a half kick at the start,
//!   velocity-dependent forces evaluated with the half-step velocity (the
//!   LAMMPS `fix nve` + `fix viscous` order).
//! * [`Integrator::ImplicitDrag`]: the paper's Verlet with the drag at the new
//!   velocity (point-implicit, the neighbours' mean velocity still one step
//!   behind), so that only the stiffness bounds the step.
//! * [`Integrator::Overdamped`]: first order, `(gamma + beta) v = F + beta * mean
//!   neighbour velocity`, which needs an absolute medium drag gamma.
//!
//! The guard checks every new state: non-finite values and displacements above a
//! per-step limit are reported as a [`GuardViolation`] naming the particle.

mod guard;
mod step;

pub use guard::{Guard, GuardViolation};
pub use step::{GatheredForces, Integrator, KindMotion, StepInputs, StepState, advance, step_forces};
