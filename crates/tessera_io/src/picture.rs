//! Pictures of a tissue: particles drawn to scale as anti-aliased discs, walls
//! as lines, and above them a key: the stamp (time, strain), a labelled scale
//! bar and the legend of the colours. A 3D state is drawn as two panels: the
//! slice through the mid-plane z = z_mid (each sphere cut to its circle) and
//! the projection along z (nearest particles on top).

use tiny_skia::{Color, FillRule, Paint, PathBuilder, Pixmap, Rect, Stroke, Transform};

use crate::text::{advance, draw_text};

/// One particle to draw.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Disc {
    /// Centre, m (z ignored in 2D).
    pub centre: [f64; 3],
    /// Radius, m.
    pub radius: f64,
    /// Fill colour, sRGB.
    pub colour: [u8; 3],
}

/// A wall to draw: a point of its plane and its normal.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WallMark {
    /// A point of the plane, m.
    pub point: [f64; 3],
    /// Unit normal.
    pub normal: [f64; 3],
}

/// What a picture's colours mean.
#[derive(Clone, Debug, Default, PartialEq)]
pub enum Legend {
    /// Nothing said.
    #[default]
    None,
    /// Named colours (kinds, cells).
    Categories(Vec<(String, [u8; 3])>),
    /// The sequential map of [`sequential_colour`] from 0 to `max`, e.g.
    /// `label: "contact force"`, `max: 12.5`, `unit: "nN"`.
    Ramp {
        /// What is coloured.
        label: String,
        /// The value of the darkest colour, in `unit`.
        max: f64,
        /// Its unit.
        unit: String,
    },
}

/// What a picture shows.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct PictureInput {
    /// 2 or 3.
    pub dimension: usize,
    /// The particles.
    pub discs: Vec<Disc>,
    /// The walls.
    pub walls: Vec<WallMark>,
    /// What the colours mean.
    pub legend: Legend,
    /// What is stamped at the top left, e.g. `["t = 12.5 s", "strain 20.0%"]`.
    pub stamp: Vec<String>,
}

/// A colour on a sequential map for `t` in [0, 1], darker for larger values
/// (as the contact-force shading of the paper's Fig 3).
pub fn sequential_colour(t: f64) -> [u8; 3] {
    let c = colorous::INFERNO.eval_continuous((1.0 - t.clamp(0.0, 1.0)) * 0.9 + 0.05);
    [c.r, c.g, c.b]
}

/// A distinct colour for a category (e.g. a cell id).
pub fn category_colour(index: u64) -> [u8; 3] {
    let c = colorous::TABLEAU10[(index % 10) as usize];
    [c.r, c.g, c.b]
}

/// View of world rectangle [x0, x1] x [y0, y1] onto a panel `h` pixels high
/// at offset (`left`, `top`), y up.
#[derive(Clone, Copy)]
struct View {
    x0: f64,
    y0: f64,
    scale: f64,
    left: f64,
    top: f64,
    h: f64,
}

impl View {
    fn px(&self, x: f64, y: f64) -> (f32, f32) {
        (((x - self.x0) * self.scale + self.left) as f32, (self.top + self.h - (y - self.y0) * self.scale) as f32)
    }
}

fn bounds(discs: &[Disc]) -> Option<[f64; 4]> {
    let mut b = [f64::INFINITY, f64::INFINITY, f64::NEG_INFINITY, f64::NEG_INFINITY];
    for d in discs {
        b[0] = b[0].min(d.centre[0] - d.radius);
        b[1] = b[1].min(d.centre[1] - d.radius);
        b[2] = b[2].max(d.centre[0] + d.radius);
        b[3] = b[3].max(d.centre[1] + d.radius);
    }
    (b.iter().all(|v| v.is_finite())).then_some(b)
}

fn paint(rgb: [u8; 3]) -> Paint<'static> {
    let mut p = Paint::default();
    p.set_color(Color::from_rgba8(rgb[0], rgb[1], rgb[2], 255));
    p.anti_alias = true;
    p
}

