//! Atomic file output: write to a temporary file beside the target, then rename, so an
//! interrupted or failing write never leaves a half-written file under the final name and
//! an existing file is replaced only on success. The temporary file is owned by a
//! [`TempFileGuard`], so it is removed on error *and* when a panic unwinds through the
//! write. Devices, FIFOs and sockets (`--json /dev/null`) are written in place, never
//! renamed over ([`OutputFile`]).
//!
//! Also home of the test-only fault injection [`inject_panic`] that the CLI and Python
//! panic-firewall tests use.

use std::io::Write;
use std::path::{Path, PathBuf};

use crate::error::PlanError;

/// The temporary name used while writing `path`: `.NAME.tmp-PID` in the same directory
/// (same file system, so the rename is atomic).
pub fn temp_path_for(path: &Path) -> PathBuf {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "output".into());
    let tmp = format!(".{name}.tmp-{}", std::process::id());
    match path.parent() {
        Some(dir) if !dir.as_os_str().is_empty() => dir.join(tmp),
        _ => PathBuf::from(tmp),
    }
}

/// The environment variable of the test-only fault injection, see [`inject_panic`].
pub const INJECT_PANIC_ENV: &str = "GRASP_RS_INJECT_PANIC";

/// Test-only fault injection: panics (deliberately) when the environment variable
/// [`INJECT_PANIC_ENV`] (`GRASP_RS_INJECT_PANIC`) equals `stage`; otherwise does nothing.
///
/// It exists so that tests can check the panic firewalls of the `grasp` CLI and the Python
/// module without a real bug. Stages: `start` (the CLI checks it before running a
/// subcommand, the Python bindings at the start of every guarded call) and `write` (every
/// atomic file write, after the temporary file is filled and before the rename). Never set
/// it outside tests.
pub fn inject_panic(stage: &str) {
    if std::env::var_os(INJECT_PANIC_ENV).is_some_and(|v| v == stage) {
        panic!("injected panic at stage `{stage}` ({INJECT_PANIC_ENV}={stage})");
    }
}

/// Owns a temporary file path: dropping the guard removes the file unless
/// [`TempFileGuard::persist`] renamed it to its final name first. Removal on drop also runs
/// while a panic unwinds, so no temporary file is left behind.
#[derive(Debug)]
pub struct TempFileGuard {
    path: Option<PathBuf>,
}

impl TempFileGuard {
    /// Guards `path` (the file need not exist yet).
    pub fn new(path: PathBuf) -> Self {
        Self { path: Some(path) }
    }

    /// The guarded temporary path.
    pub fn path(&self) -> &Path {
        self.path.as_deref().unwrap_or(Path::new(""))
    }

    /// Renames the temporary file to `target` and disarms the guard.
    pub fn persist(mut self, target: &Path) -> std::io::Result<()> {
        if let Some(tmp) = &self.path {
            std::fs::rename(tmp, target)?;
        }
        self.path = None;
        Ok(())
    }
}

impl Drop for TempFileGuard {
    fn drop(&mut self) {
        if let Some(tmp) = self.path.take() {
            let _ = std::fs::remove_file(tmp);
        }
    }
}

/// An output file being written: a guarded temporary file beside the target, renamed over
/// it by [`OutputFile::commit`] — or, when the target is a device, FIFO or socket
/// (`/dev/null`, `/dev/stdout`, a named pipe), the target itself, written in place: a
/// rename would replace the device node instead of writing to it. A symbolic link is kept
/// and the file it points to replaced.
#[derive(Debug)]
pub struct OutputFile {
    target: PathBuf,
    tmp: Option<TempFileGuard>,
}

impl OutputFile {
    /// Opens the file that the output for `path` is written to.
    pub fn create(path: &Path) -> std::io::Result<(Self, std::fs::File)> {
        let special = std::fs::metadata(path).is_ok_and(|m| !m.is_file() && !m.is_dir());
        if special {
            let file = std::fs::OpenOptions::new().write(true).open(path)?;
            let out = Self {
                target: path.to_path_buf(),
                tmp: None,
            };
            return Ok((out, file));
        }
        let is_link = std::fs::symlink_metadata(path).is_ok_and(|m| m.file_type().is_symlink());
        let target = if is_link {
            // A dangling link is replaced by the file.
            std::fs::canonicalize(path).unwrap_or_else(|_| path.to_path_buf())
        } else {
            path.to_path_buf()
        };
        let tmp = TempFileGuard::new(temp_path_for(&target));
        let file = std::fs::File::create(tmp.path())?;
        Ok((
            Self {
                target,
                tmp: Some(tmp),
            },
            file,
        ))
    }

    /// Finishes the output: syncs the temporary file and renames it over the target (for a
    /// special file: nothing more to do). Dropping an `OutputFile` without committing it
    /// removes the temporary file.
    pub fn commit(self, file: std::fs::File) -> std::io::Result<()> {
        if self.tmp.is_some() {
            file.sync_all()?;
        }
        drop(file);
        inject_panic("write");
        match self.tmp {
            Some(tmp) => tmp.persist(&self.target),
            None => Ok(()),
        }
    }
}

