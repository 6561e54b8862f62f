//! Outputs are written under a temporary name beside the target and renamed into place when
//! complete, so a failed or interrupted command never leaves a half-written file under the
//! final name and never truncates an existing output.

use std::fs::{File, OpenOptions};
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

use crate::error::HarnessError;

/// A file being written; [`PendingFile::commit`] moves it into place.
#[derive(Debug)]
pub struct PendingFile {
    target: PathBuf,
    temp: PathBuf,
    committed: bool,
}

/// Temporary files created by this process so far (part of their names).
static CREATED: AtomicU64 = AtomicU64::new(0);

/// The name of `target`'s file (or `output`).
fn file_name(target: &Path) -> String {
    target
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "output".into())
}

/// Temporary files of `target` that other writers left beside it: `.<name>.<pid>.<n>.partial`
/// of a run still going on, or of one that was killed before it could finish (SIGKILL, power
/// loss). The caller says so; `docs/logging.md` tells how to recover an MCAP from one.
pub(crate) fn leftovers(target: &Path) -> Vec<PathBuf> {
    let dir = match target.parent().filter(|d| !d.as_os_str().is_empty()) {
        Some(d) => d.to_path_buf(),
        None => PathBuf::from("."),
    };
    let prefix = format!(".{}.", file_name(target));
    let mut found: Vec<PathBuf> = std::fs::read_dir(&dir)
        .into_iter()
        .flatten()
        .flatten()
        .map(|e| e.path())
        .filter(|p| {
            p.file_name()
                .map(|n| n.to_string_lossy())
                .is_some_and(|n| n.starts_with(&prefix) && n.ends_with(".partial"))
        })
        .collect();
    found.sort();
    found
}

impl PendingFile {
    /// Creates `.<name>.<pid>.<n>.partial` beside `target` (and the target's folder if
    /// missing), exclusively: two writers, in one process or in two, never share a temporary
    /// file, so the last one to finish wins with a complete file and none is ever mixed.
    pub fn create(target: &Path) -> Result<(PendingFile, BufWriter<File>), HarnessError> {
        if let Some(dir) = target.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir).map_err(|e| HarnessError::io(dir, e))?;
        }
        let name = file_name(target);
        let n = CREATED.fetch_add(1, Ordering::Relaxed);
        let temp = target.with_file_name(format!(".{name}.{}.{n}.partial", std::process::id()));
        let f = OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(&temp)
            .map_err(|e| HarnessError::io(&temp, e))?;
        Ok((
            PendingFile {
                target: target.to_path_buf(),
                temp,
                committed: false,
            },
            BufWriter::new(f),
        ))
    }

    /// Final path.
    pub fn target(&self) -> &Path {
        &self.target
    }

    /// Renames the temporary file over the target (after the caller synced and closed it):
    /// the target is at every instant the old file or the new one.
    pub fn commit(mut self) -> Result<(), HarnessError> {
        std::fs::rename(&self.temp, &self.target).map_err(|e| HarnessError::io(&self.target, e))?;
        self.committed = true;
        Ok(())
    }

    /// Moves a file the caller did not sync into place (the MCAP log: tens of MB that a rerun
    /// reproduces byte for byte) without renaming it over an existing file: an existing target
    /// is first renamed aside (`.<name>.<pid>.<n>.replaced`), the file renamed to the free name,
    /// and the old one then removed; if the second rename fails, the old file is renamed back.
    ///
    /// Renaming over an existing file makes ext4 (its `auto_da_alloc` heuristic for
    /// replace-by-rename) write the new file's data out before `rename` returns, and the next
    /// `fsync` on the volume waits for that write too: for the default walk's 16 MB log,
    /// measured with `strace -T` on this machine, 23 ms in `rename` and 16 ms in the summary's
    /// `fsync` of a rerun over existing outputs, against 0.05 and 0.8 ms when there was no file
    /// before. Without it the kernel writes the log back in its own time, as it always did
    /// for a new path: a log's durability no longer depends on whether a file was there.
    /// The name is missing for the microseconds between the two renames; a process killed
    /// in them leaves the old file under its `.replaced` name. Two runs finishing at once
    /// still leave one complete file, the last one's.
    pub fn commit_unsynced(mut self) -> Result<(), HarnessError> {
        let n = CREATED.fetch_add(1, Ordering::Relaxed);
        let aside = self.target.with_file_name(format!(
            ".{}.{}.{n}.replaced",
            file_name(&self.target),
            std::process::id()
        ));
        // A folder under the name is refused, as renaming over it would be.
        if std::fs::symlink_metadata(&self.target).is_ok_and(|m| m.is_dir()) {
            let e = std::io::Error::new(std::io::ErrorKind::IsADirectory, "a folder is there");
            return Err(HarnessError::io(&self.target, e));
        }
        let moved = match std::fs::rename(&self.target, &aside) {
            Ok(()) => true,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => false,
            Err(e) => return Err(HarnessError::io(&self.target, e)),
        };
        if let Err(e) = std::fs::rename(&self.temp, &self.target) {
            if moved {
                // Best effort: the old file back under its name (it is still complete).
                let _ = std::fs::rename(&aside, &self.target);
            }
            return Err(HarnessError::io(&self.target, e));
        }
        self.committed = true;
        if moved {
            std::fs::remove_file(&aside).map_err(|e| HarnessError::io(&aside, e))?;
        }
        Ok(())
    }
}

