//! The one way the project replaces a file: write a temporary file in the same directory,
//! fsync it, rename it over the target, fsync the directory. A reader sees the old content
//! or the new, never part of either, and a crash at any point leaves one of the two on disk
//! (the directory fsync makes the rename itself durable). A failed write removes its
//! temporary file and leaves the target as it was.

use std::fs::File;
use std::io::{self, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

/// Replaces `path` with `bytes`, atomically and durably.
pub fn write(path: &Path, bytes: &[u8]) -> io::Result<()> {
    write_with(path, |tmp| {
        let mut f = File::create(tmp)?;
        f.write_all(bytes)
    })
}

/// Replaces `path` with what `fill` writes to the temporary path it is given (for writers
/// that want a path, such as image encoders). The temporary file keeps `path`'s extension,
/// so writers that choose a format by extension choose the right one.
pub fn write_with(path: &Path, fill: impl FnOnce(&Path) -> io::Result<()>) -> io::Result<()> {
    let replacement = Replacement::begin(path);
    fill(replacement.temporary())?;
    replacement.commit()
}

/// A replacement of a file being written over time (a streamed GIF, a bag): write the
/// temporary file, then [`commit`](Self::commit). Dropped uncommitted, it removes the
/// temporary file and the target stays as it was.
#[derive(Debug)]
pub struct Replacement {
    tmp: PathBuf,
    path: PathBuf,
    done: bool,
}

impl Replacement {
    /// Starts replacing `path` (nothing is created yet).
    pub fn begin(path: &Path) -> Self {
        Self {
            tmp: temporary_path(path),
            path: path.to_path_buf(),
            done: false,
        }
    }

    /// Where to write the new content.
    pub fn temporary(&self) -> &Path {
        &self.tmp
    }

    /// fsyncs the temporary file, renames it over the target and fsyncs the directory.
    pub fn commit(mut self) -> io::Result<()> {
        File::open(&self.tmp)?.sync_all()?;
        std::fs::rename(&self.tmp, &self.path)?;
        self.done = true;
        // The rename is durable once the directory entry is on disk. Some filesystems
        // cannot fsync a directory; the file is in place either way.
        if let Ok(d) = File::open(directory(&self.path)) {
            let _ = d.sync_all();
        }
        Ok(())
    }
}

impl Drop for Replacement {
    fn drop(&mut self) {
        if !self.done {
            let _ = std::fs::remove_file(&self.tmp);
        }
    }
}

/// The directory `path` is in (`.` for a bare file name).
fn directory(path: &Path) -> &Path {
    path.parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."))
}

/// `.NAME.tmp-PID-N.EXT` beside `path`: hidden, unique per process and call, same extension.
fn temporary_path(path: &Path) -> PathBuf {
    static COUNTER: AtomicU64 = AtomicU64::new(0);
    let n = COUNTER.fetch_add(1, Ordering::Relaxed);
    let stem = path
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "file".into());
    let ext = path
        .extension()
        .map(|e| format!(".{}", e.to_string_lossy()))
        .unwrap_or_default();
    directory(path).join(format!(".{stem}.tmp-{}-{n}{ext}", std::process::id()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn replaces_the_file_and_leaves_no_temporary_behind() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("state.json");
        write(&p, b"old").unwrap();
        write(&p, b"new").unwrap();
        assert_eq!(std::fs::read(&p).unwrap(), b"new");
        let names: Vec<_> = std::fs::read_dir(dir.path())
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        assert_eq!(names, vec![std::ffi::OsString::from("state.json")]);
    }

    #[test]
    fn a_failed_write_keeps_the_old_file_and_removes_its_temporary() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("model.safetensors");
        write(&p, b"old").unwrap();
        let e = write_with(&p, |tmp| {
            assert!(tmp.to_string_lossy().ends_with(".safetensors"), "{tmp:?}");
            std::fs::write(tmp, b"half")?;
            Err(io::Error::other("disk full"))
        })
        .unwrap_err();
        assert_eq!(e.to_string(), "disk full");
        assert_eq!(std::fs::read(&p).unwrap(), b"old");
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
    }

    #[test]
    fn a_missing_directory_is_an_error_not_a_panic() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("no/such/dir/file.json");
        assert!(write(&p, b"x").is_err());
        assert!(!p.exists());
    }
}
