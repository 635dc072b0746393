//! Reading a scene file named on the command line into a resolved scene.

use std::path::Path;

use tessera_scene::Scene;

use crate::error::CliError;

/// Reads, overrides (`--set`), validates the format of and resolves the scene
/// at `path`; `seed` replaces the scene's seed.
pub fn load(path: &Path, sets: &[String], seed: Option<u64>) -> Result<Scene, CliError> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| CliError::BadInput(format!("{}: cannot read the scene ({e})", path.display())))?;
    let scene = tessera_scene::load_scene(&text, sets)?;
    Ok(tessera_scene::resolve(scene, seed))
}
