//! Reading a scene file named on the command line into a resolved scene.

use std::path::Path;

use tessera_scene::{LengthUnit, Scene};

use crate::error::CliError;

/// Reads, overrides (`--set`), validates the format of and resolves the scene
/// at `path`; `seed` replaces the scene's seed.
pub fn load(path: &Path, sets: &[String], seed: Option<u64>) -> Result<Scene, CliError> {
    load_with_unit(path, sets, seed).map(|(scene, _)| scene)
}

/// [`load`], and the length unit the scene was written in (resolving
/// converts it to metres).
pub fn load_with_unit(path: &Path, sets: &[String], seed: Option<u64>) -> Result<(Scene, LengthUnit), CliError> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| CliError::BadInput(format!("{}: cannot read the scene ({e})", path.display())))?;
    let scene = tessera_scene::load_scene(&text, sets)?;
    let unit = scene.length_unit;
    Ok((tessera_scene::resolve(scene, seed), unit))
}
