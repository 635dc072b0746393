//! The run directory: new or empty, locked while a run writes into it, and
//! holding no links, so that nothing outside it is read or written.
//!
//! A run takes an exclusive lock on `.tessera.lock` inside its directory for
//! as long as it writes there; a second run into the same directory is
//! refused while the lock is held (the operating system releases it when the
//! process ends, however it ends). A resume into a new directory first checks
//! the old one, then copies it without its `summary.json`: a run directory
//! never says `done` before the run that writes it has ended.

use std::{
    fs,
    path::{Path, PathBuf},
};

use crate::error::{CliError, io};

/// The lock file inside a run directory.
pub(super) const LOCK_FILE: &str = ".tessera.lock";

/// A run directory held by this process until dropped.
#[derive(Debug)]
pub(super) struct LockedDir {
    _lock: fs::File,
}

fn holds_only_the_lock(dir: &Path) -> Result<bool, CliError> {
    for entry in fs::read_dir(dir).map_err(|e| io(dir, e))? {
        if entry.map_err(|e| io(dir, e))?.file_name() != LOCK_FILE {
            return Ok(false);
        }
    }
    Ok(true)
}

/// Locks `dir` (named on the command line by `flag`) for this process.
fn lock(dir: &Path, flag: &str) -> Result<LockedDir, CliError> {
    let path = dir.join(LOCK_FILE);
    if fs::symlink_metadata(&path).is_ok_and(|m| !m.file_type().is_file()) {
        return Err(CliError::BadInput(format!("{flag} {}: {LOCK_FILE} is not a plain file", dir.display())));
    }
    let file = fs::OpenOptions::new().create(true).truncate(false).write(true).open(&path).map_err(|e| io(&path, e))?;
    match file.try_lock() {
        Ok(()) => Ok(LockedDir { _lock: file }),
        Err(fs::TryLockError::WouldBlock) => Err(CliError::BadInput(format!(
            "{flag} {}: another tessera run is writing into this directory",
            dir.display()
        ))),
        Err(fs::TryLockError::Error(e)) => Err(io(&path, e)),
    }
}

/// Refuses a run directory that holds a symbolic link anywhere inside it.
pub(super) fn refuse_links(dir: &Path) -> Result<(), CliError> {
    for entry in fs::read_dir(dir).map_err(|e| io(dir, e))? {
        let entry = entry.map_err(|e| io(dir, e))?;
        let kind = entry.file_type().map_err(|e| io(&entry.path(), e))?;
        if kind.is_symlink() {
            return Err(CliError::BadInput(format!(
                "--resume: {} is a symbolic link; a run directory holds none, so it is not resumed (nothing was \
                 written)",
                entry.path().display()
            )));
        }
        if kind.is_dir() {
            refuse_links(&entry.path())?;
        }
    }
    Ok(())
}

fn copy_run(from: &Path, to: &Path, top: bool) -> Result<(), CliError> {
    for entry in fs::read_dir(from).map_err(|e| io(from, e))? {
        let entry = entry.map_err(|e| io(from, e))?;
        let name = entry.file_name();
        if top && (name == "summary.json" || name == LOCK_FILE) {
            continue;
        }
        let target = to.join(&name);
        let kind = entry.file_type().map_err(|e| io(&entry.path(), e))?;
        if kind.is_dir() {
            fs::create_dir(&target).map_err(|e| io(&target, e))?;
            copy_run(&entry.path(), &target, false)?;
        } else if kind.is_file() {
            fs::copy(entry.path(), &target).map_err(|e| io(&target, e))?;
        }
    }
    Ok(())
}

/// Makes `out` the run's directory and locks it: it must be new or empty,
/// unless the run resumes in place (`resume` is `out`). A resume into a new
/// directory copies the old one (checked by [`refuse_links`]) without its
/// summary; a resume in place removes the summary. Nothing is overwritten.
pub(super) fn prepare(out: &Path, resume: Option<&Path>) -> Result<LockedDir, CliError> {
    let canonical = |p: &Path| fs::canonicalize(p).ok();
    let in_place = resume.is_some_and(|r| canonical(r).is_some_and(|r| Some(r) == canonical(out)));
    if out.exists() && !out.is_dir() {
        return Err(CliError::BadInput(format!("--out {}: exists and is not a directory", out.display())));
    }
    let not_empty = || {
        CliError::BadInput(format!(
            "--out {}: the directory exists and is not empty; choose a new one (nothing was overwritten)",
            out.display()
        ))
    };
    if out.exists() && !in_place && !holds_only_the_lock(out)? {
        return Err(not_empty());
    }
    // a run still writing the old directory would change it under the copy
    let from_lock = match resume {
        Some(from) if !in_place && from.join(LOCK_FILE).is_file() => Some(lock(from, "--resume")?),
        _ => None,
    };
    fs::create_dir_all(out).map_err(|e| io(out, e))?;
    let locked = lock(out, "--out")?;
    if in_place {
        let summary = out.join("summary.json");
        if summary.exists() {
            fs::remove_file(&summary).map_err(|e| io(&summary, e))?;
        }
        return Ok(locked);
    }
    // another run may have filled the directory between the look and the lock
    if !holds_only_the_lock(out)? {
        return Err(not_empty());
    }
    if let Some(from) = resume {
        copy_run(from, out, true)?;
    }
    drop(from_lock);
    Ok(locked)
}

/// Makes the run directory's subdirectories, refusing any that is a link.
pub(super) fn subdirectories(dir: &Path, names: &[&str]) -> Result<Vec<PathBuf>, CliError> {
    names
        .iter()
        .map(|name| {
            let sub = dir.join(name);
            fs::create_dir_all(&sub).map_err(|e| io(&sub, e))?;
            let meta = fs::symlink_metadata(&sub).map_err(|e| io(&sub, e))?;
            if !meta.is_dir() {
                return Err(CliError::BadInput(format!("{} is not a directory of its own", sub.display())));
            }
            Ok(sub)
        })
        .collect()
}
