//! Outputs are written under a temporary name beside the target and renamed into place when
//! complete, so a failed or interrupted command never leaves a half-written file under the
//! final name and never truncates an existing output.
//!
//! What is not a plain file is never replaced: a symbolic link keeps its place and the file
//! it points to is replaced (the temporary file beside that file); a character or block
//! device, a FIFO or a socket (`/dev/null`, `/dev/stdout`, a named pipe) is written in place,
//! and its write errors (`/dev/full`) are errors; a folder where a file is wanted is refused,
//! by [`check_target`], before any work.

use std::fs::{File, OpenOptions};
use std::io::{BufWriter, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

use crate::error::HarnessError;

/// A file being written; [`PendingFile::commit`] moves it into place.
#[derive(Debug)]
pub struct PendingFile {
    /// The path the user named (for messages).
    target: PathBuf,
    /// Where the bytes go.
    dest: Dest,
    committed: bool,
}

/// Where a [`PendingFile`]'s bytes go.
#[derive(Debug)]
enum Dest {
    /// A temporary file renamed onto `file` (the target, or the file a link points to).
    Temp {
        /// The temporary file.
        temp: PathBuf,
        /// The regular file it becomes.
        file: PathBuf,
    },
    /// The target itself, opened for writing: a device, a FIFO or a socket.
    InPlace,
}

/// What an output path is.
#[derive(Debug, Clone, PartialEq, Eq)]
pub(crate) enum Target {
    /// A regular file (or none yet) at this path: the target, or the end of its links.
    File(PathBuf),
    /// Not a plain file (device, FIFO, socket, or a `/proc` or `/dev/fd` descriptor link):
    /// written in place.
    InPlace,
}

/// The writer of an output: a buffered file, or for a target written in place a stream that
/// does not seek (a FIFO cannot), so that the MCAP writer buffers its chunks instead.
pub enum OutputWriter {
    /// A plain file.
    File(BufWriter<File>),
    /// A device, FIFO or socket.
    Stream(mcap::write::NoSeek<BufWriter<File>>),
}

impl std::fmt::Debug for OutputWriter {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            OutputWriter::File(_) => "OutputWriter::File",
            OutputWriter::Stream(_) => "OutputWriter::Stream",
        })
    }
}

impl OutputWriter {
    /// Whether the writer can seek (the MCAP writer's `disable_seeking` is its negation).
    pub fn seekable(&self) -> bool {
        matches!(self, OutputWriter::File(_))
    }

    /// Flushes and returns the file.
    fn into_file(self) -> std::io::Result<File> {
        match self {
            OutputWriter::File(w) => w.into_inner().map_err(|e| e.into_error()),
            OutputWriter::Stream(w) => w.into_inner().into_inner().map_err(|e| e.into_error()),
        }
    }
}

impl Write for OutputWriter {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        match self {
            OutputWriter::File(w) => w.write(buf),
            OutputWriter::Stream(w) => w.write(buf),
        }
    }

    fn write_all(&mut self, buf: &[u8]) -> std::io::Result<()> {
        match self {
            OutputWriter::File(w) => w.write_all(buf),
            OutputWriter::Stream(w) => w.write_all(buf),
        }
    }

    fn flush(&mut self) -> std::io::Result<()> {
        match self {
            OutputWriter::File(w) => w.flush(),
            OutputWriter::Stream(w) => w.flush(),
        }
    }
}

impl Seek for OutputWriter {
    fn seek(&mut self, pos: SeekFrom) -> std::io::Result<u64> {
        match self {
            OutputWriter::File(w) => w.seek(pos),
            OutputWriter::Stream(w) => w.seek(pos),
        }
    }
}

/// Temporary files created by this process so far (part of their names).
static CREATED: AtomicU64 = AtomicU64::new(0);

/// Longest file name most file systems take, bytes.
const NAME_MAX: usize = 255;

/// The part of a temporary name taken from the file's name: the name cut to 200 bytes, so
/// that `.<name>.<pid>.<n>.partial` stays within [`NAME_MAX`] for any valid name.
fn file_name(target: &Path) -> String {
    let name = target
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "output".into());
    let mut cut = name.len().min(200);
    while !name.is_char_boundary(cut) {
        cut -= 1;
    }
    name[..cut].to_string()
}

