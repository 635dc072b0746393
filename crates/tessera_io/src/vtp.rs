//! ParaView frames: VTK XML PolyData (`.vtp`) with one vertex per particle,
//! the walls beside them as lines (2D) or quadrilaterals (3D), and the `.pvd`
//! collection that makes a time series of both.
//!
//! Arrays are inline base64 binary with a `UInt64` byte-count header encoded
//! together with the data (the form VTK's reader accepts). Points always have
//! three components (z = 0 in 2D). Each file carries its simulated time as
//! the field `TimeValue` (what ParaView reads as a dataset's time) and the
//! names its numbers stand for as string fields (`kind_names`, `wall_names`).

use base64::Engine;
use std::fmt::Write;

/// Per-particle data of one frame, in any fixed order.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Frame {
    /// Simulated time, s.
    pub time: f64,
    /// Kind names, by kind index: `kind_names[kind[i]]` is particle `i`'s.
    pub kind_names: Vec<String>,
    /// Positions, m (x, y, z).
    pub position: Vec<[f64; 3]>,
    /// Stable particle ids.
    pub id: Vec<u64>,
    /// Kind indices.
    pub kind: Vec<i32>,
    /// Cell ids, -1 for none.
    pub cell: Vec<i64>,
    /// Radii, m.
    pub radius: Vec<f64>,
    /// Velocities, m/s.
    pub velocity: Vec<[f64; 3]>,
    /// Total forces, N.
    pub force: Vec<[f64; 3]>,
    /// Contact-force magnitudes, N.
    pub contact_force: Vec<f64>,
    /// Display colours (sRGB), e.g. the kind's.
    pub colour: Vec<[u8; 3]>,
}

fn encode(bytes: &[u8]) -> String {
    let mut buf = Vec::with_capacity(8 + bytes.len());
    buf.extend_from_slice(&(bytes.len() as u64).to_le_bytes());
    buf.extend_from_slice(bytes);
    base64::engine::general_purpose::STANDARD.encode(buf)
}

fn array(out: &mut String, ty: &str, name: &str, components: usize, bytes: &[u8]) {
    let _ = writeln!(
        out,
        r#"        <DataArray type="{ty}" Name="{name}" NumberOfComponents="{components}" format="binary">{}</DataArray>"#,
        encode(bytes)
    );
}

fn f64s(v: impl Iterator<Item = f64>) -> Vec<u8> {
    v.flat_map(f64::to_le_bytes).collect()
}

/// A VTK string array: each string's bytes followed by a NUL.
fn strings(out: &mut String, name: &str, values: &[String]) {
    let bytes: Vec<u8> = values.iter().flat_map(|v| v.bytes().filter(|&b| b != 0).chain([0])).collect();
    let _ = writeln!(
        out,
        r#"        <DataArray type="String" Name="{name}" NumberOfTuples="{}" format="binary">{}</DataArray>"#,
        values.len(),
        encode(&bytes)
    );
}

/// The document's head and its field data: the time and the named lookups.
fn head(out: &mut String, time: f64, names: &[(&str, &[String])]) {
    out.push_str("<?xml version=\"1.0\"?>\n");
    out.push_str(
        "<VTKFile type=\"PolyData\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">\n  <PolyData>\n",
    );
    out.push_str("    <FieldData>\n");
    let _ = writeln!(
        out,
        r#"        <DataArray type="Float64" Name="TimeValue" NumberOfTuples="1" format="binary">{}</DataArray>"#,
        encode(&time.to_le_bytes())
    );
    for (name, values) in names {
        strings(out, name, values);
    }
    out.push_str("    </FieldData>\n");
}

