//! The stability guard's limits and what it reports.

use serde::{Deserialize, Serialize};
use tessera_core::{InstabilityQuantity, Real};

/// Limits checked after every step.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Guard {
    /// Largest displacement of a particle in one step, as a fraction of its radius.
    pub max_step_fraction: Real,
}

impl Default for Guard {
    fn default() -> Self {
        Self { max_step_fraction: 0.25 }
    }
}

/// The first particle (lowest packed index) that broke a limit.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GuardViolation {
    /// Packed index of the particle.
    pub index: usize,
    /// Which limit.
    pub quantity: InstabilityQuantity,
    /// The value that broke it.
    pub value: Real,
    /// The limit.
    pub limit: Real,
}