/// Links followed before a path is called a loop (Linux's own bound).
const MAX_LINKS: usize = 40;

/// What `path` is as an output, following symbolic links one by one: a folder, or a path
/// whose parent is not a folder, is an error naming the user's path; a link into `/proc` or
/// `/dev/fd` (`/dev/stdout`) is a descriptor, written in place.
pub(crate) fn resolve_target(path: &Path) -> Result<Target, HarnessError> {
    let fail = |why: String| HarnessError::io(path, why);
    let mut p = path.to_path_buf();
    for _ in 0..MAX_LINKS {
        if p.starts_with("/proc") || p.starts_with("/dev/fd") {
            return Ok(Target::InPlace);
        }
        match std::fs::symlink_metadata(&p) {
            Err(e)
                if matches!(
                    e.kind(),
                    std::io::ErrorKind::NotFound | std::io::ErrorKind::NotADirectory
                ) =>
            {
                check_parent(path, &p)?;
                return Ok(Target::File(p));
            }
            Err(e) => return Err(fail(e.to_string())),
            Ok(m) if m.file_type().is_symlink() => {
                let to = std::fs::read_link(&p).map_err(|e| fail(e.to_string()))?;
                p = match p.parent() {
                    Some(dir) if to.is_relative() => dir.join(to),
                    _ => to,
                };
            }
            Ok(m) if m.is_dir() => {
                return Err(fail(if p == path {
                    "is a folder: name a file".to_string()
                } else {
                    format!("links to the folder {}: name a file", p.display())
                }));
            }
            Ok(m) if m.is_file() => return Ok(Target::File(p)),
            Ok(_) => return Ok(Target::InPlace),
        }
    }
    Err(fail(format!(
        "more than {MAX_LINKS} symbolic links (a loop?)"
    )))
}

/// The folder `file` would be written in must be one, or be creatable: its first existing
/// ancestor a folder. The name must fit a file system's 255 bytes.
fn check_parent(user: &Path, file: &Path) -> Result<(), HarnessError> {
    if let Some(name) = file.file_name() {
        if name.len() > NAME_MAX {
            return Err(HarnessError::io(
                user,
                format!(
                    "the file name is {} bytes long; file systems take at most {NAME_MAX}",
                    name.len()
                ),
            ));
        }
    }
    let mut dir = file.parent();
    while let Some(d) = dir.filter(|d| !d.as_os_str().is_empty()) {
        match std::fs::metadata(d) {
            Ok(m) if m.is_dir() => return Ok(()),
            Ok(_) => {
                return Err(HarnessError::io(
                    user,
                    format!("{} is a file, not a folder", d.display()),
                ));
            }
            Err(e)
                if matches!(
                    e.kind(),
                    std::io::ErrorKind::NotFound | std::io::ErrorKind::NotADirectory
                ) =>
            {
                dir = d.parent()
            }
            Err(e) => return Err(HarnessError::io(user, format!("{}: {e}", d.display()))),
        }
    }
    Ok(())
}

/// Checks before any work that `path` can take a file: not a folder, in a folder that is one
/// or can be made (links followed, a `/proc` or `/dev/fd` descriptor written in place).
pub fn check_target(path: &Path) -> Result<(), HarnessError> {
    resolve_target(path).map(|_| ())
}

/// Checks before any work that `dir` is a folder or can be made one: not a file, nor under
/// one.
pub fn check_folder(dir: &Path) -> Result<(), HarnessError> {
    match std::fs::metadata(dir) {
        Ok(m) if m.is_dir() => Ok(()),
        Ok(_) => Err(HarnessError::io(
            dir,
            "is a file, not a folder: name a folder",
        )),
        Err(e)
            if matches!(
                e.kind(),
                std::io::ErrorKind::NotFound | std::io::ErrorKind::NotADirectory
            ) =>
        {
            check_parent(dir, dir)
        }
        Err(e) => Err(HarnessError::io(dir, e)),
    }
}

