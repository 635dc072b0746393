//! `tessera render`: a PNG of a frame written by `tessera run`.

use std::path::Path;

use tessera_io::{WallMark, render_png, write_atomic};
use tessera_scene::ColourBy;

use crate::{
    error::{CliError, io},
    observe,
};

/// The walls of the frame at `frame`: the file of the same name in the run
/// directory's `walls/` (none for a scene without walls).
fn walls_beside(frame: &Path) -> Result<Vec<WallMark>, CliError> {
    let (Some(name), Some(frames)) = (frame.file_name(), frame.parent()) else { return Ok(Vec::new()) };
    let path = frames.parent().unwrap_or(Path::new("")).join("walls").join(name);
    let Ok(text) = std::fs::read_to_string(&path) else { return Ok(Vec::new()) };
    let walls = tessera_io::read_walls_vtp(&text)
        .map_err(|e| CliError::BadInput(format!("{}: not a Tessera walls file ({e})", path.display())))?;
    Ok(walls.walls.iter().map(|w| WallMark { point: w.point, normal: w.normal }).collect())
}

/// Renders the `.vtp` frame at `frame` to `out`, with the walls beside it
/// (`walls/` of the same run directory).
pub fn render(frame: &Path, out: &Path, colour_by: ColourBy, width_px: u32) -> Result<(), CliError> {
    if !(16..=16_384).contains(&width_px) {
        return Err(CliError::BadInput(format!("--width: must lie in [16, 16384], got {width_px}")));
    }
    let text = std::fs::read_to_string(frame)
        .map_err(|e| CliError::BadInput(format!("{}: cannot read the frame ({e})", frame.display())))?;
    let data = tessera_io::read_vtp(&text)
        .map_err(|e| CliError::BadInput(format!("{}: not a Tessera frame ({e})", frame.display())))?;
    let dimension = if data.position.iter().all(|p| p[2] == 0.0) { 2 } else { 3 };
    let walls = walls_beside(frame)?;
    let input = observe::picture(&data, dimension, walls, colour_by, None);
    let png = render_png(&input, width_px).map_err(|e| io(out, e))?;
    write_atomic(out, &png).map_err(|e| io(out, e))
}
