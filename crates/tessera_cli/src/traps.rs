//! What `tessera check` warns about before a run: the traps a scene can
//! fall into that are not errors, each caught by a number the scene implies
//! (steps, neighbours, speeds, sizes, the step against the bundled scenes').
//! Every warning names what to look at.

use tessera_core::Real;

/// More expected steps than this is a day or more of running on a core:
/// more likely a unit than an intent.
pub const MANY_STEPS: u64 = 100_000_000;

/// Wall speeds a tissue experiment plausibly uses, m/s: the paper's plates
/// move at 0.025-2.5 um/s; the bundled quick scenes at 25-30 um/s.
pub const PLAUSIBLE_SPEED: (Real, Real) = (1e-9, 1e-2);

/// Sizes a scene of cells plausibly spans, m: one particle (0.1 um) to a
/// tissue of a centimetre.
pub const PLAUSIBLE_EXTENT: (Real, Real) = (1e-8, 1e-2);

/// The bundled scenes' kinds: Table 4's round cell with the membrane's
/// E = 1e7 Pa, as `examples/scenes/round_cell_compression.json` sets them.
pub const BUNDLED_KINDS: &str = r#"kinds={"materials":["table4_round_E1.5kPa"],"set":{"M":{"youngs_modulus":1e7}}}"#;

/// A step this many times below the bundled kinds' is worth a sentence.
pub const STEP_RATIO: Real = 5.0;

/// The warning for `total` expected steps, if they are many.
pub fn many_steps(total: u64, simulated: Real) -> Option<String> {
    (total > MANY_STEPS && total != u64::MAX).then(|| {
        format!(
            "warning: about {total:.3e} steps expected for {simulated:.3e} s simulated, more than {MANY_STEPS:.0e}: \
             check the units of the wall speeds and the phases' times (a speed in m/s in a scene whose \
             length_unit is \"um\" is a million times too slow)",
            total = total as f64,
            MANY_STEPS = MANY_STEPS as f64
        )
    })
}

/// The warning for a scene of several particles of which none is within
/// reach of another.
pub fn no_neighbours(entries: usize, particles: usize) -> Option<String> {
    (entries == 0 && particles > 1).then(|| {
        "warning: neighbour entries: 0, so no two particles are within reach of each other and nothing \
         interacts: check length_unit (a micrometre scene read in metres sets its particles a million \
         radii apart)"
            .to_string()
    })
}

/// Warnings for wall speeds outside [`PLAUSIBLE_SPEED`]: `(field, speed in m/s)`.
pub fn implausible_speeds(speeds: &[(String, Real)], length_unit: &str) -> Vec<String> {
    speeds
        .iter()
        .filter(|(_, v)| *v > 0.0 && !(PLAUSIBLE_SPEED.0..=PLAUSIBLE_SPEED.1).contains(v))
        .map(|(field, v)| {
            format!(
                "warning: {field}: a wall speed of {v:.3e} m/s is outside what tissue experiments use \
                 ({:.0e} to {:.0e} m/s); this scene's lengths are in {length_unit}, so its speeds are in \
                 {length_unit}/s",
                PLAUSIBLE_SPEED.0, PLAUSIBLE_SPEED.1
            )
        })
        .collect()
}

/// The warning for particles spanning `extent` metres, if that is no size
/// of cells.
pub fn implausible_extent(extent: Real, particles: usize, length_unit: &str) -> Option<String> {
    let plausible = (PLAUSIBLE_EXTENT.0..=PLAUSIBLE_EXTENT.1).contains(&extent);
    (particles > 1 && extent.is_finite() && !plausible).then(|| {
        format!(
            "warning: the particles span {extent:.3e} m, outside the sizes of cells and tissues ({:.0e} to {:.0e} m): \
             check length_unit (this scene's is \"{length_unit}\")",
            PLAUSIBLE_EXTENT.0, PLAUSIBLE_EXTENT.1
        )
    })
}

/// The warning for a critical step `dt` (set by `source`) far below
/// `bundled`, the step the same scene has with the bundled scenes' kinds,
/// with the kinds' parameters that differ from theirs.
pub fn small_step(dt: Real, source: &str, bundled: Real, differences: &[String]) -> Option<String> {
    (dt * STEP_RATIO < bundled).then(|| {
        let why = if differences.is_empty() {
            String::new()
        } else {
            format!("; its kinds differ in {}", differences.join(", "))
        };
        format!(
            "warning: the critical step, {dt:.3e} s (set by {source}), is {:.0} times below the {bundled:.3e} s \
             this scene has with the bundled scenes' kinds (materials table4_round_E1.5kPa, E_M = 1e7 Pa){why}: \
             a larger drag or a smaller mass shortens the step",
            bundled / dt
        )
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_trap_is_caught_on_its_side_of_the_line() {
        assert!(many_steps(4_934_407_040, 1.2e1).is_some_and(|w| w.contains("4.934e9 steps")));
        assert!(many_steps(12_095, 0.3).is_none());
        assert!(no_neighbours(0, 790).is_some() && no_neighbours(0, 1).is_none() && no_neighbours(10, 790).is_none());
        let speeds =
            [("protocol[1].walls.plate".to_string(), 2.5e-13), ("protocol[2].walls.plate".to_string(), 2.5e-7)];
        let warned = implausible_speeds(&speeds, "um");
        assert_eq!(warned.len(), 1);
        assert!(warned[0].starts_with("warning: protocol[1].walls.plate: a wall speed of 2.500e-13 m/s"));
        assert!(implausible_extent(15.3, 790, "m").is_some() && implausible_extent(15.3e-6, 790, "um").is_none());
        assert!(small_step(1e-6, "the M-M pair", 2.5e-5, &["beta".into()]).is_some_and(|w| w.contains("25 times")));
        assert!(small_step(2.4e-5, "the M-M pair", 2.5e-5, &[]).is_none());
    }
}
