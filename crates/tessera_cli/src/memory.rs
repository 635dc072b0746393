//! What memory a run will need, against what the machine has: a scene too
//! large is refused before it is built, naming what sets its size, instead
//! of failing an allocation (an abort, exit 134, no field named) or swapping.

use tessera_core::Real;

use crate::error::CliError;

/// Bytes a particle holds at a run's peak, rounded up: the peaks measured
/// under GNU time are at most 887 bytes a particle (W2 at 1e5; W1 at 1e6,
/// 504), `docs/performance.md`.
pub const PEAK_BYTES_PER_PARTICLE: u64 = 1024;

/// The memory this machine has available now, bytes (Linux's
/// `MemAvailable`); `None` where it cannot be read.
pub fn available() -> Option<u64> {
    std::fs::read_to_string("/proc/meminfo").ok().as_deref().and_then(mem_available)
}

/// `MemAvailable` of a `/proc/meminfo` text, bytes.
fn mem_available(meminfo: &str) -> Option<u64> {
    let line = meminfo.lines().find_map(|l| l.strip_prefix("MemAvailable:"))?;
    let kib: u64 = line.trim().strip_suffix("kB")?.trim().parse().ok()?;
    Some(kib.saturating_mul(1024))
}

/// The most particles that fit in `available` bytes (none known: no limit).
pub fn particles_that_fit(available: Option<u64>) -> u64 {
    available.map_or(u64::MAX, |a| a / PEAK_BYTES_PER_PARTICLE)
}

/// Refuses the particles a scene makes (`count`) where they would not fit
/// in the memory available, naming what sets the count.
pub fn scene_fits(count: usize, resolution: f64) -> Result<(), CliError> {
    let what = if resolution == 1.0 {
        "builders".to_string()
    } else {
        format!("builders at numerics.resolution = {resolution}")
    };
    fits(count, available(), &what)
}

/// Refuses `n` particles that would not fit in the memory `available` (none
/// known: no check), naming `what` sets the count: a run past it would swap
/// or be killed, or fail to allocate, instead of saying why.
pub fn fits(n: usize, available: Option<u64>, what: &str) -> Result<(), CliError> {
    let need = (n as u64).saturating_mul(PEAK_BYTES_PER_PARTICLE);
    match available {
        Some(available) if need > available => {
            let gib = |bytes: u64| bytes as Real / (1u64 << 30) as Real;
            Err(CliError::BadInput(format!(
                "{what}: {n} particles need about {:.1} GiB at the run's peak ({PEAK_BYTES_PER_PARTICLE} bytes a \
                 particle), more than the {:.1} GiB this machine has available",
                gib(need),
                gib(available)
            )))
        }
        _ => Ok(()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_available_memory_is_read_from_meminfo() {
        let meminfo = "MemTotal:       16316412 kB\nMemFree:         1200000 kB\nMemAvailable:    8000000 kB\n";
        assert_eq!(mem_available(meminfo), Some(8_000_000 * 1024));
        assert_eq!(mem_available("MemTotal: 5 kB\n"), None);
        assert_eq!(mem_available("MemAvailable: lots\n"), None);
    }

    /// A count is refused past the memory available, with the field, the
    /// value and both sizes in the message, and let through where no size
    /// is known.
    #[test]
    fn a_count_past_the_available_memory_is_bad_input() {
        let gib = 1u64 << 30;
        assert!(fits(1_000_000, Some(2 * gib), "--n").is_ok());
        let e = fits(4_000_000, Some(2 * gib), "--n").unwrap_err();
        assert_eq!(e.exit_code(), 2);
        assert_eq!(
            e.to_string(),
            "--n: 4000000 particles need about 3.8 GiB at the run's peak (1024 bytes a particle), \
             more than the 2.0 GiB this machine has available"
        );
        assert!(fits(usize::MAX, None, "--n").is_ok());
        assert_eq!(particles_that_fit(Some(2 * gib)), 2 * 1024 * 1024);
    }
}
