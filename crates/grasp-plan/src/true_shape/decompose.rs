//! Convex decomposition of a closed mesh (parry's V-HACD with exact hulls), its measured
//! fit, and a per-process cache keyed by the SHA-256 of the mesh and the settings.

use std::collections::HashMap;
use std::panic::AssertUnwindSafe;
use std::sync::{Arc, Mutex, OnceLock};

use nalgebra::Point3;
use rapier3d_f64::parry::math::Vector;
use rapier3d_f64::parry::shape::{TriMesh, TriMeshFlags};
use rapier3d_f64::parry::transformation::convex_hull;
use rapier3d_f64::parry::transformation::vhacd::{VHACD, VHACDParameters};
use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};

use crate::error::PlanError;

/// `[settings.decomposition]`: the convex decomposition of closed non-convex meshes
/// (object and mesh obstacles). Defaults are for hand-sized objects and furniture meshes.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct DecompositionSettings {
    /// Voxels along the mesh's longest side (V-HACD `resolution`, ≥ 8). Default 64: about
    /// 1.5 mm voxels on a 10 cm object.
    pub resolution: u32,
    /// Largest concavity a piece may keep, relative to the mesh's bounding-box diagonal
    /// (V-HACD `concavity`, in (0, 1)). Default 0.002 (measured on the generated corpus: a
    /// torus, a walled cup and a bowl fit within 1.4–3.2 mm, against 2.3–7.9 mm at 0.01).
    pub concavity: f64,
    /// Most pieces (V-HACD `max_convex_hulls`, ≥ 1; V-HACD may return a few more, which
    /// is an error). Default 128.
    pub max_pieces: u32,
    /// A mesh whose convex hull comes no farther than this (m) from it is convex: one
    /// piece, the hull (≥ 0). Default 1 mm.
    pub convex_tolerance: f64,
}

impl Default for DecompositionSettings {
    fn default() -> Self {
        Self {
            resolution: 64,
            concavity: 0.002,
            max_pieces: 128,
            convex_tolerance: 1e-3,
        }
    }
}

impl DecompositionSettings {
    /// Checks every field; the error names it.
    pub fn validate(&self) -> Result<(), PlanError> {
        let bad = |field: &str, reason: String| PlanError::InvalidScene {
            field: format!("settings.decomposition.{field}"),
            reason,
        };
        if !(8..=512).contains(&self.resolution) {
            return Err(bad(
                "resolution",
                format!("{} must be in 8..=512", self.resolution),
            ));
        }
        if !(self.concavity.is_finite() && self.concavity > 0.0 && self.concavity < 1.0) {
            return Err(bad(
                "concavity",
                format!("{} must be in (0, 1)", self.concavity),
            ));
        }
        if self.max_pieces == 0 {
            return Err(bad("max_pieces", "0 must be ≥ 1".into()));
        }
        if !(self.convex_tolerance.is_finite() && self.convex_tolerance >= 0.0) {
            return Err(bad(
                "convex_tolerance",
                format!("{} must be finite and ≥ 0", self.convex_tolerance),
            ));
        }
        Ok(())
    }
}

/// A convex decomposition of a closed mesh, in the mesh's frame.
#[derive(Debug, Clone, PartialEq)]
pub struct Decomposition {
    /// The pieces, each as the points whose convex hull it is.
    pub pieces: Vec<Vec<Point3<f64>>>,
    /// Largest sampled distance (m) by which the pieces' surfaces leave the solid.
    pub max_deviation: f64,
    /// Total piece volume over the mesh volume.
    pub volume_ratio: f64,
    /// Whether the mesh counted as convex (one piece: its hull).
    pub convex: bool,
    /// Pieces whose exact hull failed (parry's hull on degenerate points) and that are the
    /// hull of their voxels instead (up to a voxel larger than the mesh there).
    pub voxel_hull_pieces: usize,
    /// Parts of V-HACD with neither hull (left out: the model may miss a little volume).
    pub dropped_pieces: usize,
    /// The voxel resolution V-HACD ran at: the setting, or one or three cells finer when
    /// it failed at the setting.
    pub resolution_used: u32,
}

/// Decompositions computed in this process, by SHA-256 of (mesh, settings).
type Cache = Mutex<HashMap<[u8; 32], Arc<Decomposition>>>;

/// Most cached decompositions; the cache is emptied when full (a batch revisits few meshes).
const CACHE_CAPACITY: usize = 256;

fn cache() -> &'static Cache {
    static CACHE: OnceLock<Cache> = OnceLock::new();
    CACHE.get_or_init(|| Mutex::new(HashMap::new()))
}

