//! `tessera check`: validates a scene and prints what a run of it would be:
//! kinds, particle counts, the critical and chosen time steps, the expected
//! steps, neighbour and memory estimates, and the particles the drag leaves
//! free.

use std::{fmt::Write, path::Path};

use tessera_core::{KindId, KindParams, Real};
use tessera_mechanics::anchoring::Tie;
use tessera_scene::{Extensions, LengthUnit, PreparedPhase, Scene, SceneLaw};

use crate::{
    error::CliError,
    run::{expected_steps, phase_time_steps},
    scene_io, traps,
};

/// Checks the scene and returns the report text.
pub fn check<L: SceneLaw>(
    extensions: &Extensions<L>,
    path: &Path,
    sets: &[String],
    seed: Option<u64>,
) -> Result<String, CliError> {
    let (scene, unit) = scene_io::load_with_unit(path, sets, seed)?;
    let unit = match unit {
        LengthUnit::Metre => "m",
        LengthUnit::Micrometre => "um",
    };
    // the same scene with the bundled scenes' kinds, for its step (none when
    // the scene's builders name kinds of its own)
    let with_bundled_kinds = |scene: &Scene| -> Option<(Real, Vec<KindParams>)> {
        let (sim, _) = tessera_scene::prepare_with::<2, L>(scene, extensions).ok()?.build().ok()?;
        let kinds = sim.kinds().iter().map(|(_, k)| k.clone()).collect();
        Some((sim.critical_step().dt, kinds))
    };
    let bundled_sets: Vec<String> = sets.iter().cloned().chain([traps::BUNDLED_KINDS.to_string()]).collect();
    let bundled = scene_io::load(path, &bundled_sets, seed)
        .ok()
        .filter(|s| s.dimension == 2)
        .and_then(|s| with_bundled_kinds(&s));
    match scene.dimension {
        2 => report::<2, L>(extensions, &scene, unit, bundled),
        3 => report::<3, L>(extensions, &scene, unit, None),
        d => Err(CliError::BadInput(format!("dimension: must be 2 or 3, got {d}"))),
    }
}

/// The kinds' parameters that differ from the bundled kinds' by more than
/// a factor of two, as `M beta = 5.000e-2 kg/s (bundled 2.000e-3)`.
fn kind_differences(ours: &[(KindParams, usize)], bundled: &[KindParams]) -> Vec<String> {
    let mut out = Vec::new();
    for (k, _) in ours.iter().filter(|(_, n)| *n > 0) {
        let Some(b) = bundled.iter().find(|b| b.name == k.name) else { continue };
        let fields = [
            ("beta", k.drag, b.drag, "kg/s"),
            ("mass", k.mass, b.mass, "kg"),
            ("E", k.youngs_modulus, b.youngs_modulus, "Pa"),
            ("R", k.radius, b.radius, "m"),
        ];
        for (name, a, z, unit) in fields {
            if a > 2.0 * z || 2.0 * a < z {
                out.push(format!("{} {name} = {a:.3e} {unit} (bundled {z:.3e})", k.name));
            }
        }
    }
    out
}