impl Drop for PendingFile {
    fn drop(&mut self) {
        if !self.committed {
            // Best effort: a leftover temporary file is harmless but untidy.
            let _ = std::fs::remove_file(&self.temp);
        }
    }
}

/// Writes `bytes` to `target` atomically (temporary name, then rename).
pub fn write_atomic(target: &Path, bytes: &[u8]) -> Result<(), HarnessError> {
    let (pending, mut w) = PendingFile::create(target)?;
    w.write_all(bytes)
        .map_err(|e| HarnessError::io(target, e))?;
    let f = w
        .into_inner()
        .map_err(|e| HarnessError::io(target, e.error()))?;
    f.sync_all().map_err(|e| HarnessError::io(target, e))?;
    drop(f);
    pending.commit()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn fresh_dir(name: &str) -> PathBuf {
        let dir =
            std::env::temp_dir().join(format!("gaitlab-output-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        dir
    }

    fn write_pending(target: &Path, bytes: &[u8]) -> PendingFile {
        let (pending, mut w) = PendingFile::create(target).unwrap();
        w.write_all(bytes).unwrap();
        drop(w.into_inner().unwrap());
        pending
    }

    fn names(dir: &Path) -> Vec<String> {
        let mut v: Vec<String> = std::fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        v.sort();
        v
    }

    #[test]
    fn an_unsynced_commit_replaces_an_existing_file_or_takes_a_free_name() {
        let dir = fresh_dir("unsynced");
        let target = dir.join("run.mcap");
        write_pending(&target, b"first").commit_unsynced().unwrap();
        assert_eq!(std::fs::read(&target).unwrap(), b"first");
        let pending = write_pending(&target, b"second, longer");
        // Until the commit the old file stays under the name.
        assert_eq!(std::fs::read(&target).unwrap(), b"first");
        pending.commit_unsynced().unwrap();
        assert_eq!(std::fs::read(&target).unwrap(), b"second, longer");
        assert_eq!(names(&dir), ["run.mcap"]);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    /// A commit whose rename fails (here: its temporary file is gone) leaves the old file.
    #[test]
    fn a_failed_unsynced_commit_keeps_the_old_file() {
        let dir = fresh_dir("failed");
        let target = dir.join("run.mcap");
        write_pending(&target, b"first").commit_unsynced().unwrap();
        let pending = write_pending(&target, b"second");
        std::fs::remove_file(&pending.temp).unwrap();
        let e = pending.commit_unsynced().unwrap_err();
        assert!(e.to_string().contains("run.mcap"), "{e}");
        assert_eq!(std::fs::read(&target).unwrap(), b"first");
        assert_eq!(names(&dir), ["run.mcap"]);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn an_unsynced_commit_onto_a_folder_fails_and_leaves_it() {
        let dir = fresh_dir("onto-folder");
        let target = dir.join("run.mcap");
        std::fs::create_dir_all(target.join("inside")).unwrap();
        let e = write_pending(&target, b"log")
            .commit_unsynced()
            .unwrap_err();
        assert!(e.to_string().contains("run.mcap"), "{e}");
        assert!(target.join("inside").is_dir());
        // The temporary file is removed when the failed commit drops it.
        assert_eq!(names(&dir), ["run.mcap"]);
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