fn draw_panel(pixmap: &mut Pixmap, view: View, discs: &[Disc], walls: &[WallMark], frame: [f64; 4]) {
    let outline = paint([40, 40, 40]);
    for d in discs {
        let (cx, cy) = view.px(d.centre[0], d.centre[1]);
        let r = (d.radius * view.scale) as f32;
        if !(r > 0.0) || !cx.is_finite() || !cy.is_finite() {
            continue;
        }
        if let Some(path) = PathBuilder::from_circle(cx, cy, r.max(0.5)) {
            pixmap.fill_path(&path, &paint(d.colour), FillRule::Winding, Transform::identity(), None);
            if r > 4.0 {
                let stroke = Stroke { width: (r * 0.08).min(1.5), ..Stroke::default() };
                pixmap.stroke_path(&path, &outline, &stroke, Transform::identity(), None);
            }
        }
    }
    // walls: the plane's trace, clipped to the panel's frame
    let wall_paint = paint([90, 90, 90]);
    for w in walls {
        let Some(((ax, ay), (bx, by))) = trace_in_frame(w, frame) else { continue };
        let mut pb = PathBuilder::new();
        let (p0, p1) = (view.px(ax, ay), view.px(bx, by));
        pb.move_to(p0.0, p0.1);
        pb.line_to(p1.0, p1.1);
        if let Some(path) = pb.finish() {
            let stroke = Stroke { width: 3.0, ..Stroke::default() };
            pixmap.stroke_path(&path, &wall_paint, &stroke, Transform::identity(), None);
        }
    }
}

/// The segment of a wall's trace (the line through its point, normal to its
/// normal, in the xy-plane) inside `frame` = [x0, y0, x1, y1] (Liang-Barsky).
type Segment = ((f64, f64), (f64, f64));

fn trace_in_frame(w: &WallMark, frame: [f64; 4]) -> Option<Segment> {
    let (nx, ny) = (w.normal[0], w.normal[1]);
    let len = nx.hypot(ny);
    if !(len > 1e-12) {
        return None;
    }
    let (tx, ty) = (-ny / len, nx / len);
    let (px, py) = (w.point[0], w.point[1]);
    let (mut lo, mut hi) = (f64::NEG_INFINITY, f64::INFINITY);
    for (d, p, min, max) in [(tx, px, frame[0], frame[2]), (ty, py, frame[1], frame[3])] {
        if d.abs() < 1e-15 {
            if p < min || p > max {
                return None;
            }
        } else {
            let (t0, t1) = ((min - p) / d, (max - p) / d);
            lo = lo.max(t0.min(t1));
            hi = hi.min(t0.max(t1));
        }
    }
    (lo < hi).then_some(((px + tx * lo, py + ty * lo), (px + tx * hi, py + ty * hi)))
}

/// A round scale-bar length near a fifth of `extent` (m): 1, 2 or 5 x 10^k.
pub fn scale_bar_length(extent: f64) -> f64 {
    let target = extent / 5.0;
    let p = 10f64.powf(target.log10().floor());
    [5.0, 2.0, 1.0].into_iter().map(|m| m * p).find(|&l| l <= target).unwrap_or(p)
}

/// A length as a scale bar's label: `500 nm`, `10 µm`, `2 mm`.
pub fn length_label(metres: f64) -> String {
    let (value, unit) = if metres < 1e-6 {
        (metres * 1e9, "nm")
    } else if metres < 1e-3 {
        (metres * 1e6, "µm")
    } else {
        (metres * 1e3, "mm")
    };
    format!("{} {unit}", trim_number(value))
}

