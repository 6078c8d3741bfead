//! Mesh files named by a URDF: where `package://` URIs and relative paths point, and how
//! collision meshes are read (STL and OBJ; other formats are refused by name).
//!
//! # The package search path
//! A mesh `filename="package://NAME/REST"` is looked for in these directories, in order:
//! 1. each entry of the environment variable `GRASP_PACKAGE_PATH`, then of
//!    `ROS_PACKAGE_PATH` (lists separated like `PATH`: `:` on Unix, `;` on Windows), or the
//!    directories given in [`PackageSearch::dirs`] instead;
//! 2. the URDF's directory and every directory above it (so a URDF inside its package,
//!    `NAME/urdf/robot.urdf`, and a URDF beside the package, `dir/robot.urdf` with
//!    `dir/NAME/`, both work without setting anything).
//!
//! A directory `D` holds the package when `D` itself is called `NAME` (the file is
//! `D/REST`) or when it has a sub-directory `D/NAME` (the file is `D/NAME/REST`); the
//! search is one level deep, not a crawl of a ROS workspace. The first directory that
//! holds the package wins; if none does, loading fails with
//! [`Error::PackageNotFound`], naming the package and every
//! directory searched. Relative paths (and `file://` URIs) resolve against the URDF's
//! directory.

use std::path::{Path, PathBuf};

use nalgebra::{Point3, Vector3};

use crate::error::Error;

/// The environment variable listing the package directories searched first.
pub const PACKAGE_PATH_ENV: &str = "GRASP_PACKAGE_PATH";
/// The ROS-style variable searched after [`PACKAGE_PATH_ENV`].
pub const ROS_PACKAGE_PATH_ENV: &str = "ROS_PACKAGE_PATH";

/// Where `package://` mesh URIs are looked for (module docs): `dirs` in order, then the
/// URDF's directory and the directories above it. Default: no `dirs` (only the URDF's
/// directory and above); [`PackageSearch::from_env`] reads the environment.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct PackageSearch {
    /// Directories searched before the URDF's own directory and its ancestors.
    pub dirs: Vec<PathBuf>,
}

impl PackageSearch {
    /// The directories of `GRASP_PACKAGE_PATH`, then of `ROS_PACKAGE_PATH` (empty entries
    /// skipped). What [`RobotModel::from_urdf_file`](crate::RobotModel::from_urdf_file)
    /// uses.
    pub fn from_env() -> Self {
        let dirs = [PACKAGE_PATH_ENV, ROS_PACKAGE_PATH_ENV]
            .iter()
            .filter_map(std::env::var_os)
            .flat_map(|v| std::env::split_paths(&v).collect::<Vec<_>>())
            .filter(|d| !d.as_os_str().is_empty())
            .collect();
        Self { dirs }
    }

    /// These directories (searched before the URDF's directory and its ancestors).
    pub fn with_dirs(dirs: impl IntoIterator<Item = impl Into<PathBuf>>) -> Self {
        Self {
            dirs: dirs.into_iter().map(Into::into).collect(),
        }
    }

    /// The directory holding package `package`, and the directories searched (for the
    /// error) when none does.
    fn find(&self, package: &str, urdf_dir: &Path) -> Result<PathBuf, Vec<String>> {
        let urdf_dir = std::path::absolute(urdf_dir).unwrap_or_else(|_| urdf_dir.to_owned());
        let candidates = self
            .dirs
            .iter()
            .map(PathBuf::as_path)
            .chain(urdf_dir.ancestors());
        let mut searched = Vec::new();
        for dir in candidates {
            if dir.file_name().is_some_and(|n| n == package) && dir.is_dir() {
                return Ok(dir.to_owned());
            }
            let sub = dir.join(package);
            if sub.is_dir() {
                return Ok(sub);
            }
            searched.push(dir.display().to_string());
        }
        Err(searched)
    }
}

/// Where a mesh `filename` of the URDF points: `package://` through `search`, `file://` and
/// relative paths against `urdf_dir`. `link` names the link in errors.
pub(crate) fn resolve_mesh_path(
    link: &str,
    filename: &str,
    urdf_dir: &Path,
    search: &PackageSearch,
) -> Result<PathBuf, Error> {
    if let Some(rest) = filename.strip_prefix("package://") {
        let (package, inside) = rest.split_once('/').unwrap_or((rest, ""));
        let root = search
            .find(package, urdf_dir)
            .map_err(|searched| Error::PackageNotFound {
                link: link.to_string(),
                package: package.to_string(),
                uri: filename.to_string(),
                searched,
            })?;
        return Ok(root.join(inside));
    }
    let f = filename.strip_prefix("file://").unwrap_or(filename);
    let p = Path::new(f);
    Ok(if p.is_absolute() {
        p.to_path_buf()
    } else {
        urdf_dir.join(p)
    })
}

/// The mesh formats met in URDFs that grasp-robot does not read, by lower-case extension.
fn format_name(ext: &str) -> String {
    let name = match ext {
        "dae" => "COLLADA",
        "ply" => "PLY",
        "glb" | "gltf" => "glTF",
        "fbx" => "FBX",
        "3ds" => "3DS",
        "blend" => "Blender",
        "" => return "a file without extension".to_string(),
        _ => return format!("in an unknown format (.{ext})"),
    };
    format!("{name} (.{ext})")
}

/// Reads the vertices of an OBJ or STL collision mesh, scaled per axis by `scale`.
pub(crate) fn load_mesh_points(
    link: &str,
    path: &Path,
    scale: &Vector3<f64>,
) -> Result<Vec<Point3<f64>>, Error> {
    let bad = |message: String| Error::BadMesh {
        link: link.to_string(),
        path: path.display().to_string(),
        message,
    };
    let ext = path
        .extension()
        .map(|e| e.to_string_lossy().to_lowercase())
        .unwrap_or_default();
    if ext != "obj" && ext != "stl" {
        return Err(Error::UnsupportedMeshFormat {
            link: link.to_string(),
            path: path.display().to_string(),
            format: format_name(&ext),
        });
    }
    if !path.exists() {
        return Err(Error::MeshNotFound {
            link: link.to_string(),
            path: path.display().to_string(),
        });
    }
    let raw: Vec<[f64; 3]> = if ext == "obj" {
        let (models, _) =
            tobj::load_obj(path, &tobj::GPU_LOAD_OPTIONS).map_err(|e| bad(e.to_string()))?;
        models
            .iter()
            .flat_map(|m| {
                m.mesh
                    .positions
                    .chunks_exact(3)
                    .map(|c| [c[0] as f64, c[1] as f64, c[2] as f64])
            })
            .collect()
    } else {
        let mut file = std::fs::File::open(path).map_err(|e| bad(e.to_string()))?;
        let mesh = stl_io::read_stl(&mut file).map_err(|e| bad(e.to_string()))?;
        mesh.vertices
            .iter()
            .map(|v| [v[0] as f64, v[1] as f64, v[2] as f64])
            .collect()
    };
    if raw.len() < 4 {
        return Err(bad(format!(
            "{} vertices: too few for a convex hull",
            raw.len()
        )));
    }
    let pts: Vec<Point3<f64>> = raw
        .iter()
        .map(|v| Point3::new(v[0] * scale.x, v[1] * scale.y, v[2] * scale.z))
        .collect();
    if pts.iter().any(|p| !p.coords.iter().all(|c| c.is_finite())) {
        return Err(Error::NotFinite {
            what: format!("link `{link}` mesh `{}` vertex", path.display()),
        });
    }
    Ok(pts)
}
