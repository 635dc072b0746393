//! `numerics.resolution`: a scene resampled with more or fewer particles of
//! proportionally smaller or larger radius.

use crate::validate::err;
use crate::{Builder, Scene, SceneError};

/// `numerics.resolution`: particles per volume as a multiple of the scene's own.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Resolution(pub(crate) f64);

impl Resolution {
    /// The factor of every length of the discretisation, `resolution^(-1/D)`.
    pub(crate) fn length_factor(self, dimension: u8) -> f64 {
        if self.0 == 1.0 { 1.0 } else { self.0.powf(-1.0 / f64::from(dimension)) }
    }

    /// A bulk count at this resolution: at least one particle.
    fn count(self, n: u32) -> u32 {
        ((f64::from(n) * self.0).round() as u32).max(1)
    }

    /// `builder` at this resolution: its lengths scaled, its bulk counts
    /// resampled. A lattice keeps its extent (its count per axis scales by
    /// the inverse of the length factor); rings and shells keep their radius,
    /// so their counts follow from the spacing.
    pub(crate) fn resample(self, builder: &Builder, dimension: u8) -> Builder {
        let mut b = builder.clone();
        if self.0 == 1.0 {
            return b;
        }
        let f = self.length_factor(dimension);
        let length = |x: &mut Option<f64>| *x = x.map(|x| x * f);
        match &mut b {
            Builder::Lattice(l) => {
                l.spacing *= f;
                l.count.iter_mut().for_each(|c| *c = ((f64::from(*c) / f).round() as u32).max(1));
                length(&mut l.radius);
            }
            Builder::RandomBox(r) => {
                r.count = self.count(r.count);
                length(&mut r.min_distance);
                length(&mut r.radius);
            }
            Builder::RandomBall(r) => {
                r.count = self.count(r.count);
                length(&mut r.min_distance);
                length(&mut r.particle_radius);
            }
            Builder::Ring(r) => {
                length(&mut r.spacing);
                length(&mut r.particle_radius);
            }
            Builder::Cell(c) => {
                c.cytoplasm = self.count(c.cytoplasm);
                c.nucleoplasm = self.count(c.nucleoplasm);
                length(&mut c.membrane_spacing);
            }
        }
        b
    }
}

/// Reads `numerics.resolution`, which applies only to scenes whose particles
/// all come from builders and that no rule resamples.
pub(crate) fn resolution(scene: &Scene) -> Result<Resolution, SceneError> {
    let r = scene.numerics.resolution;
    if !(r > 0.0 && r.is_finite()) {
        return Err(err("numerics.resolution", r, "must be positive and finite"));
    }
    if r != 1.0 && !scene.rules.is_empty() {
        return Err(err(
            "numerics.resolution",
            r,
            "applies to scenes built whole: rules count particles at the scene's own resolution (growth_division's targets); set the counts instead",
        ));
    }
    if r != 1.0 && !scene.particles.is_empty() {
        return Err(err(
            "numerics.resolution",
            r,
            "applies to particles made by builders; explicit `particles` cannot be resampled",
        ));
    }
    Ok(Resolution(r))
}
