//! Paths of the repository's assets and test data, independent of the package a test
//! belongs to (each package has its own `CARGO_MANIFEST_DIR`).

use std::path::{Path, PathBuf};

/// The repository root (the directory of the workspace's `Cargo.toml`).
pub fn repo_root() -> &'static Path {
    // This crate lives in `<root>/crates/grasp-testkit`.
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .and_then(Path::parent)
        .expect("grasp-testkit sits two levels below the repository root")
}

/// A file under `assets/`, e.g. `asset("robots/puma560_salisbury.urdf")`.
pub fn asset(path: impl AsRef<Path>) -> PathBuf {
    repo_root().join("assets").join(path)
}

/// A mesh under `assets/meshes/`, e.g. `mesh("box.obj")`.
pub fn mesh(name: impl AsRef<Path>) -> PathBuf {
    asset(Path::new("meshes").join(name))
}

/// A scene file under `tests/scenes/`.
pub fn test_scene(name: impl AsRef<Path>) -> PathBuf {
    repo_root().join("tests/scenes").join(name)
}

/// An external reference result under `tests/fixtures/`.
pub fn fixture(name: impl AsRef<Path>) -> PathBuf {
    repo_root().join("tests/fixtures").join(name)
}

/// A file of the bad-input corpus under `tests/bad_inputs/` (listed in its README).
pub fn bad_input(name: impl AsRef<Path>) -> PathBuf {
    repo_root().join("tests/bad_inputs").join(name)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paths_point_at_existing_files() {
        assert!(repo_root().join("Cargo.toml").is_file());
        assert!(asset("robots/puma560_salisbury.urdf").is_file());
        assert!(mesh("box.obj").is_file());
        assert!(test_scene("rotated_box.toml").is_file());
        assert!(fixture("puma560_rtb_fk_jacobian.json").is_file());
        assert!(bad_input("README.md").is_file());
    }
}
