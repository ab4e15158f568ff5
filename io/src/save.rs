//! Saving without losing work: write a temporary file beside the target, flush it to disk,
//! then rename it over the target (atomic on POSIX and on NTFS), so that a crash or a kill
//! at any moment leaves either the old file or the new one, never a partial one.

use std::io::Write as _;
use std::path::{Path, PathBuf};

use crate::error::IoError;

/// The temporary file a save of `target` writes first (`.NAME.tmp-PID` in the same folder).
pub fn temp_path(target: &Path) -> PathBuf {
    let name = target.file_name().map_or_else(|| "save".into(), |n| n.to_string_lossy().into_owned());
    target.with_file_name(format!(".{name}.tmp-{}", std::process::id()))
}

/// Writes `bytes` to `target` atomically. Calls `progress` with the fraction written
/// (a test hook may sleep there). On error the target is untouched and the temporary file
/// is removed.
pub fn save_atomic(target: &Path, bytes: &[u8], progress: &mut dyn FnMut(f64)) -> Result<(), IoError> {
    let tmp = temp_path(target);
    let result = (|| -> Result<(), IoError> {
        let mut file = std::fs::File::create(&tmp)?;
        let chunk = 1 << 16;
        let total = bytes.len().max(1);
        for (i, part) in bytes.chunks(chunk).enumerate() {
            file.write_all(part)?;
            #[expect(clippy::cast_precision_loss, reason = "a progress fraction")]
            progress(((i + 1) * chunk).min(total) as f64 / total as f64);
        }
        file.sync_all()?;
        drop(file);
        std::fs::rename(&tmp, target)?;
        // Make the rename itself durable.
        if let Some(d) = target.parent().filter(|d| !d.as_os_str().is_empty()).and_then(|d| std::fs::File::open(d).ok())
        {
            let _ = d.sync_all();
        }
        Ok(())
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result
}

/// Removes temporary files that interrupted saves of files in `dir` left behind
/// (`.*.tmp-*`); returns how many.
pub fn remove_stale_temps(dir: &Path) -> usize {
    let Ok(entries) = std::fs::read_dir(dir) else { return 0 };
    let mut removed = 0;
    for entry in entries.flatten() {
        let name = entry.file_name().to_string_lossy().into_owned();
        if name.starts_with('.') && name.contains(".tmp-") && std::fs::remove_file(entry.path()).is_ok() {
            removed += 1;
        }
    }
    removed
}
