//! A scene's geometry to SI: [`resolve`] converts `length_unit` to metres,
//! applies a `--seed` and an `accuracy` preset, and gives the form written to
//! `scene.resolved.json`.

use crate::{Builder, LengthUnit, Scene};

/// The scene with its geometry converted to metres (`length_unit` becomes `m`),
/// `seed` replaced when one is given and an `accuracy` preset replaced by what
/// it sets: the form written to
/// `scene.resolved.json`, which reproduces the run on its own.
pub fn resolve(mut scene: Scene, seed: Option<u64>) -> Scene {
    if let Some(seed) = seed {
        scene.seed = seed;
    }
    if let Some(preset) = scene.accuracy.take() {
        scene.numerics.mass_scale = preset.mass_scale();
        scene.numerics.time_step.safety = preset.safety();
    }
    let s = scene.length_unit.metres();
    scene.length_unit = LengthUnit::Metre;
    if s == 1.0 {
        return scene;
    }
    // a vector of the wrong length is left as written, so that its error shows it
    let dimension = usize::from(scene.dimension);
    let scale = |v: &mut Vec<f64>| {
        if v.len() == dimension {
            v.iter_mut().for_each(|c| *c *= s);
        }
    };
    for p in &mut scene.particles {
        scale(&mut p.position);
        p.velocity.iter_mut().for_each(scale);
        p.radius = p.radius.map(|r| r * s);
    }
    for b in &mut scene.builders {
        match b {
            Builder::Lattice(l) => {
                scale(&mut l.origin);
                l.spacing *= s;
                l.radius = l.radius.map(|r| r * s);
            }
            Builder::RandomBox(r) => {
                scale(&mut r.min);
                scale(&mut r.max);
                r.min_distance = r.min_distance.map(|d| d * s);
                r.radius = r.radius.map(|x| x * s);
            }
            Builder::RandomBall(r) => {
                scale(&mut r.centre);
                r.radius *= s;
                r.inner_radius *= s;
                r.min_distance = r.min_distance.map(|d| d * s);
                r.particle_radius = r.particle_radius.map(|x| x * s);
            }
            Builder::Ring(r) => {
                scale(&mut r.centre);
                r.radius *= s;
                r.spacing = r.spacing.map(|d| d * s);
                r.particle_radius = r.particle_radius.map(|x| x * s);
            }
            Builder::Cell(c) => {
                scale(&mut c.centre);
                c.radius *= s;
                c.nucleus_radius = c.nucleus_radius.map(|r| r * s);
                c.membrane_spacing = c.membrane_spacing.map(|d| d * s);
            }
        }
    }
    if let Some(b) = &mut scene.periodic {
        scale(&mut b.origin);
        scale(&mut b.lengths);
    }
    for w in &mut scene.walls {
        scale(&mut w.point);
        w.velocity.iter_mut().for_each(scale);
    }
    for phase in &mut scene.protocol {
        phase.walls.values_mut().for_each(scale);
        if let Some(c) = &mut phase.stop.compression {
            c.reference_length = c.reference_length.map(|l| l * s);
        }
    }
    scene
}
