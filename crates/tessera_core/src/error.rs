//! Typed errors shared across crates.
//!
//! A bad parameter names its field, value and the rule it broke; an unstable
//! simulation names the step, the time, the particle pair, the quantity and the limit.

use std::fmt;

use crate::{ParticleId, Real};

/// A parameter outside its admissible range.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("{field}: {rule}, got {value}")]
pub struct ParameterError {
    /// Path of the offending field, e.g. `kinds.C.youngs_modulus`.
    pub field: String,
    /// The offending value, as written.
    pub value: String,
    /// The rule it broke, e.g. `must be finite and > 0`.
    pub rule: String,
}

impl ParameterError {
    /// Builds an error for `field` holding `value` that breaks `rule`.
    pub fn new(field: impl Into<String>, value: impl fmt::Display, rule: impl Into<String>) -> Self {
        Self { field: field.into(), value: value.to_string(), rule: rule.into() }
    }
}

/// Which limit an unstable simulation broke.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum InstabilityQuantity {
    /// A position, velocity or force became NaN or infinite.
    NonFinite,
    /// A particle moved more than the per-step displacement limit.
    StepDisplacement,
    /// The time step exceeds the critical step of the current configuration.
    TimeStep,
}

impl fmt::Display for InstabilityQuantity {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Self::NonFinite => "non-finite state",
            Self::StepDisplacement => "displacement in one step",
            Self::TimeStep => "time step above the critical step",
        })
    }
}

/// A simulation that went unstable: where, when and why.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error(
    "simulation unstable at step {step} (t = {time:.6e} s): {quantity} for particle {particle:?}{partner} \
     (value {value:.6e}, limit {limit:.6e}){hint}",
    partner = match .partner { Some(p) => format!(" paired with particle {}", p.0), None => String::new() },
    particle = .particle.0,
    hint = if .hint.is_empty() { String::new() } else { format!("; {}", .hint) }
)]
pub struct InstabilityError {
    /// The step at which the limit was broken (the step being taken).
    pub step: u64,
    /// Simulated time at the start of that step, s.
    pub time: Real,
    /// The particle that broke the limit.
    pub particle: ParticleId,
    /// Its neighbour with the strongest interaction, where one exists.
    pub partner: Option<ParticleId>,
    /// Which limit was broken.
    pub quantity: InstabilityQuantity,
    /// The value that broke it (m for displacements, s for time steps).
    pub value: Real,
    /// The limit.
    pub limit: Real,
    /// What to change, in words.
    pub hint: String,
}
