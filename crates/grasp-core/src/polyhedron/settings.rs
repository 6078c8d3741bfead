//! [`MeshSettings`]: the tolerances of mesh intake, with documented defaults.

use crate::Error;

/// Tolerances used when building a polyhedron from a triangle mesh or a point cloud.
#[derive(Debug, Clone, PartialEq)]
pub struct MeshSettings {
    /// Two adjacent triangles are merged into one face when their normals differ by less
    /// than this angle, in radians (default: 1e-4 rad ≈ 0.006°).
    pub merge_angle: f64,
    /// …and every vertex of the triangle is within this distance of the growing face's
    /// plane, relative to the mesh's bounding-box diagonal (default: 1e-6).
    pub merge_distance: f64,
    /// A face is planar when all its vertices are within this distance of its plane,
    /// relative to the bounding-box diagonal (default: 1e-6).
    pub planarity_tolerance: f64,
    /// A face (or triangle) has zero area when its area is below this times the squared
    /// bounding-box diagonal (default: 1e-14).
    pub area_tolerance: f64,
    /// Mesh intake welds vertices closer than this distance, relative to the bounding-box
    /// diagonal (default: 1e-7, i.e. 10 nm on a 10 cm object: float rounding of exported
    /// texture seams, never two distinct features).
    pub weld_distance: f64,
    /// Planar approximation of curved meshes ([`crate::approx`]): the largest distance of a
    /// facet point from the true surface, relative to the bounding-box diagonal (default
    /// 0.00625: 0.5 mm on an 8 cm diagonal). Facets are grown in a slab of half this width.
    pub deviation: f64,
    /// The planar facets replace a mesh's exact faces only when there are at most this
    /// fraction as many of them (default 0.75): a box, a prism or a coarse cylinder (whose
    /// sides cannot be merged within the deviation) keeps its exact faces unchanged; the
    /// narrow strips of a finely tessellated curved surface are merged.
    pub approximation_gain: f64,
    /// Mesh intake fills a boundary loop (a missing scan patch) when the loop's extent is at
    /// most this fraction of the bounding-box diagonal (default 0.4); larger openings (a
    /// cup's rim) keep the convex-hull stand-in.
    pub max_hole_fraction: f64,
}

impl Default for MeshSettings {
    fn default() -> Self {
        Self {
            merge_angle: 1e-4,
            merge_distance: 1e-6,
            planarity_tolerance: 1e-6,
            area_tolerance: 1e-14,
            weld_distance: 1e-7,
            deviation: 0.00625,
            approximation_gain: 0.75,
            max_hole_fraction: 0.4,
        }
    }
}

impl MeshSettings {
    /// Checks every field (finite, positive, angle below π/2, relative values below 1).
    pub fn validate(&self) -> Result<(), Error> {
        let check = |field: &str, v: f64, hi: f64| {
            if v.is_finite() && v > 0.0 && v < hi {
                Ok(())
            } else {
                Err(Error::InvalidSetting {
                    field: format!("MeshSettings::{field}"),
                    reason: format!("{v} is not in (0, {hi})"),
                })
            }
        };
        check("merge_angle", self.merge_angle, std::f64::consts::FRAC_PI_2)?;
        check("merge_distance", self.merge_distance, 1.0)?;
        check("planarity_tolerance", self.planarity_tolerance, 1.0)?;
        check("area_tolerance", self.area_tolerance, 1.0)?;
        check("weld_distance", self.weld_distance, 1.0)?;
        check("deviation", self.deviation, 1.0)?;
        check("approximation_gain", self.approximation_gain, 1.0)?;
        check("max_hole_fraction", self.max_hole_fraction, 1.0)
    }
}
