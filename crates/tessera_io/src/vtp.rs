//! ParaView frames: VTK XML PolyData (`.vtp`) with one vertex per particle, and
//! the `.pvd` collection that makes a time series of them.
//!
//! Arrays are inline base64 binary with a `UInt64` byte-count header encoded
//! together with the data (the form both VTK's reader and meshio accept).
//! Points always have three components (z = 0 in 2D).

use base64::Engine;
use std::fmt::Write;

/// Per-particle data of one frame, in any fixed order.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Frame {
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

/// The frame as a `.vtp` document.
///
/// ```
/// let frame = tessera_io::Frame {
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
    out.push_str("<?xml version=\"1.0\"?>\n");
    out.push_str(
        "<VTKFile type=\"PolyData\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">\n  <PolyData>\n",
    );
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

/// A `.pvd` collection of `(time in s, relative file path)` entries.
///
/// ```
/// let text = tessera_io::pvd(&[(0.0, "frames/000000.vtp".into())]);
/// assert!(text.contains(r#"timestep="0" group="" part="0" file="frames/000000.vtp""#));
/// ```
pub fn pvd(entries: &[(f64, String)]) -> String {
    let mut out = String::from(
        "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"LittleEndian\">\n  <Collection>\n",
    );
    for (t, file) in entries {
        let _ = writeln!(out, r#"    <DataSet timestep="{t}" group="" part="0" file="{file}"/>"#);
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

/// Reads back a frame written by [`vtp`] (for `tessera render`).
pub fn read_vtp(text: &str) -> Result<Frame, String> {
    let f = |name| read_array(text, name).map(|b| chunks(&b, f64::from_le_bytes));
    let frame = Frame {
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