/// The frame as a `.vtp` document.
///
/// ```
/// let frame = tessera_io::Frame {
///     time: 0.5, kind_names: vec!["M".into(), "C".into()],
///     position: vec![[0.0, 0.0, 0.0]], id: vec![7], kind: vec![1], cell: vec![-1],
///     radius: vec![0.25e-6], velocity: vec![[0.0; 3]], force: vec![[0.0; 3]], contact_force: vec![0.0],
///     colour: vec![[200, 60, 60]],
/// };
/// assert_eq!(tessera_io::read_vtp(&tessera_io::vtp(&frame)).unwrap(), frame);
/// let text = tessera_io::vtp(&frame);
/// assert!(text.contains(r#"NumberOfPoints="1""#));
/// ```
pub fn vtp(frame: &Frame) -> String {
    let n = frame.position.len();
    let mut out = String::new();
    head(&mut out, frame.time, &[("kind_names", &frame.kind_names)]);
    let _ = writeln!(
        out,
        r#"    <Piece NumberOfPoints="{n}" NumberOfVerts="{n}" NumberOfLines="0" NumberOfStrips="0" NumberOfPolys="0">"#
    );
    out.push_str("      <PointData Scalars=\"radius\" Vectors=\"velocity\">\n");
    array(&mut out, "Int64", "id", 1, &frame.id.iter().flat_map(|&i| (i as i64).to_le_bytes()).collect::<Vec<_>>());
    array(&mut out, "Int32", "kind", 1, &frame.kind.iter().flat_map(|k| k.to_le_bytes()).collect::<Vec<_>>());
    array(&mut out, "Int64", "cell_id", 1, &frame.cell.iter().flat_map(|c| c.to_le_bytes()).collect::<Vec<_>>());
    array(&mut out, "Float64", "radius", 1, &f64s(frame.radius.iter().copied()));
    array(&mut out, "Float64", "diameter", 1, &f64s(frame.radius.iter().map(|r| 2.0 * r)));
    array(&mut out, "Float64", "velocity", 3, &f64s(frame.velocity.iter().flatten().copied()));
    array(&mut out, "Float64", "force", 3, &f64s(frame.force.iter().flatten().copied()));
    array(&mut out, "Float64", "contact_force", 1, &f64s(frame.contact_force.iter().copied()));
    array(&mut out, "UInt8", "colour", 3, &frame.colour.iter().flatten().copied().collect::<Vec<_>>());
    out.push_str("      </PointData>\n      <Points>\n");
    array(&mut out, "Float64", "Points", 3, &f64s(frame.position.iter().flatten().copied()));
    out.push_str("      </Points>\n      <Verts>\n");
    let ids: Vec<u8> = (0..n as i64).flat_map(i64::to_le_bytes).collect();
    let offsets: Vec<u8> = (1..=n as i64).flat_map(i64::to_le_bytes).collect();
    array(&mut out, "Int64", "connectivity", 1, &ids);
    array(&mut out, "Int64", "offsets", 1, &offsets);
    out.push_str("      </Verts>\n    </Piece>\n  </PolyData>\n</VTKFile>\n");
    out
}

/// One wall at one time, for the walls' file beside a frame.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct WallShape {
    /// The wall's name.
    pub name: String,
    /// A point of its plane at this time, m.
    pub point: [f64; 3],
    /// Its unit normal (towards the particles it holds).
    pub normal: [f64; 3],
    /// The force the particles exert on it, N.
    pub force: [f64; 3],
    /// The outline drawn: two ends of a line in 2D, four corners in 3D, m.
    pub outline: Vec<[f64; 3]>,
}

/// The walls of one frame.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct WallFrame {
    /// Simulated time, s.
    pub time: f64,
    /// The walls, in the scene's order.
    pub walls: Vec<WallShape>,
}

