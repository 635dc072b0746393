//! The particles of a scene: placed one by one, then made by each builder
//! (lattice, random box and ball, ring or shell, the paper's cell), at the
//! scene's resolution.

mod placement;
mod resolution;

use rand::RngExt;
use tessera_core::{CellId, KindRegistry, Real, Vector, rng};
use tessera_sim::ParticleSpec;

use placement::{fill_shell, min_distance, random_count, random_region, sphere_points, too_dense, with_options};
pub(crate) use resolution::resolution;

use crate::validate::{err, kind_id, list, positive, vector};
use crate::{Builder, Scene, SceneError};

/// Random-stream purpose of the lattice jitter (keyed by builder index).
const LATTICE_JITTER: u64 = 0x6c61_7474_6963_6501;
/// Random-stream purpose of a cell's seeded radii (keyed by builder index).
const CELL_SEEDING: u64 = 0x6365_6c6c_7365_6501;
/// Random-stream purpose of random-box placement (keyed by builder index).
const RANDOM_BOX: u64 = 0x7261_6e64_626f_7801;

/// Most particles a scene may create (about 10 GB of state at 1e8).
pub const MAX_PARTICLES: u64 = 50_000_000;

/// The particles of a scene: explicit ones, then each builder's, in order.
pub(crate) fn particles<const D: usize>(
    scene: &Scene,
    kinds: &KindRegistry,
) -> Result<Vec<ParticleSpec<D>>, SceneError> {
    let mut out = Vec::new();
    let radius = |path: String, r: Option<f64>| r.map(|r| positive(&path, r)).transpose();
    for (i, p) in scene.particles.iter().enumerate() {
        let path = format!("particles[{i}]");
        let kind = kind_id(kinds, &format!("{path}.kind"), &p.kind)?;
        let mut spec = ParticleSpec::new(kind, vector::<D>(&format!("{path}.position"), &p.position)?);
        if let Some(v) = &p.velocity {
            spec = spec.with_velocity(vector::<D>(&format!("{path}.velocity"), v)?);
        }
        if let Some(r) = radius(format!("{path}.radius"), p.radius)? {
            spec = spec.with_radius(r);
        }
        if let Some(c) = p.cell {
            spec = spec.in_cell(CellId(c));
        }
        out.push(spec);
    }
    let resolution = resolution(scene)?;
    let builders: Vec<Builder> = scene.builders.iter().map(|b| resolution.resample(b, scene.dimension)).collect();
    for (b, builder) in builders.iter().enumerate() {
        match builder {
            Builder::Lattice(l) => {
                let path = format!("builders[{b}].lattice");
                let kind = kind_id(kinds, &format!("{path}.kind"), &l.kind)?;
                let origin = vector::<D>(&format!("{path}.origin"), &l.origin)?;
                let spacing = positive(&format!("{path}.spacing"), l.spacing)?;
                if l.count.len() != D {
                    return Err(err(
                        format!("{path}.count"),
                        format!("{:?}", l.count),
                        format!("expected {D} components in a {D}D scene"),
                    ));
                }
                let total: u64 = l.count.iter().map(|&c| u64::from(c)).product();
                if total == 0 || total > MAX_PARTICLES {
                    return Err(err(
                        format!("{path}.count"),
                        format!("{:?}", l.count),
                        format!("must make between 1 and {MAX_PARTICLES} particles"),
                    ));
                }
                if !(l.jitter >= 0.0 && l.jitter < 1.0) {
                    return Err(err(format!("{path}.jitter"), l.jitter, "must lie in [0, 1)"));
                }
                let r = radius(format!("{path}.radius"), l.radius)?;
                let mut rng = rng::stream(scene.seed, b as u64, 0, LATTICE_JITTER);
                for n in 0..total {
                    let mut rest = n;
                    let x = Vector::<D>::from_fn(|d, _| {
                        let c = u64::from(l.count[d]);
                        let index = rest % c;
                        rest /= c;
                        let jitter = if l.jitter > 0.0 { (rng.random::<f64>() - 0.5) * l.jitter } else { 0.0 };
                        origin[d] + spacing * (index as f64 + jitter)
                    });
                    out.push(with_options(ParticleSpec::new(kind, x), r, l.cell));
                }
            }
            Builder::RandomBox(rb) => {
                let path = format!("builders[{b}].random_box");
                let kind = kind_id(kinds, &format!("{path}.kind"), &rb.kind)?;
                let min = vector::<D>(&format!("{path}.min"), &rb.min)?;
                let max = vector::<D>(&format!("{path}.max"), &rb.max)?;
                if (0..D).any(|d| !(max[d] > min[d])) {
                    return Err(err(format!("{path}.max"), list(&rb.max), "must exceed `min` on every axis"));
                }
                random_count(&path, rb.count)?;
                let r = radius(format!("{path}.radius"), rb.radius)?;
                let r_kind = r.unwrap_or(kinds.get(kind).radius);
                let d_min = match rb.min_distance {
                    Some(d) if !(d.is_finite() && d >= 0.0) => {
                        return Err(err(format!("{path}.min_distance"), d, "must be finite and >= 0"));
                    }
                    Some(d) => d,
                    None => 1.6 * r_kind,
                };
                let placed = random_region::<D>(scene.seed, b as u64, (min, max), |_| true, rb.count as usize, d_min)
                    .map_err(|placed| too_dense(&path, rb.count, placed, d_min))?;
                out.extend(placed.into_iter().map(|x| with_options(ParticleSpec::new(kind, x), r, rb.cell)));
            }
            Builder::RandomBall(rb) => {
                let path = format!("builders[{b}].random_ball");
                let kind = kind_id(kinds, &format!("{path}.kind"), &rb.kind)?;
                let centre = vector::<D>(&format!("{path}.centre"), &rb.centre)?;
                let outer = positive(&format!("{path}.radius"), rb.radius)?;
                if !(rb.inner_radius >= 0.0 && rb.inner_radius < outer) {
                    return Err(err(format!("{path}.inner_radius"), rb.inner_radius, "must lie in [0, radius)"));
                }
                random_count(&path, rb.count)?;
                let r = radius(format!("{path}.particle_radius"), rb.particle_radius)?;
                let d_min = min_distance(&path, rb.min_distance, r.unwrap_or(kinds.get(kind).radius))?;
                let placed =
                    fill_shell::<D>(scene.seed, b as u64, centre, (rb.inner_radius, outer), rb.count as usize, d_min)
                        .map_err(|placed| too_dense(&path, rb.count, placed, d_min))?;
                out.extend(placed.into_iter().map(|x| with_options(ParticleSpec::new(kind, x), r, rb.cell)));
            }
            Builder::Ring(ring) => {
                let path = format!("builders[{b}].ring");
                let kind = kind_id(kinds, &format!("{path}.kind"), &ring.kind)?;
                let centre = vector::<D>(&format!("{path}.centre"), &ring.centre)?;
                let big = positive(&format!("{path}.radius"), ring.radius)?;
                let r = radius(format!("{path}.particle_radius"), ring.particle_radius)?;
                let spacing = match ring.spacing {
                    Some(s) => positive(&format!("{path}.spacing"), s)?,
                    None => 2.0 * r.unwrap_or(kinds.get(kind).radius),
                };
                let count = if D == 2 {
                    (std::f64::consts::TAU * big / spacing).round()
                } else {
                    // a hexagonal covering of the sphere: area sqrt(3)/2 s^2 per particle
                    (4.0 * std::f64::consts::PI * big * big / (0.75f64.sqrt() * spacing * spacing)).round()
                };
                if !(count >= 3.0) || count > MAX_PARTICLES as f64 {
                    return Err(err(
                        format!("{path}.spacing"),
                        spacing,
                        format!("gives {count} particles; need between 3 and {MAX_PARTICLES}"),
                    ));
                }
                out.extend(
                    sphere_points::<D>(count as usize)
                        .into_iter()
                        .map(|u| with_options(ParticleSpec::new(kind, centre + u * big), r, ring.cell)),
                );
            }
            Builder::Cell(cell) => out.extend(paper_cell::<D>(scene.seed, b, cell, kinds)?),
        }
        if out.len() as u64 > MAX_PARTICLES {
            return Err(err(
                format!("builders[{b}]"),
                out.len(),
                format!("the scene may create at most {MAX_PARTICLES} particles"),
            ));
        }
    }
    Ok(out)
}