/// A number to three significant figures, without trailing zeros.
fn trim_number(v: f64) -> String {
    let digits =
        if v == 0.0 || !v.is_finite() { 0 } else { (2 - v.abs().log10().floor() as i32).clamp(0, 12) as usize };
    let text = format!("{v:.digits$}");
    let text = if text.contains('.') { text.trim_end_matches('0').trim_end_matches('.') } else { &text };
    text.to_string()
}

/// The key band above the panels: the stamp and the scale bar on the first
/// line, the legend on the lines below. Returns its height for `width_px`.
struct Key {
    scale: u32,
    line: u32,
    pad: u32,
}

impl Key {
    fn for_width(width_px: u32) -> Self {
        let scale = (width_px / 400).clamp(1, 3);
        Self { scale, line: advance(scale) + 4 * scale, pad: 4 * scale }
    }

    /// The legend's entries laid out in lines across `width_px`: (text, swatch) per entry.
    fn legend_lines(&self, legend: &Legend, width_px: u32) -> Vec<Vec<(String, Option<[u8; 3]>)>> {
        let entries: Vec<(String, Option<[u8; 3]>)> = match legend {
            Legend::None => return Vec::new(),
            Legend::Categories(c) => c.iter().map(|(name, rgb)| (name.clone(), Some(*rgb))).collect(),
            Legend::Ramp { .. } => return vec![Vec::new()],
        };
        let mut lines: Vec<Vec<(String, Option<[u8; 3]>)>> = vec![Vec::new()];
        let mut used = self.pad;
        for entry in entries {
            let w = self.entry_width(&entry.0);
            if used + w > width_px && lines.last().is_some_and(|l| !l.is_empty()) {
                lines.push(Vec::new());
                used = self.pad;
            }
            used += w;
            if let Some(line) = lines.last_mut() {
                line.push(entry);
            }
        }
        lines
    }

    fn entry_width(&self, text: &str) -> u32 {
        // a swatch, a space, the text, two spaces
        advance(self.scale) * (text.chars().count() as u32 + 4)
    }

    fn height(&self, legend: &Legend, width_px: u32) -> u32 {
        self.pad * 2 + self.line * (1 + self.legend_lines(legend, width_px).len() as u32)
    }

    fn draw(&self, pixmap: &mut Pixmap, input: &PictureInput, bar: (f64, f32)) {
        let width = pixmap.width();
        let black = [0, 0, 0];
        let (pad, glyph) = (self.pad, advance(self.scale));
        let stamp = input.stamp.join("   ");
        draw_text(pixmap, &stamp, (pad, pad), self.scale, black, width.saturating_sub(2 * pad));
        // the scale bar at the right of the first line, its length beside it
        let label = length_label(bar.0);
        let label_w = glyph * label.chars().count() as u32;
        let bar_px = bar.1.max(1.0);
        let bar_left = width as f32 - pad as f32 - label_w as f32 - glyph as f32 - bar_px;
        if let Some(r) =
            Rect::from_xywh(bar_left, (pad + glyph / 2) as f32 - self.scale as f32, bar_px, 2.0 * self.scale as f32)
        {
            pixmap.fill_rect(r, &paint(black), Transform::identity(), None);
        }
        draw_text(pixmap, &label, (width.saturating_sub(pad + label_w), pad), self.scale, black, label_w);
        let top = pad + self.line;
        if let Legend::Ramp { label, max, unit } = &input.legend {
            let text = format!("{label}: 0");
            draw_text(pixmap, &text, (pad, top), self.scale, black, width);
            let ramp_left = pad + glyph * (text.chars().count() as u32 + 1);
            let ramp_w = 24 * glyph;
            for k in 0..ramp_w {
                let rgb = sequential_colour(f64::from(k) / f64::from(ramp_w.max(1)));
                if let Some(r) = Rect::from_xywh((ramp_left + k) as f32, top as f32, 1.0, glyph as f32) {
                    pixmap.fill_rect(r, &paint(rgb), Transform::identity(), None);
                }
            }
            let end = format!("{} {unit}", trim_number(*max));
            draw_text(pixmap, &end, (ramp_left + ramp_w + glyph, top), self.scale, black, width);
        }
        for (row, entries) in self.legend_lines(&input.legend, width).iter().enumerate() {
            let y = top + row as u32 * self.line;
            let mut x = pad;
            for (text, swatch) in entries {
                if let Some(rgb) = swatch
                    && let Some(r) = Rect::from_xywh(x as f32, y as f32, glyph as f32, glyph as f32)
                {
                    pixmap.fill_rect(r, &paint(*rgb), Transform::identity(), None);
                }
                draw_text(pixmap, text, (x + 2 * glyph, y), self.scale, black, width.saturating_sub(x));
                x += self.entry_width(text);
            }
        }
    }
}