/// Writes `path` atomically with the bytes produced by `fill`.
///
/// `fill` writes into the temporary file; if it fails (or panics), the temporary file is
/// removed and `path` is untouched.
pub fn write_atomic_with<F>(path: &Path, fill: F) -> Result<(), PlanError>
where
    F: FnOnce(&mut std::fs::File) -> std::io::Result<()>,
{
    let err = |reason: String| PlanError::Write {
        path: path.display().to_string(),
        reason,
    };
    if path.is_dir() {
        return Err(err("is a directory".into()));
    }
    let result = (|| {
        let (out, mut file) = OutputFile::create(path)?;
        fill(&mut file)?;
        file.flush()?;
        // On error `out` is dropped, which removes the temporary file.
        out.commit(file)
    })();
    result.map_err(|e: std::io::Error| err(e.to_string()))
}

/// Writes `bytes` to `path` atomically.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), PlanError> {
    write_atomic_with(path, |f| f.write_all(bytes))
}

#[cfg(test)]
mod tests {
    use super::*;
    use grasp_testkit::ScratchDir;

    fn scratch(name: &str) -> ScratchDir {
        ScratchDir::new(&format!("io-{name}"))
    }

    #[test]
    fn failing_write_keeps_the_old_file_and_leaves_no_temp() {
        let dir = scratch("fail");
        let target = dir.join("out.json");
        std::fs::write(&target, b"old").unwrap();
        let r = write_atomic_with(&target, |f| {
            f.write_all(b"half")?;
            Err(std::io::Error::other("interrupted"))
        });
        assert!(matches!(r, Err(PlanError::Write { .. })));
        assert_eq!(std::fs::read(&target).unwrap(), b"old");
        assert!(!temp_path_for(&target).exists());
        write_atomic(&target, b"new").unwrap();
        assert_eq!(std::fs::read(&target).unwrap(), b"new");
    }

    #[test]
    fn failing_first_write_leaves_no_file() {
        let dir = scratch("first");
        let target = dir.join("out.mcap");
        let r = write_atomic_with(&target, |_| Err(std::io::Error::other("boom")));
        assert!(r.is_err());
        assert!(!target.exists());
        assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 0);
    }

    #[test]
    fn panicking_fill_leaves_no_temp_and_keeps_the_old_file() {
        let dir = scratch("panic");
        let target = dir.join("out.json");
        std::fs::write(&target, b"old").unwrap();
        let r = std::panic::catch_unwind(|| {
            write_atomic_with(&target, |f| {
                f.write_all(b"half")?;
                panic!("bug in the writer")
            })
        });
        assert!(r.is_err());
        assert_eq!(std::fs::read(&target).unwrap(), b"old");
        assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 1);
    }

    #[test]
    fn a_named_pipe_is_written_in_place_not_replaced() {
        use std::os::unix::fs::FileTypeExt;
        let dir = scratch("fifo");
        let fifo = dir.join("pipe");
        let made = std::process::Command::new("mkfifo")
            .arg(&fifo)
            .status()
            .unwrap();
        assert!(made.success());
        let reader = {
            let fifo = fifo.clone();
            std::thread::spawn(move || std::fs::read(fifo).unwrap())
        };
        write_atomic(&fifo, b"through the pipe").unwrap();
        // Checked before joining: had the FIFO been replaced, the reader would wait forever.
        let kind = std::fs::symlink_metadata(&fifo).unwrap().file_type();
        assert!(kind.is_fifo(), "the FIFO was replaced by a {kind:?}");
        assert_eq!(reader.join().unwrap(), b"through the pipe");
        assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 1);
    }

    #[test]
    fn a_symlink_is_kept_and_its_target_replaced() {
        let dir = scratch("link");
        let real = dir.join("real.json");
        let link = dir.join("link.json");
        std::fs::write(&real, b"old").unwrap();
        std::os::unix::fs::symlink(&real, &link).unwrap();
        write_atomic(&link, b"new").unwrap();
        assert!(
            std::fs::symlink_metadata(&link)
                .unwrap()
                .file_type()
                .is_symlink()
        );
        assert_eq!(std::fs::read(&real).unwrap(), b"new");
        assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 2);
    }

    #[test]
    fn temp_guard_persists_or_removes() {
        let dir = scratch("guard");
        let kept = TempFileGuard::new(dir.join("a.tmp"));
        std::fs::write(kept.path(), b"x").unwrap();
        kept.persist(&dir.join("a")).unwrap();
        assert!(dir.join("a").exists() && !dir.join("a.tmp").exists());
        let dropped = TempFileGuard::new(dir.join("b.tmp"));
        std::fs::write(dropped.path(), b"x").unwrap();
        drop(dropped);
        assert!(!dir.join("b.tmp").exists());
    }
}
