//! A temporary directory that cleans up after itself.

use std::ops::Deref;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};

/// A fresh, empty directory under the system's temporary directory, removed with its
/// contents when dropped — also when the test panics, since unwinding drops it.
///
/// The name holds a tag, the process id and a per-process counter, so tests running in
/// parallel (threads of one test binary, or several binaries) never share one. It derefs
/// to [`Path`]: `dir.join("a.json")`, `dir.display()` and `&dir` as a `&Path` argument
/// work.
#[derive(Debug)]
pub struct ScratchDir {
    path: PathBuf,
}

impl ScratchDir {
    /// Creates `<tmp>/grasp-rs-<tag>-<pid>-<n>` (a leftover of that name is emptied first).
    pub fn new(tag: &str) -> Self {
        static COUNTER: AtomicUsize = AtomicUsize::new(0);
        let n = COUNTER.fetch_add(1, Ordering::Relaxed);
        let path = std::env::temp_dir().join(format!("grasp-rs-{tag}-{}-{n}", std::process::id()));
        let _ = std::fs::remove_dir_all(&path);
        std::fs::create_dir_all(&path)
            .unwrap_or_else(|e| panic!("creating {}: {e}", path.display()));
        Self { path }
    }

    /// The directory.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// `name` inside the directory, as a `String` (for command-line arguments).
    pub fn arg(&self, name: impl AsRef<Path>) -> String {
        self.path.join(name).display().to_string()
    }

    /// The names of the directory's entries, sorted.
    pub fn entries(&self) -> Vec<String> {
        let mut names: Vec<String> = std::fs::read_dir(&self.path)
            .unwrap_or_else(|e| panic!("listing {}: {e}", self.path.display()))
            .map(|e| {
                e.expect("a directory entry")
                    .file_name()
                    .to_string_lossy()
                    .into_owned()
            })
            .collect();
        names.sort();
        names
    }
}

impl Deref for ScratchDir {
    type Target = Path;

    fn deref(&self) -> &Path {
        &self.path
    }
}

impl AsRef<Path> for ScratchDir {
    fn as_ref(&self) -> &Path {
        &self.path
    }
}

impl Drop for ScratchDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.path);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn is_created_empty_unique_and_removed_on_drop() {
        let a = ScratchDir::new("kit");
        let b = ScratchDir::new("kit");
        assert_ne!(a.path(), b.path());
        assert!(a.is_dir() && a.entries().is_empty());
        std::fs::create_dir_all(a.join("sub")).unwrap();
        std::fs::write(a.join("sub/file.txt"), "x").unwrap();
        std::fs::write(a.join("top.txt"), "y").unwrap();
        assert_eq!(a.entries(), ["sub", "top.txt"]);
        assert_eq!(a.arg("top.txt"), a.join("top.txt").display().to_string());
        let path = a.to_path_buf();
        drop(a);
        assert!(!path.exists(), "{} left behind", path.display());
        assert!(b.is_dir());
    }

    #[test]
    fn is_removed_when_the_test_panics() {
        let mut seen = None;
        let result = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
            let dir = ScratchDir::new("kit-panic");
            std::fs::write(dir.join("partial.json"), "{").unwrap();
            seen = Some(dir.to_path_buf());
            panic!("a failing test");
        }));
        assert!(result.is_err());
        let path = seen.expect("the closure ran");
        assert!(
            !path.exists(),
            "{} left behind after a panic",
            path.display()
        );
    }
}