/// Temporary files of `target` that other writers left beside it: `.<name>.<pid>.<n>.partial`
/// of a run still going on, or of one that was killed before it could finish (SIGKILL, power
/// loss). The caller says so; `docs/logging.md` tells how to recover an MCAP from one.
pub(crate) fn leftovers(target: &Path) -> Vec<PathBuf> {
    let target = match resolve_target(target) {
        Ok(Target::File(f)) => f,
        _ => return Vec::new(),
    };
    let dir = match target.parent().filter(|d| !d.as_os_str().is_empty()) {
        Some(d) => d.to_path_buf(),
        None => PathBuf::from("."),
    };
    let prefix = format!(".{}.", file_name(&target));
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
    /// Opens `target` for writing. A regular file (or a new one, or the file a symbolic link
    /// points to) is written as `.<name>.<pid>.<n>.partial` beside it (the folder made if
    /// missing), created exclusively: two writers, in one process or in two, never share a
    /// temporary file, so the last one to finish wins with a complete file and none is ever
    /// mixed. A device, FIFO or socket is opened and written in place.
    pub fn create(target: &Path) -> Result<(PendingFile, OutputWriter), HarnessError> {
        let file = match resolve_target(target)? {
            Target::InPlace => {
                let f = OpenOptions::new()
                    .write(true)
                    .open(target)
                    .map_err(|e| HarnessError::io(target, e))?;
                let w = OutputWriter::Stream(mcap::write::NoSeek::new(BufWriter::new(f)));
                let pending = PendingFile {
                    target: target.to_path_buf(),
                    dest: Dest::InPlace,
                    committed: false,
                };
                return Ok((pending, w));
            }
            Target::File(f) => f,
        };
        if let Some(dir) = file.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir).map_err(|e| {
                HarnessError::io(
                    target,
                    format!("cannot make the folder {}: {e}", dir.display()),
                )
            })?;
        }
        let name = file_name(&file);
        let n = CREATED.fetch_add(1, Ordering::Relaxed);
        let temp = file.with_file_name(format!(".{name}.{}.{n}.partial", std::process::id()));
        let f = OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(&temp)
            .map_err(|e| {
                HarnessError::io(
                    target,
                    format!(
                        "cannot create a file in {}: {e}",
                        folder_of(&temp).display()
                    ),
                )
            })?;
        Ok((
            PendingFile {
                target: target.to_path_buf(),
                dest: Dest::Temp { temp, file },
                committed: false,
            },
            OutputWriter::File(BufWriter::new(f)),
        ))
    }

    /// Final path, as the user named it.
    pub fn target(&self) -> &Path {
        &self.target
    }

    /// Finishes a file the caller wrote through `w`: flushes it, and for a file (not a
    /// device) syncs it when `sync`, then moves it into place ([`PendingFile::commit`] or,
    /// unsynced, [`PendingFile::commit_unsynced`]).
    pub fn finish(self, w: OutputWriter, sync: bool) -> Result<(), HarnessError> {
        let f = w
            .into_file()
            .map_err(|e| HarnessError::io(&self.target, e))?;
        match self.dest {
            Dest::InPlace => {
                let mut s = self;
                s.committed = true;
                Ok(())
            }
            Dest::Temp { .. } if sync => {
                f.sync_all()
                    .map_err(|e| HarnessError::io(&self.target, e))?;
                drop(f);
                self.commit()
            }
            Dest::Temp { .. } => {
                drop(f);
                self.commit_unsynced()
            }
        }
    }

    /// Renames the temporary file over the target (after the caller synced and closed it):
    /// the target is at every instant the old file or the new one. A target written in place
    /// has nothing to move.
    pub fn commit(mut self) -> Result<(), HarnessError> {
        if let Dest::Temp { temp, file } = &self.dest {
            std::fs::rename(temp, file).map_err(|e| HarnessError::io(&self.target, e))?;
        }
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
        let (temp, file) = match &self.dest {
            Dest::InPlace => {
                self.committed = true;
                return Ok(());
            }
            Dest::Temp { temp, file } => (temp.clone(), file.clone()),
        };
        let n = CREATED.fetch_add(1, Ordering::Relaxed);
        let aside = file.with_file_name(format!(
            ".{}.{}.{n}.replaced",
            file_name(&file),
            std::process::id()
        ));
        // A folder under the name is refused, as renaming over it would be.
        if std::fs::symlink_metadata(&file).is_ok_and(|m| m.is_dir()) {
            let e = std::io::Error::new(std::io::ErrorKind::IsADirectory, "a folder is there");
            return Err(HarnessError::io(&self.target, e));
        }
        let moved = match std::fs::rename(&file, &aside) {
            Ok(()) => true,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => false,
            Err(e) => return Err(HarnessError::io(&self.target, e)),
        };
        if let Err(e) = std::fs::rename(&temp, &file) {
            if moved {
                // Best effort: the old file back under its name (it is still complete).
                let _ = std::fs::rename(&aside, &file);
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

/// The folder a path is in (`.` for a bare name).
fn folder_of(p: &Path) -> PathBuf {
    match p.parent().filter(|d| !d.as_os_str().is_empty()) {
        Some(d) => d.to_path_buf(),
        None => PathBuf::from("."),
    }
}

impl Drop for PendingFile {
    fn drop(&mut self) {
        if let (false, Dest::Temp { temp, .. }) = (self.committed, &self.dest) {
            // Best effort: a leftover temporary file is harmless but untidy.
            let _ = std::fs::remove_file(temp);
        }
    }
}

/// Writes `bytes` to `target` atomically (temporary name, synced, then rename), or in place
/// on a device, FIFO or socket.
pub fn write_atomic(target: &Path, bytes: &[u8]) -> Result<(), HarnessError> {
    let (pending, mut w) = PendingFile::create(target)?;
    w.write_all(bytes)
        .map_err(|e| HarnessError::io(target, e))?;
    pending.finish(w, true)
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
        drop(w.into_file().unwrap());
        pending
    }

    fn temp_of(p: &PendingFile) -> PathBuf {
        match &p.dest {
            Dest::Temp { temp, .. } => temp.clone(),
            Dest::InPlace => panic!("not a temporary file"),
        }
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
        std::fs::remove_file(temp_of(&pending)).unwrap();
        let e = pending.commit_unsynced().unwrap_err();
        assert!(e.to_string().contains("run.mcap"), "{e}");
        assert_eq!(std::fs::read(&target).unwrap(), b"first");
        assert_eq!(names(&dir), ["run.mcap"]);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn an_output_onto_a_folder_is_refused_before_a_byte_is_written() {
        let dir = fresh_dir("onto-folder");
        let target = dir.join("run.mcap");
        std::fs::create_dir_all(target.join("inside")).unwrap();
        let e = PendingFile::create(&target).unwrap_err();
        assert!(e.to_string().contains("run.mcap: is a folder"), "{e}");
        assert_eq!(e.exit_code(), 3);
        assert!(target.join("inside").is_dir());
        assert_eq!(names(&dir), ["run.mcap"]);
        // A folder that appears after the check is still not replaced by the commit.
        std::fs::remove_dir_all(&target).unwrap();
        let pending = write_pending(&target, b"log");
        std::fs::create_dir_all(target.join("inside")).unwrap();
        let e = pending.commit_unsynced().unwrap_err();
        assert!(e.to_string().contains("run.mcap"), "{e}");
        assert!(target.join("inside").is_dir());
        assert_eq!(names(&dir), ["run.mcap"]);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    /// A symbolic link keeps its place and the file it points to is replaced; the temporary
    /// file sits beside that file. A name of 250 bytes still gets a temporary name that fits.
    #[test]
    fn a_link_is_kept_and_its_file_replaced_and_long_names_fit() {
        let dir = fresh_dir("link");
        std::fs::create_dir_all(dir.join("real")).unwrap();
        std::fs::write(dir.join("real/log.mcap"), b"old").unwrap();
        std::os::unix::fs::symlink("real/log.mcap", dir.join("link.mcap")).unwrap();
        write_atomic(&dir.join("link.mcap"), b"new").unwrap();
        let meta = std::fs::symlink_metadata(dir.join("link.mcap")).unwrap();
        assert!(meta.file_type().is_symlink());
        assert_eq!(std::fs::read(dir.join("real/log.mcap")).unwrap(), b"new");
        assert_eq!(names(&dir.join("real")), ["log.mcap"]);
        let long = dir.join(format!("{}.json", "a".repeat(245)));
        write_atomic(&long, b"{}").unwrap();
        assert_eq!(std::fs::read(&long).unwrap(), b"{}");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