/// The outline of a wall's plane (through `point`, normal `normal`) over the
/// box `low`..`high` that holds the particles, widened on each side by a
/// fifth of the box: a line in 2D (`dimension` 2, in the xy plane), a
/// quadrilateral in 3D.
///
/// ```
/// let line = tessera_io::wall_outline([0.0, -1.0, 0.0], [0.0, 1.0, 0.0], [-1.0, -1.0, 0.0], [1.0, 1.0, 0.0], 2);
/// assert_eq!(line, vec![[1.4, -1.0, 0.0], [-1.4, -1.0, 0.0]]);
/// ```
pub fn wall_outline(
    point: [f64; 3],
    normal: [f64; 3],
    low: [f64; 3],
    high: [f64; 3],
    dimension: usize,
) -> Vec<[f64; 3]> {
    let dot = |a: [f64; 3], b: [f64; 3]| a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
    let unit = |a: [f64; 3]| {
        let l = dot(a, a).sqrt();
        if l > 0.0 { [a[0] / l, a[1] / l, a[2] / l] } else { a }
    };
    let n = unit(normal);
    // the plane's tangents: in 2D the one in the xy plane, in 3D two
    // orthogonal ones from the axis least aligned with the normal
    let t1 = if dimension == 2 {
        [-n[1], n[0], 0.0]
    } else {
        let axis = if n[0].abs() < 0.9 { [1.0, 0.0, 0.0] } else { [0.0, 1.0, 0.0] };
        let d = dot(axis, n);
        unit([axis[0] - d * n[0], axis[1] - d * n[1], axis[2] - d * n[2]])
    };
    let t2 = [n[1] * t1[2] - n[2] * t1[1], n[2] * t1[0] - n[0] * t1[2], n[0] * t1[1] - n[1] * t1[0]];
    // the box's corners' extent along a tangent, measured from `point`
    let span = |t: [f64; 3]| {
        let mut range = (f64::INFINITY, f64::NEG_INFINITY);
        for c in 0..8 {
            let corner = [0, 1, 2].map(|i| if c & (1 << i) == 0 { low[i] } else { high[i] });
            let s = dot([corner[0] - point[0], corner[1] - point[1], corner[2] - point[2]], t);
            range = (range.0.min(s), range.1.max(s));
        }
        let pad = 0.2 * (range.1 - range.0);
        (range.0 - pad, range.1 + pad)
    };
    let at = |a: f64, b: f64| [0, 1, 2].map(|i| point[i] + a * t1[i] + b * t2[i]);
    let (a0, a1) = span(t1);
    if dimension == 2 {
        return vec![at(a0, 0.0), at(a1, 0.0)];
    }
    let (b0, b1) = span(t2);
    vec![at(a0, b0), at(a1, b0), at(a1, b1), at(a0, b1)]
}

/// The walls as a `.vtp` document: one line or polygon a wall, with the cell
/// arrays `wall` (its index), `normal`, `point` (m) and `force` (N), and the
/// names as the field `wall_names`.
///
/// ```
/// let walls = tessera_io::WallFrame {
///     time: 2.0,
///     walls: vec![tessera_io::WallShape {
///         name: "floor".into(), point: [0.0; 3], normal: [0.0, 1.0, 0.0], force: [0.0, -1e-9, 0.0],
///         outline: vec![[-1e-5, 0.0, 0.0], [1e-5, 0.0, 0.0]],
///     }],
/// };
/// assert_eq!(tessera_io::read_walls_vtp(&tessera_io::walls_vtp(&walls)).unwrap(), walls);
/// ```
pub fn walls_vtp(frame: &WallFrame) -> String {
    let names: Vec<String> = frame.walls.iter().map(|w| w.name.clone()).collect();
    // VTK orders a piece's cells verts, lines, strips, polys: the cells, their
    // points and their arrays follow that order
    let mut ordered: Vec<(i32, &WallShape)> = (0..).zip(&frame.walls).collect();
    ordered.sort_by_key(|(_, w)| w.outline.len() > 2);
    let points: Vec<[f64; 3]> = ordered.iter().flat_map(|(_, w)| w.outline.iter().copied()).collect();
    let (mut lines, mut polys) = (Vec::new(), Vec::new());
    let mut first = 0i64;
    for (_, w) in &ordered {
        let ids: Vec<i64> = (first..first + w.outline.len() as i64).collect();
        first += w.outline.len() as i64;
        if w.outline.len() > 2 { polys.push(ids) } else { lines.push(ids) }
    }
    let mut out = String::new();
    head(&mut out, frame.time, &[("wall_names", &names)]);
    let _ = writeln!(
        out,
        r#"    <Piece NumberOfPoints="{}" NumberOfVerts="0" NumberOfLines="{}" NumberOfStrips="0" NumberOfPolys="{}">"#,
        points.len(),
        lines.len(),
        polys.len()
    );
    out.push_str("      <CellData Vectors=\"force\">\n");
    array(&mut out, "Int32", "wall", 1, &ordered.iter().flat_map(|(i, _)| i.to_le_bytes()).collect::<Vec<_>>());
    array(&mut out, "Float64", "normal", 3, &f64s(ordered.iter().flat_map(|(_, w)| w.normal)));
    array(&mut out, "Float64", "point", 3, &f64s(ordered.iter().flat_map(|(_, w)| w.point)));
    array(&mut out, "Float64", "force", 3, &f64s(ordered.iter().flat_map(|(_, w)| w.force)));
    out.push_str("      </CellData>\n      <Points>\n");
    array(&mut out, "Float64", "Points", 3, &f64s(points.iter().flatten().copied()));
    out.push_str("      </Points>\n");
    for (tag, cells) in [("Lines", &lines), ("Polys", &polys)] {
        let _ = writeln!(out, "      <{tag}>");
        let connectivity: Vec<u8> = cells.iter().flatten().flat_map(|i| i.to_le_bytes()).collect();
        let offsets: Vec<u8> = cells
            .iter()
            .scan(0i64, |end, c| {
                *end += c.len() as i64;
                Some(*end)
            })
            .flat_map(i64::to_le_bytes)
            .collect();
        array(&mut out, "Int64", "connectivity", 1, &connectivity);
        array(&mut out, "Int64", "offsets", 1, &offsets);
        let _ = writeln!(out, "      </{tag}>");
    }
    out.push_str("    </Piece>\n  </PolyData>\n</VTKFile>\n");
    out
}