/// The SHA-256 of a mesh and the settings: the cache key (every coordinate's bits count).
fn cache_key(
    vertices: &[Point3<f64>],
    triangles: &[[u32; 3]],
    s: &DecompositionSettings,
) -> [u8; 32] {
    let mut h = Sha256::new();
    for v in vertices {
        for c in v.coords.iter() {
            h.update(c.to_le_bytes());
        }
    }
    for t in triangles {
        for i in t {
            h.update(i.to_le_bytes());
        }
    }
    h.update(s.resolution.to_le_bytes());
    h.update(s.concavity.to_le_bytes());
    h.update(s.max_pieces.to_le_bytes());
    h.update(s.convex_tolerance.to_le_bytes());
    h.finalize().into()
}

/// The convex decomposition of the closed mesh (`vertices`, counter-clockwise `triangles`)
/// of scene entry `field`, computed once per process for each mesh and settings.
///
/// The mesh is convex when its hull's surface comes within `convex_tolerance` of the mesh
/// (sampled as for [`Decomposition::max_deviation`]): one piece, its vertices. Otherwise
/// V-HACD (voxels at `resolution`, pieces split until each is within `concavity`, at most
/// `max_pieces`) with each piece the exact hull of the mesh triangles in its voxels. A
/// decomposition with no usable piece is an error naming `field`; V-HACD never silently
/// becomes a hull.
pub fn decompose(
    field: &str,
    vertices: &[Point3<f64>],
    triangles: &[[u32; 3]],
    settings: &DecompositionSettings,
) -> Result<Arc<Decomposition>, PlanError> {
    settings.validate()?;
    let key = cache_key(vertices, triangles, settings);
    if let Some(d) = cache().lock().ok().and_then(|c| c.get(&key).cloned()) {
        return Ok(d);
    }
    let d = Arc::new(decompose_uncached(field, vertices, triangles, settings)?);
    if let Ok(mut c) = cache().lock() {
        if c.len() >= CACHE_CAPACITY {
            c.clear();
        }
        c.insert(key, d.clone());
    }
    Ok(d)
}

/// [`decompose`] without the cache (what the cache stores; for benchmarks).
pub fn decompose_uncached(
    field: &str,
    vertices: &[Point3<f64>],
    triangles: &[[u32; 3]],
    settings: &DecompositionSettings,
) -> Result<Decomposition, PlanError> {
    settings.validate()?;
    let fail = |reason: String| PlanError::InvalidScene {
        field: field.to_owned(),
        reason: format!("convex decomposition: {reason}"),
    };
    let points: Vec<Vector> = vertices
        .iter()
        .map(|p| Vector::new(p.x, p.y, p.z))
        .collect();
    // Oriented: pseudo-normals tell points inside the solid from points outside.
    let mesh = TriMesh::with_flags(points.clone(), triangles.to_vec(), TriMeshFlags::ORIENTED)
        .map_err(|e| fail(format!("the mesh is not a valid triangle mesh ({e:?})")))?;
    let volume = mesh_volume(vertices, triangles);
    if !(volume.is_finite() && volume > 0.0) {
        return Err(fail(format!(
            "the mesh encloses no volume ({volume:e} m³): not a closed solid"
        )));
    }
    // parry's hull panics on some degenerate point sets; then the mesh is not taken for
    // convex and V-HACD decides.
    let hull = std::panic::catch_unwind(|| convex_hull(&points)).ok();
    let convex = hull.as_ref().and_then(|(hp, ht)| {
        let d = deviation(&mesh, hp, ht);
        (d <= settings.convex_tolerance).then(|| (d, hull_volume(hp, ht)))
    });
    if let Some((hull_deviation, hull_volume)) = convex {
        Ok(Decomposition {
            pieces: vec![vertices.to_vec()],
            max_deviation: hull_deviation,
            volume_ratio: hull_volume / volume,
            convex: true,
            voxel_hull_pieces: 0,
            dropped_pieces: 0,
            resolution_used: settings.resolution,
        })
    } else {
        vhacd_pieces(&points, triangles, &mesh, volume, settings).map_err(fail)
    }
}

