//! Atomic file output: a result file either appears complete or not at all.
//!
//! [`write_atomic`] writes to a temporary file in the target's directory, flushes it to disk
//! (`fsync`) and renames it into place; on any error the temporary file is removed and the
//! target is left as it was. A full disk therefore never leaves a truncated file that looks
//! like a result. Every writer of the workspace (`ucm simulate --out`, `ucm identify`, the
//! simulation output of ucm-robots) goes through it; the plots of ucm-plot, which plotters
//! writes itself, follow the same rule (drawn into a temporary file beside the target, then
//! renamed).

use std::io::Write;
use std::path::{Path, PathBuf};

/// The temporary file's name beside `path`: `.<name>.tmp-<pid>-<n>`, or, with `keep_ext`,
/// `.<file stem>.tmp-<pid>-<n>.<ext>` (for writers that choose the format by extension).
fn temp_path(path: &Path, keep_ext: bool) -> PathBuf {
    use std::sync::atomic::{AtomicU64, Ordering};
    static COUNTER: AtomicU64 = AtomicU64::new(0);
    let n = COUNTER.fetch_add(1, Ordering::Relaxed);
    let lossy = |s: Option<&std::ffi::OsStr>| s.map(|s| s.to_string_lossy().into_owned());
    let pid = std::process::id();
    let tmp = if keep_ext {
        let stem = lossy(path.file_stem()).unwrap_or_else(|| "out".to_owned());
        let ext = lossy(path.extension()).unwrap_or_default();
        format!(".{stem}.tmp-{pid}-{n}.{ext}")
    } else {
        let name = lossy(path.file_name()).unwrap_or_else(|| "out".to_owned());
        format!(".{name}.tmp-{pid}-{n}")
    };
    match path.parent() {
        Some(dir) if !dir.as_os_str().is_empty() => dir.join(tmp),
        _ => PathBuf::from(tmp),
    }
}

/// Writes `path` atomically through a writer that opens files itself (an image library):
/// `write` is given a temporary path beside `path` with the same extension, and must create
/// the complete file there; it is then `fsync`ed and renamed over `path`. On error the
/// temporary file is removed and `path` is untouched.
pub fn write_atomic_via_path<E: From<std::io::Error>>(
    path: &Path,
    write: impl FnOnce(&Path) -> Result<(), E>,
) -> Result<(), E> {
    let tmp = temp_path(path, true);
    let result = write(&tmp).and_then(|()| {
        std::fs::File::open(&tmp)?.sync_all()?;
        Ok(std::fs::rename(&tmp, path)?)
    });
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result
}

/// Writes `path` atomically with what `fill` writes into the (buffered) file.
///
/// The temporary file is created beside `path` (same file system, so the rename is atomic),
/// `fill` writes into it, then it is flushed, `fsync`ed and renamed over `path`. On error the
/// temporary file is removed and `path` is untouched.
pub fn write_atomic_with(
    path: &Path,
    fill: impl FnOnce(&mut dyn Write) -> std::io::Result<()>,
) -> std::io::Result<()> {
    let tmp = temp_path(path, false);
    let result = (|| {
        let file = std::fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(&tmp)?;
        let mut w = std::io::BufWriter::new(file);
        fill(&mut w)?;
        let file = w.into_inner().map_err(|e| e.into_error())?;
        file.sync_all()?;
        drop(file);
        std::fs::rename(&tmp, path)
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result
}

/// Writes `bytes` to `path` atomically (see [`write_atomic_with`]).
pub fn write_atomic(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    write_atomic_with(path, |w| w.write_all(bytes))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn writes_and_replaces_and_leaves_nothing_on_error() {
        let dir = std::env::temp_dir().join(format!("ucm-atomic-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join("a.txt");
        write_atomic(&p, b"one").unwrap();
        write_atomic(&p, b"two").unwrap();
        assert_eq!(std::fs::read(&p).unwrap(), b"two");
        let err = write_atomic_with(&p, |w| {
            w.write_all(b"partial")?;
            Err(std::io::Error::other("disk full"))
        });
        assert!(err.is_err());
        assert_eq!(std::fs::read(&p).unwrap(), b"two");
        let names: Vec<_> = std::fs::read_dir(&dir)
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        assert_eq!(names.len(), 1, "temporary file left behind: {names:?}");
        // A directory that does not exist: an error, nothing created.
        assert!(write_atomic(&dir.join("missing/b.txt"), b"x").is_err());
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
