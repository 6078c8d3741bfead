//! Reading URDF elements (urdf-rs) into the model's types: poses, joints, mimic couplings,
//! collision shapes (meshes become convex hulls), and a guard against deep XML nesting.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use nalgebra::{Isometry3, Translation3, Unit, UnitQuaternion, Vector3};

use super::types::{Coupling, Geometry, Joint, JointKind, JointLimits, LinkShape, Mimic};
use crate::error::{Error, check_finite};
use crate::urdf_meshes::{PackageSearch, load_mesh_points, resolve_mesh_path};

pub(super) fn pose_to_isometry(
    p: &urdf_rs::Pose,
    what: impl Fn() -> String,
) -> Result<Isometry3<f64>, Error> {
    check_finite(&p.xyz.0, &what)?;
    check_finite(&p.rpy.0, &what)?;
    let [x, y, z] = p.xyz.0;
    let [r, pi, ya] = p.rpy.0;
    // URDF: R = Rz(yaw) · Ry(pitch) · Rx(roll) — nalgebra's from_euler_angles convention.
    Ok(Isometry3::from_parts(
        Translation3::new(x, y, z),
        UnitQuaternion::from_euler_angles(r, pi, ya),
    ))
}

pub(super) fn convert_joint(
    uj: &urdf_rs::Joint,
    parent_link: usize,
    child_link: usize,
    dof_joints: &mut Vec<usize>,
    joint_index: usize,
) -> Result<Joint, Error> {
    let name = &uj.name;
    let kind = match uj.joint_type {
        urdf_rs::JointType::Revolute => JointKind::Revolute,
        urdf_rs::JointType::Continuous => JointKind::Continuous,
        urdf_rs::JointType::Prismatic => JointKind::Prismatic,
        urdf_rs::JointType::Fixed => JointKind::Fixed,
        ref other => {
            return Err(Error::UnsupportedJointType {
                joint: name.clone(),
                kind: format!("{other:?}").to_lowercase(),
            });
        }
    };
    let origin = pose_to_isometry(&uj.origin, || format!("joint `{name}` origin"))?;
    let axis = if kind == JointKind::Fixed {
        Vector3::z_axis()
    } else {
        let a = Vector3::from(uj.axis.xyz.0);
        check_finite(a.as_slice(), || format!("joint `{name}` axis"))?;
        Unit::try_new(a, 1e-12).ok_or_else(|| Error::ZeroAxis {
            joint: name.clone(),
        })?
    };
    let limits = match kind {
        JointKind::Revolute | JointKind::Prismatic => {
            let l = &uj.limit;
            if l.lower.is_nan() || l.upper.is_nan() {
                return Err(Error::NotFinite {
                    what: format!("joint `{name}` limit"),
                });
            }
            // urdf-rs gives an absent <limit> as all zeros (URDF < 1.2) or as ±∞ lower/upper
            // (URDF 1.2); both mean "no limits", which URDF forbids for these joint types.
            let absent = l.lower == 0.0 && l.upper == 0.0 && l.effort == 0.0 && l.velocity == 0.0;
            if absent || !l.lower.is_finite() || !l.upper.is_finite() {
                return Err(Error::MissingJointLimits {
                    joint: name.clone(),
                    kind: kind.as_str(),
                });
            }
            if l.lower > l.upper {
                return Err(Error::InvalidJointLimits {
                    joint: name.clone(),
                    lower: l.lower,
                    upper: l.upper,
                });
            }
            Some(JointLimits {
                lower: l.lower,
                upper: l.upper,
            })
        }
        JointKind::Continuous | JointKind::Fixed => None,
    };
    let dof = if kind.is_actuated() {
        dof_joints.push(joint_index);
        Some(dof_joints.len() - 1)
    } else {
        None
    };
    Ok(Joint {
        name: name.clone(),
        kind,
        parent_link,
        child_link,
        origin,
        axis,
        limits,
        dof,
        mimic: None,
    })
}

/// Reads the URDF `<mimic>` elements into `joints` (direct leaders) and returns the
/// couplings composed down to free leaders (module docs).
pub(super) fn resolve_mimics(
    robot: &urdf_rs::Robot,
    joints: &mut [Joint],
    joint_index: &HashMap<String, usize>,
) -> Result<Vec<Coupling>, Error> {
    for uj in &robot.joints {
        let Some(m) = &uj.mimic else { continue };
        let bad = |reason: String| Error::Mimic {
            joint: uj.name.clone(),
            reason,
        };
        let ji = joint_index[&uj.name];
        let leader = *joint_index
            .get(&m.joint)
            .ok_or_else(|| bad(format!("unknown joint `{}`", m.joint)))?;
        if joints[ji].dof.is_none() {
            return Err(bad("a fixed joint cannot mimic".into()));
        }
        if joints[leader].dof.is_none() {
            return Err(bad(format!("`{}` is a fixed joint", m.joint)));
        }
        let (multiplier, offset) = (m.multiplier.unwrap_or(1.0), m.offset.unwrap_or(0.0));
        if !(multiplier.is_finite() && offset.is_finite()) {
            return Err(bad("multiplier and offset must be finite".into()));
        }
        joints[ji].mimic = Some(Mimic {
            leader,
            multiplier,
            offset,
        });
    }
    let mut couplings = Vec::new();
    for (ji, joint) in joints.iter().enumerate() {
        let Some(first) = joint.mimic else { continue };
        let (mut multiplier, mut offset, mut at) = (first.multiplier, first.offset, first.leader);
        let mut path = vec![ji];
        loop {
            if path.contains(&at) {
                path.push(at);
                let names: Vec<&str> = path.iter().map(|&j| joints[j].name.as_str()).collect();
                return Err(Error::Mimic {
                    joint: joint.name.clone(),
                    reason: format!("mimic cycle {}", names.join(" → ")),
                });
            }
            let Some(next) = joints[at].mimic else { break };
            // q_at = m' · q_next + o'  ⇒  q_joint = m · m' · q_next + (m · o' + o).
            offset += multiplier * next.offset;
            multiplier *= next.multiplier;
            path.push(at);
            at = next.leader;
        }
        couplings.push(Coupling {
            follower: joint.dof.expect("checked actuated"),
            leader: joints[at].dof.expect("checked actuated"),
            multiplier,
            offset,
        });
    }
    couplings.sort_by_key(|c| c.follower);
    Ok(couplings)
}

