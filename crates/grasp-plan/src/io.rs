//! Atomic file output: write to a temporary file beside the target, then rename, so an
//! interrupted or failing write never leaves a half-written file under the final name and
//! an existing file is replaced only on success.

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

/// Writes `path` atomically with the bytes produced by `fill`.
///
/// `fill` writes into the temporary file; if it fails, the temporary file is removed and
/// `path` is untouched.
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
    let tmp = temp_path_for(path);
    let result = (|| {
        let mut file = std::fs::File::create(&tmp)?;
        fill(&mut file)?;
        file.flush()?;
        file.sync_all()?;
        drop(file);
        std::fs::rename(&tmp, path)
    })();
    if let Err(e) = result {
        let _ = std::fs::remove_file(&tmp);
        return Err(err(e.to_string()));
    }
    Ok(())
}

/// Writes `bytes` to `path` atomically.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), PlanError> {
    write_atomic_with(path, |f| f.write_all(bytes))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scratch(name: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("grasp-io-{}-{name}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        dir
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
        std::fs::remove_dir_all(dir).unwrap();
    }

    #[test]
    fn failing_first_write_leaves_no_file() {
        let dir = scratch("first");
        let target = dir.join("out.mcap");
        let r = write_atomic_with(&target, |_| Err(std::io::Error::other("boom")));
        assert!(r.is_err());
        assert!(!target.exists());
        assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 0);
        std::fs::remove_dir_all(dir).unwrap();
    }
}
