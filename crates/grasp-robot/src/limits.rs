//! Joint limits: distance to the nearest limit (for the limit torques of eq. 4–5), clamping,
//! and a readable check.

use std::fmt;

use crate::error::Error;
use crate::model::RobotModel;

/// Distance of one joint to its nearest limit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LimitDistance {
    /// `min(q − lower, upper − q)`: positive inside the range, negative outside, `+∞` for
    /// a joint without limits.
    pub distance: f64,
    /// Direction that moves away from the nearest limit: `+1.0` (nearest is the lower
    /// limit), `−1.0` (nearest is the upper), `0.0` for a joint without limits.
    pub direction: f64,
}

/// Writes, for each joint of `q`, its [`LimitDistance`] into `out` (length n).
/// Allocation-free; eq. (4)–(5)'s d_j and the sign of τ_j,limit.
pub fn joint_limit_distances(
    model: &RobotModel,
    q: &[f64],
    out: &mut [LimitDistance],
) -> Result<(), Error> {
    model.check_q(q)?;
    if out.len() != model.dof() {
        return Err(Error::WrongLength {
            what: "limit distance output",
            expected: model.dof(),
            got: out.len(),
        });
    }
    for (k, (o, &qk)) in out.iter_mut().zip(q).enumerate() {
        let (lo, hi) = model.dof_limits(k);
        *o = if !lo.is_finite() {
            LimitDistance {
                distance: f64::INFINITY,
                direction: 0.0,
            }
        } else {
            let (dl, du) = (qk - lo, hi - qk);
            if dl <= du {
                LimitDistance {
                    distance: dl,
                    direction: 1.0,
                }
            } else {
                LimitDistance {
                    distance: du,
                    direction: -1.0,
                }
            }
        };
    }
    Ok(())
}

/// Clamps `q` into the joint limits in place.
pub fn clamp_to_limits(model: &RobotModel, q: &mut [f64]) -> Result<(), Error> {
    model.check_q(q)?;
    for (k, v) in q.iter_mut().enumerate() {
        let (lo, hi) = model.dof_limits(k);
        *v = v.clamp(lo, hi);
    }
    Ok(())
}

/// One joint outside its limits.
#[derive(Debug, Clone, PartialEq)]
pub struct LimitViolation {
    /// `q` index.
    pub dof: usize,
    /// Joint name.
    pub joint: String,
    /// The value.
    pub value: f64,
    /// Lower limit.
    pub lower: f64,
    /// Upper limit.
    pub upper: f64,
}

/// Result of [`check_joint_limits`]: the joints outside their limits (empty = all inside).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct LimitReport {
    /// The violations, in `q` order.
    pub violations: Vec<LimitViolation>,
}

impl LimitReport {
    /// Whether every joint is inside its limits.
    pub fn is_ok(&self) -> bool {
        self.violations.is_empty()
    }
}

impl fmt::Display for LimitReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.violations.is_empty() {
            return write!(f, "all joints within limits");
        }
        for (i, v) in self.violations.iter().enumerate() {
            if i > 0 {
                write!(f, "; ")?;
            }
            write!(
                f,
                "joint {} `{}` = {:.6} outside [{:.6}, {:.6}] by {:.6}",
                v.dof,
                v.joint,
                v.value,
                v.lower,
                v.upper,
                if v.value < v.lower {
                    v.lower - v.value
                } else {
                    v.value - v.upper
                }
            )?;
        }
        Ok(())
    }
}

/// Checks `q` against the limits, allowing `tolerance` (≥ 0) beyond each limit.
pub fn check_joint_limits(
    model: &RobotModel,
    q: &[f64],
    tolerance: f64,
) -> Result<LimitReport, Error> {
    model.check_q(q)?;
    if !(tolerance >= 0.0 && tolerance.is_finite()) {
        return Err(Error::InvalidSetting {
            name: "tolerance",
            message: format!("{tolerance} must be finite and ≥ 0"),
        });
    }
    let violations = q
        .iter()
        .enumerate()
        .filter_map(|(k, &v)| {
            let (lo, hi) = model.dof_limits(k);
            (v < lo - tolerance || v > hi + tolerance).then(|| LimitViolation {
                dof: k,
                joint: model.dof_joint(k).name.clone(),
                value: v,
                lower: lo,
                upper: hi,
            })
        })
        .collect();
    Ok(LimitReport { violations })
}