/// A cell as the paper initialises one (see [`crate::CellBuilder`]).
fn paper_cell<const D: usize>(
    seed: u64,
    b: usize,
    cell: &crate::CellBuilder,
    kinds: &KindRegistry,
) -> Result<Vec<ParticleSpec<D>>, SceneError> {
    let path = format!("builders[{b}].cell");
    let kind = |field: &str, name: &str| kind_id(kinds, &format!("{path}.kinds.{field}"), name);
    let (m, c) = (kind("membrane", &cell.kinds.membrane)?, kind("cytoplasm", &cell.kinds.cytoplasm)?);
    let centre = vector::<D>(&format!("{path}.centre"), &cell.centre)?;
    let outer = positive(&format!("{path}.radius"), cell.radius)?;
    if !(cell.seed_fraction > 0.0 && cell.seed_fraction <= 1.0) {
        return Err(err(format!("{path}.seed_fraction"), cell.seed_fraction, "must lie in (0, 1]"));
    }
    if !(cell.radius_variance >= 0.0 && cell.radius_variance < 1.0) {
        return Err(err(format!("{path}.radius_variance"), cell.radius_variance, "must lie in [0, 1)"));
    }
    let (r_m, r_c) = (kinds.get(m).radius, kinds.get(c).radius);
    let spacing = match cell.membrane_spacing {
        Some(s) => positive(&format!("{path}.membrane_spacing"), s)?,
        None => 2.0 * r_m,
    };
    let id = CellId(cell.id);
    let mut rng = rng::stream(seed, b as u64, 0, CELL_SEEDING);
    let mut varied = |base: Real| base * (1.0 + cell.radius_variance * (2.0 * rng.random::<f64>() - 1.0));
    let shell = |r: Real| {
        let n = if D == 2 {
            (std::f64::consts::TAU * r / spacing).round()
        } else {
            (4.0 * std::f64::consts::PI * r * r / (0.75f64.sqrt() * spacing * spacing)).round()
        };
        sphere_points::<D>(n.max(3.0) as usize).into_iter().map(move |u| centre + u * r)
    };
    let mut out: Vec<ParticleSpec<D>> = shell(outer).map(|x| ParticleSpec::new(m, x).in_cell(id)).collect();
    let seeded = |target: u32| (f64::from(target) * cell.seed_fraction).round() as usize;
    let mut inner_edge = 0.0;
    if let Some(rn) = cell.nucleus_radius {
        let (nm, n) =
            (kind("nuclear_membrane", &cell.kinds.nuclear_membrane)?, kind("nucleoplasm", &cell.kinds.nucleoplasm)?);
        let (r_nm, r_n) = (kinds.get(nm).radius, kinds.get(n).radius);
        let rn = positive(&format!("{path}.nucleus_radius"), rn)?;
        if !(rn + r_nm + 2.0 * r_c < outer - r_m) {
            return Err(err(format!("{path}.nucleus_radius"), rn, "leaves no room for cytoplasm inside the membrane"));
        }
        out.extend(shell(rn).map(|x| ParticleSpec::new(nm, x).in_cell(id)));
        inner_edge = rn + r_nm + r_c;
        let core = rn - r_nm - r_n;
        if cell.nucleoplasm > 0 {
            if !(core > 0.0) {
                return Err(err(format!("{path}.nucleus_radius"), rn, "leaves no room for nucleoplasm"));
            }
            let placed =
                fill_shell::<D>(seed, (b as u64) << 1, centre, (0.0, core), seeded(cell.nucleoplasm), 1.6 * r_n)
                    .map_err(|k| too_dense(&format!("{path}.nucleoplasm"), cell.nucleoplasm, k, 1.6 * r_n))?;
            out.extend(placed.into_iter().map(|x| ParticleSpec::new(n, x).with_radius(varied(r_n)).in_cell(id)));
        }
    } else if cell.nucleoplasm > 0 {
        return Err(err(format!("{path}.nucleoplasm"), cell.nucleoplasm, "needs a nucleus_radius"));
    }
    let edge = outer - r_m - r_c;
    if !(edge > inner_edge) {
        return Err(err(format!("{path}.radius"), outer, "leaves no room for cytoplasm"));
    }
    let placed =
        fill_shell::<D>(seed, ((b as u64) << 1) | 1, centre, (inner_edge, edge), seeded(cell.cytoplasm), 1.6 * r_c)
            .map_err(|k| too_dense(&format!("{path}.cytoplasm"), cell.cytoplasm, k, 1.6 * r_c))?;
    out.extend(placed.into_iter().map(|x| ParticleSpec::new(c, x).with_radius(varied(r_c)).in_cell(id)));
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{kinds, resolve};

    fn paper_cell_scene(seed: u64) -> Scene {
        let text = r#"{
          "version": 1, "dimension": 2, "length_unit": "um",
          "builders": [{"cell": {"id": 4, "centre": [1, 2], "radius": 7.5, "nucleus_radius": 3.0,
                                 "membrane_spacing": 0.3, "cytoplasm": 726, "nucleoplasm": 100}}],
          "protocol": [{"name": "grow", "stop": {"steps": 1}}]
        }"#;
        resolve(crate::load_scene(text, &[]).unwrap(), Some(seed))
    }

    #[test]
    fn a_resolution_resamples_the_counts_and_scales_radii_and_masses() {
        let mut resampled = paper_cell_scene(3);
        resampled.numerics.resolution = 2.0;
        let (plain, scaled) = (kinds(&paper_cell_scene(3)).unwrap(), kinds(&resampled).unwrap());
        for (id, k) in scaled.iter() {
            // in 2D lengths go by 2^(-1/2) and masses by 1/2
            let (r, m) = (plain.get(id).radius, plain.get(id).mass);
            assert!((k.radius / r - 0.5f64.sqrt()).abs() < 1e-15 && (k.mass / m - 0.5).abs() < 1e-15, "{}", k.name);
        }
        let p = particles::<2>(&resampled, &scaled).unwrap();
        let count = |name: &str| p.iter().filter(|s| s.kind == scaled.id(name).unwrap()).count();
        // rings at 1/sqrt 2 of the spacing: 2 pi 7.5 / 0.2121 = 222.1 and
        // 2 pi 3 / 0.2121 = 88.9; targets doubled (1452 and 200), seeded at
        // 1/sqrt 2: 1026.7 and 141.4
        assert_eq!((count("M"), count("NM"), count("C"), count("N")), (222, 89, 1027, 141));
        // coarser particles crowd the annulus between the rings: the error says so
        resampled.numerics.resolution = 0.5;
        let crowded = particles::<2>(&resampled, &kinds(&resampled).unwrap()).unwrap_err();
        assert_eq!(crowded.path, "builders[0].cell.cytoplasm.count");
        // nothing states the counts of rules and explicit particles
        for extra in [
            r#""rules": [{"rule": "growth_division", "params": {}}]"#,
            r#""particles": [{"kind": "C", "position": [0, 0]}]"#,
        ] {
            let text = format!(
                r#"{{"version": 1, "dimension": 2, {extra}, "protocol": [{{"name": "a", "stop": {{"steps": 1}}}}]}}"#
            );
            let scene = crate::load_scene(&text, &["numerics.resolution=0.5".into()]).unwrap();
            assert_eq!(kinds(&scene).unwrap_err().path, "numerics.resolution", "{extra}");
        }
        resampled.numerics.resolution = 0.0;
        assert_eq!(kinds(&resampled).unwrap_err().path, "numerics.resolution");
    }

    #[test]
    fn the_paper_cell_seeds_rings_and_a_fraction_of_its_targets() {
        let scene = paper_cell_scene(3);
        let kinds = kinds(&scene).unwrap();
        let p = particles::<2>(&scene, &kinds).unwrap();
        let count = |name: &str| p.iter().filter(|s| s.kind == kinds.id(name).unwrap()).count();
        // rings: 2 pi 7.5 / 0.3 = 157.08 and 2 pi 3 / 0.3 = 62.8; seeds: 726 / sqrt 2 = 513.4, 100 / sqrt 2 = 70.7
        assert_eq!((count("M"), count("NM"), count("C"), count("N")), (157, 63, 513, 71));
        let centre = Vector::<2>::new(1e-6, 2e-6);
        for s in &p {
            assert_eq!(s.cell, Some(CellId(4)));
            let k = kinds.get(s.kind);
            let r = s.radius.unwrap_or(k.radius);
            let d = (s.position - centre).norm();
            match k.name.as_str() {
                "M" => assert!((d - 7.5e-6).abs() < 1e-12),
                "NM" => assert!((d - 3.0e-6).abs() < 1e-12),
                "C" => {
                    assert!((0.7 * k.radius..=1.3 * k.radius).contains(&r), "radius {r}");
                    // between the nuclear membrane and the membrane, clear of both
                    assert!((3.0e-6 + 0.15e-6 + 0.25e-6 - 1e-12..=7.5e-6 - 0.15e-6 - 0.25e-6 + 1e-12).contains(&d));
                }
                "N" => assert!(d <= 3.0e-6 - 0.15e-6 - 0.25e-6 + 1e-12),
                other => panic!("unexpected kind {other}"),
            }
        }
        let again = particles::<2>(&paper_cell_scene(3), &kinds).unwrap();
        assert_eq!(p, again, "the same seed gives the same cell");
        assert_ne!(p, particles::<2>(&paper_cell_scene(4), &kinds).unwrap(), "another seed, another cell");
    }
}