/// V-HACD with exact hulls; pieces with no volume are dropped.
fn vhacd_pieces(
    points: &[Vector],
    triangles: &[[u32; 3]],
    mesh: &TriMesh,
    volume: f64,
    s: &DecompositionSettings,
) -> Result<Decomposition, String> {
    let params = VHACDParameters {
        resolution: s.resolution,
        concavity: s.concavity,
        max_convex_hulls: s.max_pieces,
        ..VHACDParameters::default()
    };
    // V-HACD asserts on inputs it cannot voxelise, and parry's hull panics on some
    // degenerate point sets: such a mesh is an error, and a part whose exact hull fails
    // takes its voxels' hull instead (counted), never a crash.
    // A voxel grid one or three cells finer moves every voxel boundary, which is what
    // parry's hull trips on; the resolution that worked is recorded.
    let mut attempt = None;
    for resolution in [s.resolution, s.resolution + 1, s.resolution + 3] {
        let params = VHACDParameters {
            resolution,
            ..params
        };
        let run = std::panic::catch_unwind(|| VHACD::decompose(&params, points, triangles, true));
        if let Ok(vhacd) = run {
            attempt = Some((vhacd, resolution));
            break;
        }
    }
    let (vhacd, resolution_used) = attempt.ok_or_else(|| {
        format!(
            "V-HACD failed on this mesh at resolutions {}, {} and {}",
            s.resolution,
            s.resolution + 1,
            s.resolution + 3
        )
    })?;
    let mut hulls = Vec::with_capacity(vhacd.voxel_parts().len());
    let (mut voxel_hull_pieces, mut dropped_pieces) = (0, 0);
    for part in vhacd.voxel_parts() {
        let exact = std::panic::catch_unwind(AssertUnwindSafe(|| {
            part.compute_exact_convex_hull(points, triangles)
        }));
        match exact {
            Ok(h) => hulls.push(h),
            Err(_) => {
                match std::panic::catch_unwind(AssertUnwindSafe(|| part.compute_convex_hull(1))) {
                    Ok(h) => {
                        voxel_hull_pieces += 1;
                        hulls.push(h);
                    }
                    Err(_) => dropped_pieces += 1,
                }
            }
        }
    }
    let mut pieces = Vec::with_capacity(hulls.len());
    let (mut max_deviation, mut total) = (0.0_f64, 0.0);
    for (hp, ht) in &hulls {
        let v = hull_volume(hp, ht);
        if hp.len() < 4 || v.is_nan() || v <= 0.0 {
            continue;
        }
        total += v;
        max_deviation = max_deviation.max(deviation(mesh, hp, ht));
        pieces.push(hp.iter().map(|p| Point3::new(p.x, p.y, p.z)).collect());
    }
    if pieces.is_empty() {
        return Err(format!(
            "no piece with volume (resolution {} is too coarse for this mesh?)",
            s.resolution
        ));
    }
    if pieces.len() > s.max_pieces as usize {
        return Err(format!(
            "{} pieces exceed max_pieces = {}",
            pieces.len(),
            s.max_pieces
        ));
    }
    Ok(Decomposition {
        pieces,
        max_deviation,
        volume_ratio: total / volume,
        convex: false,
        voxel_hull_pieces,
        dropped_pieces,
        resolution_used,
    })
}

/// The largest distance by which the surface of a convex piece (`points`, `triangles`)
/// leaves the solid `mesh` (points inside count 0: a piece's cut faces lie inside),
/// sampled at each triangle's edge midpoints and centroid (its vertices are points of the
/// mesh's triangles, on the surface).
fn deviation(mesh: &TriMesh, points: &[Vector], triangles: &[[u32; 3]]) -> f64 {
    use rapier3d_f64::parry::query::PointQuery;
    let mut worst = 0.0_f64;
    let mut probe = |p: Vector| {
        let proj = mesh.project_local_point(p, false);
        if !proj.is_inside {
            worst = worst.max((proj.point - p).length());
        }
    };
    for t in triangles {
        let [a, b, c] = t.map(|i| points[i as usize]);
        for p in [
            a,
            b,
            c,
            (a + b) * 0.5,
            (b + c) * 0.5,
            (c + a) * 0.5,
            (a + b + c) / 3.0,
        ] {
            probe(p);
        }
    }
    worst
}

/// Volume enclosed by counter-clockwise triangles (divergence theorem about the first
/// vertex, so far-from-origin meshes lose no digits).
fn mesh_volume(vertices: &[Point3<f64>], triangles: &[[u32; 3]]) -> f64 {
    let Some(o) = vertices.first() else {
        return 0.0;
    };
    triangles
        .iter()
        .map(|t| {
            let [a, b, c] = t.map(|i| vertices[i as usize] - o);
            a.dot(&b.cross(&c)) / 6.0
        })
        .sum()
}

/// [`mesh_volume`] of a parry hull.
fn hull_volume(points: &[Vector], triangles: &[[u32; 3]]) -> f64 {
    let v: Vec<Point3<f64>> = points.iter().map(|p| Point3::new(p.x, p.y, p.z)).collect();
    mesh_volume(&v, triangles).abs()
}
