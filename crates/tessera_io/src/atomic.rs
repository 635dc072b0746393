//! Atomic files: written to a temporary file beside the target, then renamed,
//! so that a reader (or an interrupted run) never sees half a file.
//!
//! The temporary file has a name of its own, created exclusively (two writers
//! never share one, and a link planted where it would go is never followed);
//! the rename replaces whatever is at the target, a link included, without
//! writing through it; the directory is synced after the rename, so that the
//! new name survives a crash.

use std::{
    fs,
    io::{self, Write},
    path::Path,
};

/// Writes `bytes` to `path` atomically.
///
/// ```
/// let dir = tempfile::tempdir().unwrap();
/// let path = dir.path().join("summary.json");
/// tessera_io::write_atomic(&path, b"{}").unwrap();
/// assert_eq!(std::fs::read(&path).unwrap(), b"{}");
/// ```
pub fn write_atomic(path: &Path, bytes: &[u8]) -> io::Result<()> {
    let dir = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    let name = path.file_name().and_then(|n| n.to_str()).unwrap_or("file");
    let mut tmp = tempfile::Builder::new().prefix(&format!(".{name}.")).suffix(".tmp").tempfile_in(dir)?;
    tmp.write_all(bytes)?;
    tmp.as_file().sync_data()?;
    tmp.persist(path).map_err(|e| e.error)?;
    // the rename is durable once the directory is; a directory that cannot be
    // opened for syncing (some file systems) keeps the rename all the same
    if let Ok(d) = fs::File::open(dir) {
        d.sync_all().or_else(|e| if e.kind() == io::ErrorKind::InvalidInput { Ok(()) } else { Err(e) })?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[cfg(unix)]
    #[test]
    fn a_link_at_the_target_is_replaced_and_what_it_points_to_is_untouched() {
        let dir = tempfile::tempdir().unwrap();
        let outside = dir.path().join("outside.txt");
        fs::write(&outside, b"keep").unwrap();
        let inside = dir.path().join("run");
        fs::create_dir(&inside).unwrap();
        let target = inside.join("metrics.csv");
        std::os::unix::fs::symlink(&outside, &target).unwrap();
        // a link planted at the old fixed temporary name is ignored too
        std::os::unix::fs::symlink(&outside, inside.join(".metrics.csv.tmp")).unwrap();
        write_atomic(&target, b"new").unwrap();
        assert_eq!(fs::read(&outside).unwrap(), b"keep");
        assert!(!fs::symlink_metadata(&target).unwrap().file_type().is_symlink());
        assert_eq!(fs::read(&target).unwrap(), b"new");
    }

    #[test]
    fn no_temporary_file_is_left_behind() {
        let dir = tempfile::tempdir().unwrap();
        for k in 0..3 {
            write_atomic(&dir.path().join("a.json"), format!("{k}").as_bytes()).unwrap();
        }
        let names: Vec<_> = fs::read_dir(dir.path()).unwrap().map(|e| e.unwrap().file_name()).collect();
        assert_eq!(names, vec![std::ffi::OsString::from("a.json")]);
    }
}