fn report<const D: usize, L: SceneLaw>(
    extensions: &Extensions<L>,
    scene: &Scene,
    unit: &str,
    bundled: Option<(Real, Vec<KindParams>)>,
) -> Result<String, CliError> {
    let prepared = tessera_scene::prepare_with::<D, L>(scene, extensions)?;
    crate::memory::scene_fits(prepared.plan.particle_count, scene.numerics.resolution)?;
    let (mut sim, plan) = prepared.build()?;
    let mut counts = vec![0usize; sim.kinds().len()];
    for p in sim.particles() {
        counts[p.kind.index()] += 1;
    }
    let mut out = String::new();
    let _ = writeln!(out, "scene `{}`: {D}D, seed {}", scene.name, scene.seed);
    let _ = writeln!(out, "particles: {}", plan.particle_count);
    for (i, &n) in counts.iter().enumerate() {
        if n > 0 {
            let k = sim.kinds().get(KindId(i as u16));
            let _ = writeln!(
                out,
                "  {:<6} {n:>9}  R = {:.3e} m, E = {:.3e} Pa, beta = {:.3e} kg/s",
                k.name, k.radius, k.youngs_modulus, k.drag
            );
        }
    }
    for name in &plan.unpaired_kinds {
        let particles = sim.kinds().id(name).map_or(0, |id| counts[id.index()]);
        let _ = writeln!(
            out,
            "warning: kind {name} ({particles} particle{}) is named by no interaction pair, so nothing touches it; \
             list its pairs in interactions.pairs, or make it with `like` to copy its parent's",
            if particles == 1 { "" } else { "s" }
        );
    }
    let _ =
        writeln!(out, "walls: {}", if plan.wall_names.is_empty() { "none".into() } else { plan.wall_names.join(", ") });
    let rules: Vec<String> = scene
        .rules
        .iter()
        .map(|r| {
            let phases = if r.phases.is_empty() { "all phases".to_string() } else { r.phases.join(", ") };
            format!("{} (every {} steps, {phases})", r.rule, r.every)
        })
        .collect();
    let _ = writeln!(out, "rules: {}", if rules.is_empty() { "none".into() } else { rules.join("; ") });
    let dt = sim.dt();
    let _ = writeln!(out, "critical dt: {:.4e} s (set by {})", sim.critical_step().dt, sim.critical_step_source());
    let mut warnings = Vec::new();
    if let Some((bundled_dt, bundled_kinds)) = &bundled {
        let ours: Vec<(KindParams, usize)> =
            sim.kinds().iter().map(|(id, k)| (k.clone(), counts[id.index()])).collect();
        let differences = kind_differences(&ours, bundled_kinds);
        let source = sim.critical_step_source();
        warnings.extend(traps::small_step(sim.critical_step().dt, &source, *bundled_dt, &differences));
    }
    let adaptive = if scene.numerics.time_step.adaptive {
        " (adaptive: chosen again at every neighbour-list rebuild; on the round cell 1.3% shorter than the automatic step, docs/accuracy.md)"
    } else {
        ""
    };
    let _ = writeln!(out, "chosen dt:   {dt:.4e} s{adaptive}");
    let _ = writeln!(out, "{}", accuracy_line(scene.numerics.mass_scale, scene.numerics.time_step.safety));
    if let Some(line) = resolution_line(scene.numerics.resolution) {
        let _ = writeln!(out, "{line}");
    }
    let dts = phase_time_steps(&mut sim, &plan)?;
    let steps = expected_steps(&plan, sim.walls(), &dts);
    let (mut total, mut simulated) = (0u64, 0.0);
    let scene_safety = scene.numerics.time_step.dt.is_none().then_some(scene.numerics.time_step.safety);
    for ((p, n), phase_dt) in plan.phases.iter().zip(&steps).zip(&dts) {
        total = total.saturating_add(*n);
        simulated += *n as f64 * phase_dt;
        let shown = if *n == u64::MAX { "unbounded".to_string() } else { n.to_string() };
        let mut own = Vec::new();
        if p.mass_scale != 1.0 {
            own.push(format!("masses x{}", p.mass_scale));
        }
        if let Some(safety) = p.safety.filter(|&s| Some(s) != scene_safety) {
            own.push(format!("safety {safety}"));
        }
        if p.integrator != sim.integrator() {
            own.push(format!("integrator {}", p.integrator.name()));
        }
        let masses = if own.is_empty() { String::new() } else { format!(" ({}, dt {phase_dt:.4e} s)", own.join(", ")) };
        let _ = writeln!(out, "  phase `{}`: about {shown} steps{masses}", p.name);
    }
    crate::run::total_steps(&plan, &steps, scene.numerics.max_steps)?;
    let _ = writeln!(out, "expected steps: about {total} ({simulated:.4e} s simulated)");
    for line in phase_mass_lines(&plan.phases) {
        let _ = writeln!(out, "{line}");
    }
    let entries = sim.neighbour_entries();
    let n = plan.particle_count.max(1);
    let _ = writeln!(out, "neighbour entries: {entries} ({:.1} per particle)", entries as f64 / n as f64);
    warnings.extend(traps::many_steps(total, simulated));
    warnings.extend(traps::no_neighbours(entries, plan.particle_count));
    let mut speeds: Vec<(String, Real)> = Vec::new();
    for (i, phase) in plan.phases.iter().enumerate() {
        for (w, v) in &phase.wall_velocities {
            speeds.push((format!("protocol[{i}].walls.{}", plan.wall_names[*w]), v.norm()));
        }
    }
    for (w, wall) in sim.walls().iter().enumerate() {
        speeds.push((format!("walls[{w}].velocity"), wall.velocity.norm()));
    }
    warnings.extend(traps::implausible_speeds(&speeds, unit));
    let positions: Vec<_> = sim.particles().into_iter().map(|p| p.position).collect();
    let extent = (0..D)
        .map(|i| {
            let (lo, hi) =
                positions.iter().fold((Real::INFINITY, Real::NEG_INFINITY), |(lo, hi), p| (lo.min(p[i]), hi.max(p[i])));
            hi - lo
        })
        .fold(0.0, Real::max);
    warnings.extend(traps::implausible_extent(extent, plan.particle_count, unit));
    let free = sim.drag_ties().iter().filter(|(_, t)| *t == Tie::Free).count();
    let _ = writeln!(
        out,
        "free particles: {free} (no wall, fixed particle or medium drag holds them through the drag, so \
         nothing damps their flight; `free_particles` in docs/run-directory.md)"
    );
    // packed buffers (~14 vectors and scalars of 8 bytes per particle and dimension), the list, the ECS
    let bytes = plan.particle_count * (16 * D * 8 + 64) + entries * 4 + plan.particle_count * 160;
    let _ = writeln!(out, "memory estimate: {:.1} MiB", bytes as f64 / (1024.0 * 1024.0));
    let _ = writeln!(out, "{}", wall_time_line(&mut sim, total));
    for warning in warnings {
        let _ = writeln!(out, "{warning}");
    }
    Ok(out)
}

