//! The viewpoint of a picture and the orthographic projection it defines.

use std::fmt;
use std::str::FromStr;

use nalgebra::{Point3, Vector3};

use crate::error::PlanError;

/// Where the scene is seen from: a preset or an azimuth and elevation (degrees).
///
/// The camera looks at the scene from the direction
/// `(cos el · cos az, cos el · sin az, sin el)` (world frame, z up); the picture is an
/// orthographic projection, so only the direction matters.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum View {
    /// From −y: x to the right, z up (azimuth −90°, elevation 0°).
    Front,
    /// From +x: y to the right, z up (azimuth 0°, elevation 0°).
    Side,
    /// From +z: x to the right, y up (azimuth −90°, elevation 90°).
    Top,
    /// From the front right, above (azimuth −60°, elevation 25°); the default.
    #[default]
    Iso,
    /// Any direction.
    Angles {
        /// Azimuth (degrees), about world z from +x toward +y.
        azimuth: f64,
        /// Elevation (degrees) above the xy plane, in [−90, 90].
        elevation: f64,
    },
}

impl View {
    /// Azimuth and elevation in degrees.
    pub fn angles(self) -> (f64, f64) {
        match self {
            View::Front => (-90.0, 0.0),
            View::Side => (0.0, 0.0),
            View::Top => (-90.0, 90.0),
            View::Iso => (-60.0, 25.0),
            View::Angles { azimuth, elevation } => (azimuth, elevation),
        }
    }

    /// Checks the angles (finite, elevation within ±90°).
    pub fn validate(self) -> Result<(), PlanError> {
        let (az, el) = self.angles();
        if !az.is_finite() || !el.is_finite() || el.abs() > 90.0 {
            return Err(invalid(format!(
                "azimuth {az}, elevation {el}: both must be finite and the elevation within \
                 [-90, 90] degrees"
            )));
        }
        Ok(())
    }
}

impl fmt::Display for View {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            View::Front => f.write_str("front"),
            View::Side => f.write_str("side"),
            View::Top => f.write_str("top"),
            View::Iso => f.write_str("iso"),
            View::Angles { azimuth, elevation } => write!(f, "{azimuth},{elevation}"),
        }
    }
}

fn invalid(reason: String) -> PlanError {
    PlanError::InvalidRender {
        option: "view".into(),
        reason,
    }
}

impl FromStr for View {
    type Err = PlanError;

    /// `front`, `side`, `top`, `iso`, or `AZIMUTH,ELEVATION` in degrees (e.g. `-45,30`).
    fn from_str(s: &str) -> Result<Self, PlanError> {
        let view = match s.trim() {
            "front" => View::Front,
            "side" => View::Side,
            "top" => View::Top,
            "iso" => View::Iso,
            other => {
                let parts: Vec<&str> = other.split(',').collect();
                let bad = || {
                    invalid(format!(
                        "`{s}` is not front, side, top, iso or AZIMUTH,ELEVATION in degrees \
                         (e.g. -45,30)"
                    ))
                };
                if parts.len() != 2 {
                    return Err(bad());
                }
                let azimuth: f64 = parts[0].trim().parse().map_err(|_| bad())?;
                let elevation: f64 = parts[1].trim().parse().map_err(|_| bad())?;
                View::Angles { azimuth, elevation }
            }
        };
        view.validate()?;
        Ok(view)
    }
}

/// The orthographic camera of a [`View`]: screen axes and depth in the world frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Camera {
    /// Unit vector from the scene toward the camera.
    pub toward_camera: Vector3<f64>,
    /// Unit vector of the screen's rightward axis.
    pub right: Vector3<f64>,
    /// Unit vector of the screen's upward axis.
    pub up: Vector3<f64>,
}

impl Camera {
    /// The camera of `view` (whose angles must be valid, [`View::validate`]).
    pub fn new(view: View) -> Self {
        let (az, el) = view.angles();
        let (az, el) = (az.to_radians(), el.to_radians());
        let toward_camera = Vector3::new(el.cos() * az.cos(), el.cos() * az.sin(), el.sin());
        // The rightward axis stays horizontal, so it is defined at ±90° elevation too.
        let right = Vector3::new(-az.sin(), az.cos(), 0.0);
        let up = toward_camera.cross(&right);
        Self {
            toward_camera,
            right,
            up,
        }
    }

    /// Screen coordinates `(right, up)` of a world point (m; before fitting to pixels).
    pub fn project(&self, p: &Point3<f64>) -> [f64; 2] {
        [self.right.dot(&p.coords), self.up.dot(&p.coords)]
    }

    /// Depth of a world point: larger is nearer the camera.
    pub fn depth(&self, p: &Point3<f64>) -> f64 {
        self.toward_camera.dot(&p.coords)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn presets_and_angles_parse_and_bad_ones_name_the_option() {
        assert_eq!("top".parse::<View>().unwrap(), View::Top);
        assert_eq!(
            " -45, 30".parse::<View>().unwrap(),
            View::Angles {
                azimuth: -45.0,
                elevation: 30.0
            }
        );
        for bad in ["", "back", "1,2,3", "x,10", "10,91", "nan,0"] {
            let e = bad.parse::<View>().unwrap_err().to_string();
            assert!(e.starts_with("render option `view`"), "{bad}: {e}");
            assert!(!e.contains('\n'), "{e}");
        }
    }

    #[test]
    fn camera_axes_are_orthonormal_and_presets_look_along_the_named_axis() {
        for view in [
            View::Front,
            View::Side,
            View::Top,
            View::Iso,
            "33,-70".parse().unwrap(),
        ] {
            let c = Camera::new(view);
            for v in [c.toward_camera, c.right, c.up] {
                assert!((v.norm() - 1.0).abs() < 1e-12);
            }
            assert!(c.right.dot(&c.up).abs() < 1e-12);
            assert!(c.right.dot(&c.toward_camera).abs() < 1e-12);
            // Right-handed screen: right × up points at the camera.
            assert!((c.right.cross(&c.up) - c.toward_camera).norm() < 1e-12);
        }
        let front = Camera::new(View::Front);
        assert!((front.toward_camera - -Vector3::y()).norm() < 1e-12);
        assert!((front.up - Vector3::z()).norm() < 1e-12);
        let top = Camera::new(View::Top);
        assert!((top.right - Vector3::x()).norm() < 1e-12);
        assert!((top.up - Vector3::y()).norm() < 1e-12);
        let side = Camera::new(View::Side);
        assert_eq!(side.project(&Point3::new(5.0, 1.0, 2.0)), [1.0, 2.0]);
    }
}