pub(super) fn positive(v: f64, what: &str, link: &str, k: usize) -> Result<f64, Error> {
    if v.is_finite() && v > 0.0 {
        Ok(v)
    } else {
        Err(Error::InvalidShape {
            what: format!("link `{link}` shape {k}"),
            message: format!("{what} = {v} must be positive and finite"),
        })
    }
}

pub(super) fn convert_shape(
    link: &str,
    k: usize,
    (origin, geometry): (&urdf_rs::Pose, &urdf_rs::Geometry),
    (dir, search): (&Path, &PackageSearch),
    load_mesh: bool,
) -> Result<LinkShape, Error> {
    let origin = pose_to_isometry(origin, || format!("link `{link}` shape {k} origin"))?;
    let geometry = match geometry {
        urdf_rs::Geometry::Box { size } => {
            for &s in size.0.iter() {
                positive(s, "box size", link, k)?;
            }
            Geometry::Box {
                half_extents: Vector3::from(size.0) / 2.0,
            }
        }
        urdf_rs::Geometry::Cylinder { radius, length } => Geometry::Cylinder {
            radius: positive(*radius, "radius", link, k)?,
            length: positive(*length, "length", link, k)?,
        },
        urdf_rs::Geometry::Capsule { radius, length } => Geometry::Capsule {
            radius: positive(*radius, "radius", link, k)?,
            length: positive(*length, "length", link, k)?,
        },
        urdf_rs::Geometry::Sphere { radius } => Geometry::Sphere {
            radius: positive(*radius, "radius", link, k)?,
        },
        urdf_rs::Geometry::Mesh { filename, scale } => {
            let scale = scale
                .map(|s| Vector3::from(s.0))
                .unwrap_or(Vector3::repeat(1.0));
            check_finite(scale.as_slice(), || format!("link `{link}` mesh scale"))?;
            if load_mesh {
                let path = resolve_mesh_path(link, filename, dir, search)?;
                let points = load_mesh_points(link, &path, &scale)?;
                Geometry::ConvexHull { path, points }
            } else {
                // Visual meshes are not read: an unresolved package keeps the URI.
                let path = resolve_mesh_path(link, filename, dir, search)
                    .unwrap_or_else(|_| PathBuf::from(filename));
                Geometry::Mesh { path, scale }
            }
        }
    };
    Ok(LinkShape { origin, geometry })
}

/// Deepest element nesting [`RobotModel`] accepts from URDF text.
pub(super) const MAX_XML_DEPTH: usize = 256;

/// Whether the elements of `text` nest deeper than `limit` (one linear scan; comments,
/// CDATA, processing instructions and declarations skipped, `>` inside quoted attribute
/// values allowed). Malformed XML is left to the parser.
pub(super) fn xml_depth_exceeds(text: &str, limit: usize) -> bool {
    let b = text.as_bytes();
    let skip_to = |from: usize, end: &[u8]| {
        b[from..]
            .windows(end.len())
            .position(|w| w == end)
            .map_or(b.len(), |k| from + k + end.len())
    };
    let (mut i, mut depth) = (0, 0usize);
    while i < b.len() {
        if b[i] != b'<' {
            i += 1;
            continue;
        }
        let rest = &b[i..];
        if rest.starts_with(b"<!--") {
            i = skip_to(i + 4, b"-->");
        } else if rest.starts_with(b"<![CDATA[") {
            i = skip_to(i + 9, b"]]>");
        } else if rest.starts_with(b"<?") {
            i = skip_to(i + 2, b"?>");
        } else if rest.starts_with(b"<!") {
            i = skip_to(i + 2, b">");
        } else if rest.starts_with(b"</") {
            depth = depth.saturating_sub(1);
            i = skip_to(i + 2, b">");
        } else {
            // An opening tag: find its `>` outside quotes; `/>` closes it at once.
            let mut j = i + 1;
            let mut quote = None;
            while j < b.len() {
                match (quote, b[j]) {
                    (None, b'"' | b'\'') => quote = Some(b[j]),
                    (Some(q), c) if c == q => quote = None,
                    (None, b'>') => break,
                    _ => {}
                }
                j += 1;
            }
            if !(j < b.len() && b[j - 1] == b'/') {
                depth += 1;
                if depth > limit {
                    return true;
                }
            }
            i = j + 1;
        }
    }
    false
}