/// The run's wall time, estimated from a short timed trial: up to 20 steps
/// (or one second) of the scene as built, on the threads a run takes by
/// default. The first steps of a run; rules that grow the scene, and the
/// phases' own steps, change it later.
fn wall_time_line<const D: usize, L: tessera_mechanics::PairLaw>(
    sim: &mut tessera_sim::Sim<D, L>,
    total: u64,
) -> String {
    let started = std::time::Instant::now();
    let mut taken = 0u64;
    while taken < 20.min(total) && started.elapsed().as_secs_f64() < 1.0 {
        if let Err(e) = sim.step() {
            return format!("wall time estimate: none (the trial steps failed: {e})");
        }
        taken += 1;
    }
    if taken == 0 {
        return "wall time estimate: none (no steps to take)".into();
    }
    let per_step = started.elapsed().as_secs_f64() / taken as f64;
    let seconds = per_step * total as f64;
    let shown = if seconds < 120.0 {
        format!("{seconds:.0} s")
    } else if seconds < 7200.0 {
        format!("{:.0} min", seconds / 60.0)
    } else if seconds < 172_800.0 {
        format!("{:.1} h", seconds / 3600.0)
    } else {
        format!("{:.0} days", seconds / 86_400.0)
    };
    let threads = match sim.threads() {
        0 => "one per core".to_string(),
        n => n.to_string(),
    };
    format!(
        "wall time estimate: about {shown} ({per_step:.2e} s per step over {taken} timed steps, threads: {threads}; \
         the first steps only: rules that grow the scene change it)"
    )
}

/// What the scene's mass scale and safety factor are measured to cost and
/// save (docs/accuracy.md: the nucleus and the round cell compressed to 30%,
/// each setting against the most converged run).
fn accuracy_line(mass_scale: f64, safety: f64) -> String {
    let measured = [
        (
            0.1,
            "reference",
            "plate force within 0.1% (round cell, against masses x0.01) to about 0.3% (nucleus, estimated) of the converged value, 10x the steps of balanced",
        ),
        (1.0, "balanced", "plate force within 0.1-2.7% of the reference at 10-30% strain, 1/10 of its steps"),
        (10.0, "fast", "plate force within 0.4-31% of the reference at 10-30% strain, 1/100 of its steps"),
    ];
    let setting = format!("accuracy: masses x{mass_scale}, time-step safety {safety}");
    match measured.iter().find(|(scale, _, _)| (mass_scale / scale - 1.0).abs() < 1e-9) {
        Some((_, name, cost)) => {
            let preset = if (safety - 0.9).abs() < 1e-12 { format!(" (the `{name}` preset)") } else { String::new() };
            format!("{setting}{preset}; measured on the nucleus and the round cell (docs/accuracy.md): {cost}")
        }
        None => format!("{setting}; this mass scale is not measured (docs/accuracy.md measures x0.1, x1 and x10)"),
    }
}

