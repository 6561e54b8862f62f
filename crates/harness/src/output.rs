//! Outputs are written under a temporary name beside the target and renamed into place when
//! complete, so a failed or interrupted command never leaves a half-written file under the
//! final name and never truncates an existing output.

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use crate::error::HarnessError;

/// A file being written; [`PendingFile::commit`] moves it into place.
#[derive(Debug)]
pub struct PendingFile {
    target: PathBuf,
    temp: PathBuf,
    committed: bool,
}

impl PendingFile {
    /// Creates `.<name>.partial` beside `target` (and the target's folder if missing).
    pub fn create(target: &Path) -> Result<(PendingFile, BufWriter<File>), HarnessError> {
        if let Some(dir) = target.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir).map_err(|e| HarnessError::io(dir, e))?;
        }
        let name = target
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_else(|| "output".into());
        let temp = target.with_file_name(format!(".{name}.partial"));
        let f = File::create(&temp).map_err(|e| HarnessError::io(&temp, e))?;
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

    /// Renames the temporary file to the target (after the caller flushed and closed it).
    pub fn commit(mut self) -> Result<(), HarnessError> {
        std::fs::rename(&self.temp, &self.target).map_err(|e| HarnessError::io(&self.target, e))?;
        self.committed = true;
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
