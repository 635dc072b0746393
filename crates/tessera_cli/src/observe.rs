//! What the run reads off a simulation for its outputs: frames, pictures and
//! metrics, all in ascending particle id (independent of the packed order).

use tessera_core::{CellMember, ContactForce, Force, Kind, Particle, Position, Radius, Real, Velocity};
use tessera_io::{
    Disc, Frame, Legend, PictureInput, WallFrame, WallMark, WallShape, category_colour, sequential_colour,
};
use tessera_mechanics::PairLaw;
use tessera_scene::ColourBy;
use tessera_sim::Sim;

fn three<const D: usize>(v: &tessera_core::Vector<D>) -> [f64; 3] {
    let mut out = [0.0; 3];
    for (o, c) in out.iter_mut().zip(v.iter()) {
        *o = *c;
    }
    out
}

/// The current state as a frame, by ascending particle id.
pub fn frame<const D: usize, L: PairLaw>(sim: &mut Sim<D, L>) -> Frame {
    let colours: Vec<[u8; 3]> = sim.kinds().iter().map(|(_, k)| k.colour).collect();
    let kind_names: Vec<String> = sim.kinds().iter().map(|(_, k)| k.name.clone()).collect();
    let time = sim.clock().time;
    let world = sim.world_mut();
    let mut q = world.query::<(
        &Particle,
        &Kind,
        &Position<D>,
        &Velocity<D>,
        &Radius,
        Option<&CellMember>,
        Option<&Force<D>>,
        Option<&ContactForce>,
    )>();
    let mut rows: Vec<_> = q.iter(world).collect();
    rows.sort_by_key(|r| r.0.0);
    let mut f = Frame { time, kind_names, ..Frame::default() };
    for (p, k, x, v, r, cell, force, contact) in rows {
        f.position.push(three(&x.0));
        f.id.push(p.0.0);
        f.kind.push(i32::from(k.0.0));
        f.cell.push(cell.map_or(-1, |c| c.0.0 as i64));
        f.radius.push(r.0);
        f.velocity.push(three(&v.0));
        f.force.push(force.map_or([0.0; 3], |f| three(&f.0)));
        f.contact_force.push(contact.map_or(0.0, |c| c.0));
        f.colour.push(colours.get(k.0.index()).copied().unwrap_or([128, 128, 128]));
    }
    f
}

/// The walls' current traces, for pictures.
pub fn wall_marks<const D: usize, L: PairLaw>(sim: &Sim<D, L>) -> Vec<WallMark> {
    let time = sim.clock().time;
    sim.walls()
        .iter()
        .map(|w| WallMark { point: three(&(w.origin + w.velocity * time)), normal: three(&w.normal) })
        .collect()
}

/// The walls as they stand with the particles of `frame`, each drawn across
/// the particles' extent (at least a micrometre), named by `names`.
pub fn wall_frame<const D: usize, L: PairLaw>(sim: &Sim<D, L>, frame: &Frame, names: &[String]) -> WallFrame {
    let time = sim.clock().time;
    let (mut low, mut high) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
    for (p, r) in frame.position.iter().zip(&frame.radius) {
        for i in 0..D {
            (low[i], high[i]) = (low[i].min(p[i] - r), high[i].max(p[i] + r));
        }
    }
    let reactions = sim.wall_reactions();
    let walls = sim
        .walls()
        .iter()
        .enumerate()
        .map(|(i, w)| {
            let point = three(&w.position_at(time));
            let (mut lo, mut hi) = (low, high);
            for k in 0..3 {
                // no particles, or a flat extent: a micrometre around the wall's point
                if !(lo[k] <= hi[k]) || hi[k] - lo[k] < 1e-6 {
                    (lo[k], hi[k]) = if k < D { (point[k] - 0.5e-6, point[k] + 0.5e-6) } else { (0.0, 0.0) };
                }
            }
            let normal = three(&w.normal);
            WallShape {
                name: names.get(i).cloned().unwrap_or_else(|| format!("wall {i}")),
                point,
                normal,
                force: reactions.get(i).map_or([0.0; 3], |r| three(&r.total())),
                outline: tessera_io::wall_outline(point, normal, lo, hi, D),
            }
        })
        .collect();
    WallFrame { time, walls }
}

/// A picture of a frame, coloured as asked, with its key: the legend of
/// the colours, the time and, while a wall compresses, the strain.
pub fn picture(
    frame: &Frame,
    dimension: usize,
    walls: Vec<WallMark>,
    colour_by: ColourBy,
    strain: Option<Real>,
) -> PictureInput {
    let speed: Vec<Real> = frame.velocity.iter().map(|v| v.iter().map(|c| c * c).sum::<f64>().sqrt()).collect();
    let scale = |values: &[Real]| values.iter().copied().fold(0.0, Real::max).max(Real::MIN_POSITIVE);
    let (force_max, speed_max) = (scale(&frame.contact_force), scale(&speed));
    let discs = (0..frame.position.len())
        .map(|i| Disc {
            centre: frame.position[i],
            radius: frame.radius[i],
            colour: match colour_by {
                ColourBy::Kind => frame.colour[i],
                ColourBy::ContactForce => sequential_colour(frame.contact_force[i] / force_max),
                ColourBy::Speed => sequential_colour(speed[i] / speed_max),
                ColourBy::Cell if frame.cell[i] < 0 => NO_CELL,
                ColourBy::Cell => category_colour(frame.cell[i] as u64),
            },
        })
        .collect();
    let legend = match colour_by {
        ColourBy::Kind => kinds_legend(frame),
        ColourBy::Cell => cells_legend(frame),
        ColourBy::ContactForce => {
            Legend::Ramp { label: "contact force".into(), max: force_max * 1e9, unit: "nN".into() }
        }
        ColourBy::Speed => Legend::Ramp { label: "speed".into(), max: speed_max * 1e6, unit: "µm/s".into() },
    };
    let mut stamp = vec![format!("t = {}", seconds(frame.time))];
    stamp.extend(strain.map(|e| format!("strain {:.1}%", 100.0 * e)));
    PictureInput { dimension, discs, walls, legend, stamp }
}