/// What the heavier masses of the scene's phases are measured to cost
/// (docs/accuracy.md): a compression on the 20-cell epithelium, against the
/// next lighter masses; a phase without a compression on the spread cell's
/// spreading. One line per distinct mass scale and kind of phase.
fn phase_mass_lines<const D: usize>(phases: &[PreparedPhase<D>]) -> Vec<String> {
    let mut seen: Vec<(bool, f64)> = Vec::new();
    for p in phases.iter().filter(|p| p.mass_scale != 1.0) {
        let kind = (p.stop.compression.is_some(), p.mass_scale);
        if !seen.contains(&kind) {
            seen.push(kind);
        }
    }
    seen.into_iter()
        .map(|(compression, scale)| {
            let measured: &[(f64, &str)] = if compression { &COMPRESSION_MASSES } else { &RELAXATION_MASSES };
            let (what, measures) = if compression {
                ("compression phases", "x5, x7, x10, x30 and x100 on the epithelium")
            } else {
                ("phases without a compression", "x30 to x1000 on the spread cell")
            };
            match measured.iter().find(|(s, _)| (scale / s - 1.0).abs() < 1e-9) {
                Some((_, cost)) => format!("masses x{scale} in {what}: {cost} (docs/accuracy.md)"),
                None => format!("masses x{scale} in {what}: not measured (docs/accuracy.md measures {measures})"),
            }
        })
        .collect()
}

/// Phase mass scales measured on the epithelium (docs/accuracy.md, "The
/// epithelium"): x100 and x30 compressed to 40% against the reference,
/// x10; x7 and x5 over the compression's first 2.4% and 5.7%.
const COMPRESSION_MASSES: [(f64, &str); 5] = [
    (
        100.0,
        "on the epithelium compressed to 40%, against x10: wall force 2-37% off, the highest cell 10 um higher, the same buckle count, final positions 12 um apart (RMS), for 1/6.7 of the steps; another seed moves the outcome more",
    ),
    (
        30.0,
        "on the epithelium compressed to 40%, against x10: wall force within 0-10% to 30% strain and 22% below at 40%, the highest cell within 0.6 um, the same buckle count at other places, final positions 3.4 um apart (RMS), for 1/2.6 of the steps",
    ),
    (
        10.0,
        "the reference on the epithelium compressed to 40%, 6.7 times the steps of x100; the lightest at which no part of a cell flies off the layer",
    ),
    (
        7.0,
        "on the epithelium, cell 9 tears by 2% strain and its upper half rises away (40 um up at 2.4%, still rising), where at x10 no part of a cell leaves the layer: x10 is not mass-converged (measured to 2.4% strain)",
    ),
    (
        5.0,
        "on the epithelium, four cells lift off by 2% strain and fly away, 185-193 um above the BM by 5.7%, also with half the step; at x10 they stay below 33 um, so x10 is not mass-converged (measured to 5.7% strain, with half the step to 2.4%)",
    ),
];

/// Phase mass scales measured on the spread cell's 2000 s of spreading
/// (docs/accuracy.md, "A heavier phase for a slow relaxation").
const RELAXATION_MASSES: [(f64, &str); 4] = [
    (30.0, "on the spread cell's spreading, the stand-in for the scene's masses"),
    (
        100.0,
        "on the spread cell's spreading, height within 0.4% and aspect ratio within 0.1% of x30, for 1/2.6 of the steps",
    ),
    (
        300.0,
        "on the spread cell's spreading, not quasi-static: the cell sinks 0.3 um lower than at x30 and leaks particles",
    ),
    (
        1000.0,
        "on the spread cell's spreading, not quasi-static: the cell sinks 0.5 um lower than at x30 and leaks particles",
    ),
];