/// Renders the picture as PNG bytes, `width_px` wide: the key band above
/// the panels.
///
/// ```
/// use tessera_io::{Disc, PictureInput, render_png};
/// let input = PictureInput {
///     dimension: 2,
///     discs: vec![Disc { centre: [0.0; 3], radius: 1e-6, colour: [200, 50, 50] }],
///     legend: tessera_io::Legend::Categories(vec![("C".into(), [200, 50, 50])]),
///     stamp: vec!["t = 0.5 s".into()],
///     ..PictureInput::default()
/// };
/// let png = render_png(&input, 200).unwrap();
/// assert_eq!(&png[1..4], b"PNG");
/// ```
pub fn render_png(input: &PictureInput, width_px: u32) -> Result<Vec<u8>, String> {
    let panels = if input.dimension == 3 { 2 } else { 1 };
    let mut b = bounds(&input.discs).unwrap_or([-1e-6, -1e-6, 1e-6, 1e-6]);
    // walls near the tissue (within half its extent) are brought into view
    let reach = 0.5 * (b[2] - b[0]).max(b[3] - b[1]);
    for w in &input.walls {
        let (x, y) = (w.point[0], w.point[1]);
        let near_x = w.normal[0].abs() > 0.5 && x > b[0] - reach && x < b[2] + reach;
        let near_y = w.normal[1].abs() > 0.5 && y > b[1] - reach && y < b[3] + reach;
        if near_x {
            (b[0], b[2]) = (b[0].min(x), b[2].max(x));
        }
        if near_y {
            (b[1], b[3]) = (b[1].min(y), b[3].max(y));
        }
    }
    let pad = 0.05 * (b[2] - b[0]).max(b[3] - b[1]).max(1e-9);
    let frame = [b[0] - pad, b[1] - pad, b[2] + pad, b[3] + pad];
    let panel_w = f64::from(width_px) / panels as f64;
    let scale = panel_w / (frame[2] - frame[0]);
    let h = ((frame[3] - frame[1]) * scale).clamp(16.0, 16_384.0);
    let key = Key::for_width(width_px);
    let top = key.height(&input.legend, width_px);
    let mut pixmap = Pixmap::new(width_px, h.ceil() as u32 + top).ok_or("picture size out of range")?;
    pixmap.fill(Color::WHITE);
    let top = f64::from(top);
    let view = |k: usize| View { x0: frame[0], y0: frame[1], scale, left: k as f64 * panel_w, top, h };
    if panels == 1 {
        draw_panel(&mut pixmap, view(0), &input.discs, &input.walls, frame);
    } else {
        let (zmin, zmax) = input
            .discs
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), d| (lo.min(d.centre[2]), hi.max(d.centre[2])));
        let z_mid = 0.5 * (zmin + zmax);
        let slice: Vec<Disc> = input
            .discs
            .iter()
            .filter_map(|d| {
                let dz = d.centre[2] - z_mid;
                (dz.abs() < d.radius).then(|| Disc { radius: (d.radius * d.radius - dz * dz).sqrt(), ..*d })
            })
            .collect();
        let mut projection = input.discs.clone();
        projection.sort_by(|a, b| a.centre[2].total_cmp(&b.centre[2]));
        let walls: Vec<WallMark> = input.walls.iter().filter(|w| w.normal[2].abs() < 0.999).copied().collect();
        draw_panel(&mut pixmap, view(0), &slice, &walls, frame);
        draw_panel(&mut pixmap, view(1), &projection, &walls, frame);
        if let Some(r) = Rect::from_xywh(panel_w as f32 - 1.0, top as f32, 2.0, h as f32) {
            pixmap.fill_rect(r, &paint([0, 0, 0]), Transform::identity(), None);
        }
    }
    if let Some(r) = Rect::from_xywh(0.0, top as f32 - 1.0, width_px as f32, 1.0) {
        pixmap.fill_rect(r, &paint([200, 200, 200]), Transform::identity(), None);
    }
    let bar = scale_bar_length(frame[2] - frame[0]);
    key.draw(&mut pixmap, input, (bar, (bar * scale) as f32));
    pixmap.encode_png().map_err(|e| e.to_string())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wall_traces_are_clipped_to_the_frame() {
        let floor = WallMark { point: [0.0, 1.0, 0.0], normal: [0.0, 1.0, 0.0] };
        let ((ax, ay), (bx, by)) = trace_in_frame(&floor, [-2.0, -2.0, 3.0, 2.0]).unwrap();
        assert_eq!((ax.min(bx), ax.max(bx), ay, by), (-2.0, 3.0, 1.0, 1.0));
        assert!(trace_in_frame(&floor, [-2.0, 2.0, 3.0, 4.0]).is_none());
    }

    #[test]
    fn scale_bar_labels_read_in_the_length_s_unit() {
        assert_eq!(length_label(10e-6), "10 µm");
        assert_eq!(length_label(5e-7), "500 nm");
        assert_eq!(length_label(2e-3), "2 mm");
        assert_eq!(length_label(2.5e-6), "2.5 µm");
        assert_eq!(trim_number(13.516), "13.5");
        assert_eq!(trim_number(0.012345), "0.0123");
        assert_eq!(trim_number(1500.0), "1500");
    }

    #[test]
    fn a_legend_wraps_to_the_picture_s_width() {
        let key = Key::for_width(200);
        let many = Legend::Categories((0..20).map(|i| (format!("cell {i}"), [0, 0, 0])).collect());
        let lines = key.legend_lines(&many, 200);
        assert!(lines.len() > 3 && lines.iter().all(|l| !l.is_empty()));
        for line in &lines {
            let used: u32 = line.iter().map(|(t, _)| key.entry_width(t)).sum();
            assert!(used + key.pad <= 200 || line.len() == 1, "{line:?}");
        }
        assert!(key.height(&many, 200) > key.height(&Legend::None, 200));
    }

    #[test]
    fn scale_bars_are_round() {
        assert_eq!(scale_bar_length(10e-6), 2e-6);
        assert!((scale_bar_length(30e-6) - 5e-6).abs() < 1e-18);
        assert!((scale_bar_length(4e-6) - 5e-7).abs() < 1e-18);
    }

    #[test]
    fn a_disc_is_painted_where_it_lies() {
        let input = PictureInput {
            dimension: 2,
            discs: vec![Disc { centre: [0.0; 3], radius: 1e-6, colour: [255, 0, 0] }],
            ..PictureInput::default()
        };
        let png = render_png(&input, 100).unwrap();
        let pixmap = Pixmap::decode_png(&png).unwrap();
        let top = Key::for_width(100).height(&Legend::None, 100);
        let centre = pixmap.pixel(50, top + (pixmap.height() - top) / 2).unwrap();
        assert_eq!((centre.red(), centre.green(), centre.blue()), (255, 0, 0));
        let corner = pixmap.pixel(1, 1).unwrap();
        assert_eq!((corner.red(), corner.green(), corner.blue()), (255, 255, 255));
    }
}
