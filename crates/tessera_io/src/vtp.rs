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
/// };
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