/// The colour of particles in no cell when colouring by cell.
const NO_CELL: [u8; 3] = [200, 200, 200];

/// The kinds present in the frame, by name, in their colours.
fn kinds_legend(frame: &Frame) -> Legend {
    let mut seen: Vec<(i32, [u8; 3])> = Vec::new();
    for (&k, &c) in frame.kind.iter().zip(&frame.colour) {
        if !seen.iter().any(|(s, _)| *s == k) {
            seen.push((k, c));
        }
    }
    seen.sort_by_key(|(k, _)| *k);
    let name = |k: i32| frame.kind_names.get(k as usize).cloned().unwrap_or_else(|| format!("kind {k}"));
    Legend::Categories(seen.into_iter().map(|(k, c)| (name(k), c)).collect())
}

/// The cells' colours: ten that repeat, so the legend names the first cells
/// of each colour and says that they repeat.
fn cells_legend(frame: &Frame) -> Legend {
    let mut cells: Vec<i64> = frame.cell.iter().copied().filter(|&c| c >= 0).collect();
    cells.sort_unstable();
    cells.dedup();
    let mut entries: Vec<(String, [u8; 3])> =
        cells.iter().take(10).map(|&c| (format!("cell {c}"), category_colour(c as u64))).collect();
    if cells.len() > 10 {
        entries.push((format!("... ({} cells, colours repeat)", cells.len()), [255, 255, 255]));
    }
    if frame.cell.iter().any(|&c| c < 0) {
        entries.push(("no cell".into(), NO_CELL));
    }
    Legend::Categories(entries)
}

/// A simulated time as a stamp reads it: `0.25 s`, `12.5 s`, `1500 s`.
fn seconds(t: Real) -> String {
    let digits = if t == 0.0 || t >= 100.0 { 0 } else { (3 - t.abs().log10().floor() as i32).clamp(1, 8) as usize };
    format!("{t:.digits$} s")
}

/// Scalar metrics of the current state, by name (SI units in the names).
pub fn metrics(frame: &Frame, masses: &[Real]) -> Vec<(&'static str, f64)> {
    let mut kinetic = 0.0;
    let mut max_speed: f64 = 0.0;
    for (v, &k) in frame.velocity.iter().zip(&frame.kind) {
        let v2: f64 = v.iter().map(|c| c * c).sum();
        let m = masses.get(k as usize).copied().unwrap_or(0.0);
        if m.is_finite() {
            kinetic += 0.5 * m * v2;
        }
        max_speed = max_speed.max(v2.sqrt());
    }
    let max_contact = frame.contact_force.iter().copied().fold(0.0, f64::max);
    vec![("kinetic_energy_J", kinetic), ("max_speed_m_per_s", max_speed), ("max_contact_force_N", max_contact)]
}

/// A frame's particles in the form the cell measures read.
struct Columns<const D: usize> {
    position: Vec<tessera_core::Vector<D>>,
    kind: Vec<tessera_core::KindId>,
    cell: Vec<Option<u64>>,
}

impl<const D: usize> Columns<D> {
    fn of(frame: &Frame) -> Self {
        let v = |p: &[f64; 3]| tessera_core::Vector::<D>::from_fn(|i, _| p[i]);
        Self {
            position: frame.position.iter().map(v).collect(),
            kind: frame.kind.iter().map(|&k| tessera_core::KindId(k as u16)).collect(),
            cell: frame.cell.iter().map(|&c| (c >= 0).then_some(c as u64)).collect(),
        }
    }

    fn view<'a>(&'a self, frame: &'a Frame) -> tessera_cells::ParticleView<'a, D> {
        tessera_cells::ParticleView {
            position: &self.position,
            radius: &frame.radius,
            kind: &self.kind,
            cell: &self.cell,
        }
    }
}

/// Every cell's measurements in a frame; basement membranes are the walls and
/// particles of kind `BM`.
pub fn cells<const D: usize, L: PairLaw>(sim: &Sim<D, L>, frame: &Frame) -> Vec<tessera_cells::CellMeasure<D>> {
    measure_cells(sim, frame, &Columns::<D>::of(frame))
}

/// [`cells`], and the epithelial layer's shape on the first wall of kind `BM`
/// when the scene has one and cells (`tessera_cells::layer_shape`).
pub fn cells_and_layer<const D: usize, L: PairLaw>(
    sim: &Sim<D, L>,
    frame: &Frame,
) -> (Vec<tessera_cells::CellMeasure<D>>, Option<tessera_cells::LayerShape>) {
    let columns = Columns::<D>::of(frame);
    let cells = measure_cells(sim, frame, &columns);
    let time = sim.clock().time;
    let layer = sim.kinds().id("BM").and_then(|bm| {
        let wall = sim.walls().iter().find(|w| w.kind == bm)?;
        let plane = (wall.position_at(time), wall.normal);
        tessera_cells::layer_shape(&columns.view(frame), &cells, sim.kinds().id("M"), plane)
    });
    (cells, layer)
}

fn measure_cells<const D: usize, L: PairLaw>(
    sim: &Sim<D, L>,
    frame: &Frame,
    columns: &Columns<D>,
) -> Vec<tessera_cells::CellMeasure<D>> {
    let time = sim.clock().time;
    let walls = sim.walls().iter().map(|w| (w.kind, w.position_at(time), w.normal));
    tessera_cells::measure_paper(&columns.view(frame), sim.kinds(), walls)
}