/// What a particle resolution other than the scene's own is measured to do
/// (docs/accuracy.md: the round cell at four resolutions); `None` at 1.
fn resolution_line(resolution: f64) -> Option<String> {
    (resolution != 1.0).then(|| {
        format!(
            "resolution: x{resolution} particles per volume, with the pair parameters kept; on the round cell it changes the material, not the accuracy: at 30% the plate force at resolutions 0.25 to 1 was 18-45% below that at 2, rising with each doubling (docs/accuracy.md)"
        )
    })
}

#[cfg(test)]
mod tests {
    use super::accuracy_line;

    #[test]
    fn a_resolution_other_than_the_scenes_says_what_it_costs() {
        let scene =
            std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/scenes/round_cell_compression.json");
        let report = |sets: &[String]| crate::check(&scene, sets, None).unwrap();
        assert!(!report(&[]).contains("resolution:"));
        let half = report(&["numerics.resolution=0.5".to_string()]);
        let line = half.lines().find(|l| l.starts_with("resolution:")).unwrap();
        assert!(line.contains("x0.5") && line.contains("changes the material"), "{line}");
        // and the resampled scene is the one checked: 440 particles, against 790
        assert!(half.contains("particles: 440"), "{half}");
    }

    #[test]
    fn a_compression_split_into_phases_expects_each_phase_its_share() {
        // the nucleus: 0.63 um per 10% of the 6.3 um gap at 0.25 um/s, dt 1.6667e-5 s
        let scene =
            std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/nucleus_compression_fig5.json");
        let report = crate::check(&scene, &[], None).unwrap();
        for phase in ["strain_10", "strain_20", "strain_30"] {
            let line = report.lines().find(|l| l.contains(&format!("`{phase}`"))).unwrap();
            let steps: f64 = line.split_whitespace().nth(3).unwrap().parse().unwrap();
            assert!((steps / 151_200.0 - 1.0).abs() < 1e-3, "{line}");
        }
    }

    #[test]
    fn an_adaptive_step_says_so_beside_the_step() {
        let scene =
            std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/scenes/round_cell_compression.json");
        let chosen = |sets: &[String]| {
            let report = crate::check(&scene, sets, None).unwrap();
            report.lines().find(|l| l.starts_with("chosen dt:")).unwrap().to_string()
        };
        assert!(!chosen(&[]).contains("adaptive"));
        let adaptive = chosen(&["numerics.time_step.adaptive=true".to_string()]);
        assert!(adaptive.contains("adaptive: chosen again at every neighbour-list rebuild"), "{adaptive}");
    }

    /// The epithelium's compression phases (x100, and x5) report what was
    /// measured on them; the same scale on a phase without a compression
    /// reports the spread cell's, and an unmeasured scale says so.
    #[test]
    fn heavier_phases_report_their_measured_cost() {
        let scene = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/epithelium_fig10a.json");
        let report = |sets: &[&str]| {
            crate::check(&scene, &sets.iter().map(|s| s.to_string()).collect::<Vec<_>>(), None).unwrap()
        };
        let bundled = report(&[]);
        let compression: Vec<&str> = bundled.lines().filter(|l| l.starts_with("masses x100 in compression")).collect();
        assert_eq!(compression.len(), 1, "{bundled}");
        assert!(compression[0].contains("against x10"), "{bundled}");
        let settling = report(&["protocol[1].mass_scale=100"]);
        assert!(settling.contains("masses x100 in phases without a compression: on the spread cell"), "{settling}");
        let lighter = report(&["protocol[2].mass_scale=5", "protocol[3].mass_scale=5"]);
        assert!(
            lighter.contains("masses x5 in compression phases: on the epithelium, four cells lift off"),
            "{lighter}"
        );
        let odd = report(&["protocol[2].mass_scale=8", "protocol[3].mass_scale=8"]);
        assert!(odd.contains("masses x8 in compression phases: not measured"), "{odd}");
    }

    #[test]
    fn the_presets_report_their_measured_cost() {
        assert!(accuracy_line(10.0, 0.9).contains("(the `fast` preset)"));
        assert!(accuracy_line(1.0, 0.5).contains("0.1-2.7%") && !accuracy_line(1.0, 0.5).contains("preset"));
        assert!(accuracy_line(3.0, 0.5).contains("not measured"));
    }
}