/// One dataset of a `.pvd` collection.
#[derive(Clone, Debug, PartialEq)]
pub struct PvdEntry {
    /// Simulated time, s.
    pub time: f64,
    /// Its part: the datasets of one time and different parts are shown together.
    pub part: usize,
    /// The file, relative to the collection.
    pub file: String,
}

/// A `.pvd` collection of datasets.
///
/// ```
/// let entry = tessera_io::PvdEntry { time: 0.0, part: 1, file: "walls/000000.vtp".into() };
/// let text = tessera_io::pvd(&[entry]);
/// assert!(text.contains(r#"timestep="0" group="" part="1" file="walls/000000.vtp""#));
/// ```
pub fn pvd(entries: &[PvdEntry]) -> String {
    let mut out = String::from(
        "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"LittleEndian\">\n  <Collection>\n",
    );
    for e in entries {
        let _ = writeln!(out, r#"    <DataSet timestep="{}" group="" part="{}" file="{}"/>"#, e.time, e.part, e.file);
    }
    out.push_str("  </Collection>\n</VTKFile>\n");
    out
}

/// The raw bytes of the data array called `name` in a `.vtp` written by [`vtp`].
fn read_array(text: &str, name: &str) -> Result<Vec<u8>, String> {
    let key = format!("Name=\"{name}\"");
    let at = text.find(&key).ok_or_else(|| format!("no data array named {name}"))?;
    let start = text[at..].find('>').map(|i| at + i + 1).ok_or("unterminated DataArray")?;
    let end = text[start..].find("</DataArray>").map(|i| start + i).ok_or("unterminated DataArray")?;
    let raw = base64::engine::general_purpose::STANDARD
        .decode(text[start..end].trim())
        .map_err(|e| format!("array {name}: {e}"))?;
    if raw.len() < 8 || u64::from_le_bytes(raw[..8].try_into().unwrap_or_default()) as usize != raw.len() - 8 {
        return Err(format!("array {name}: byte count header does not match its payload"));
    }
    Ok(raw[8..].to_vec())
}

fn chunks<const N: usize, T>(bytes: &[u8], f: impl Fn([u8; N]) -> T) -> Vec<T> {
    bytes.chunks_exact(N).map(|c| f(c.try_into().unwrap_or([0; N]))).collect()
}

fn triples(v: Vec<f64>) -> Vec<[f64; 3]> {
    v.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect()
}

/// The strings of a string array written by [`vtp`] (none if it is absent:
/// frames written before it was).
fn read_strings(text: &str, name: &str) -> Result<Vec<String>, String> {
    if !text.contains(&format!("Name=\"{name}\"")) {
        return Ok(Vec::new());
    }
    let bytes = read_array(text, name)?;
    let mut values: Vec<String> = bytes.split(|&b| b == 0).map(|s| String::from_utf8_lossy(s).into_owned()).collect();
    values.pop(); // after the last NUL
    Ok(values)
}

/// The field `TimeValue` (0 if absent: frames written before it was).
fn read_time(text: &str) -> Result<f64, String> {
    if !text.contains("Name=\"TimeValue\"") {
        return Ok(0.0);
    }
    read_array(text, "TimeValue").map(|b| chunks(&b, f64::from_le_bytes).first().copied().unwrap_or(0.0))
}

/// Reads back a frame written by [`vtp`] (for `tessera render`).
pub fn read_vtp(text: &str) -> Result<Frame, String> {
    let f = |name| read_array(text, name).map(|b| chunks(&b, f64::from_le_bytes));
    let frame = Frame {
        time: read_time(text)?,
        kind_names: read_strings(text, "kind_names")?,
        position: triples(f("Points")?),
        id: chunks(&read_array(text, "id")?, |b| i64::from_le_bytes(b) as u64),
        kind: chunks(&read_array(text, "kind")?, i32::from_le_bytes),
        cell: chunks(&read_array(text, "cell_id")?, i64::from_le_bytes),
        radius: f("radius")?,
        velocity: triples(f("velocity")?),
        force: triples(f("force")?),
        contact_force: f("contact_force")?,
        colour: read_array(text, "colour")?.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect(),
    };
    let n = frame.position.len();
    let lengths = [frame.id.len(), frame.kind.len(), frame.cell.len(), frame.radius.len(), frame.colour.len()];
    if lengths.iter().any(|&l| l != n) {
        return Err(format!("arrays disagree on the number of points ({n} points, lengths {lengths:?})"));
    }
    Ok(frame)
}

/// Reads back walls written by [`walls_vtp`].
pub fn read_walls_vtp(text: &str) -> Result<WallFrame, String> {
    let f = |name| read_array(text, name).map(|b| triples(chunks(&b, f64::from_le_bytes)));
    let names = read_strings(text, "wall_names")?;
    let index = chunks(&read_array(text, "wall")?, i32::from_le_bytes);
    let (normal, point, force) = (f("normal")?, f("point")?, f("force")?);
    let points = f("Points")?;
    let counts = [index.len(), normal.len(), point.len(), force.len()];
    if counts.iter().any(|&c| c != names.len()) {
        return Err(format!("wall arrays disagree on the number of walls ({} names, lengths {counts:?})", names.len()));
    }
    let mut walls = vec![WallShape::default(); names.len()];
    // the cells in VTK's order (lines, then polygons) and their points in that order
    let mut sizes: Vec<(usize, usize)> = Vec::new();
    for tag in ["Lines", "Polys"] {
        let Some(at) = text.find(&format!("<{tag}>")) else { continue };
        let offsets = chunks(&read_array(&text[at..], "offsets")?, i64::from_le_bytes);
        let mut start = 0;
        for end in offsets {
            let end = end as usize;
            sizes.push((start, end.saturating_sub(start)));
            start = end;
        }
    }
    let mut first = 0;
    for (k, &i) in index.iter().enumerate() {
        let w = walls.get_mut(i as usize).ok_or_else(|| format!("wall index {i} out of range"))?;
        let n = sizes.get(k).map_or(0, |s| s.1);
        let outline = points.get(first..first + n).ok_or("wall outlines exceed the points")?;
        first += n;
        *w = WallShape {
            name: names[i as usize].clone(),
            point: point[k],
            normal: normal[k],
            force: force[k],
            outline: outline.to_vec(),
        };
    }
    Ok(WallFrame { time: read_time(text)?, walls })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn header_counts_payload_bytes() {
        let text = encode(&[1, 2, 3]);
        let raw = base64::engine::general_purpose::STANDARD.decode(text).unwrap();
        assert_eq!(u64::from_le_bytes(raw[..8].try_into().unwrap()), 3);
        assert_eq!(&raw[8..], &[1, 2, 3]);
    }

    #[test]
    fn empty_frame_is_a_valid_piece() {
        let text = vtp(&Frame::default());
        assert!(text.contains(r#"NumberOfPoints="0""#));
        assert!(text.ends_with("</VTKFile>\n"));
    }
}
