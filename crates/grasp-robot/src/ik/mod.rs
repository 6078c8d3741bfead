//! Inverse kinematics: the closed-form 3-joint finger ([`finger`]) and Puma 560 arm
//! ([`puma`]), the generic damped-least-squares arm IK for any URDF arm ([`generic`]), the
//! whole arm + hand for a palm pose and three fingertip targets ([`arm_hand`]), and the
//! whole-body IK of arm and hand together for hands without closed-form fingers
//! ([`whole_body`]); [`arm_hand::ik_path`] picks the path from the description.

pub mod arm_hand;
pub mod finger;
pub mod generic;
pub mod puma;
pub mod whole_body;

use crate::Error;
use std::f64::consts::{PI, TAU};

/// Validation shared by the IK settings structs: `iterations` and `starts` ≥ 1, every
/// `positive` field finite and > 0, every `non_negative` field finite and ≥ 0; the error
/// names the settings struct and the field.
pub(crate) fn check_settings(
    name: &'static str,
    iterations: usize,
    starts: usize,
    positive: &[(&str, f64)],
    non_negative: &[(&str, f64)],
) -> Result<(), Error> {
    let bad = |message: String| Error::InvalidSetting { name, message };
    if iterations == 0 || starts == 0 {
        return Err(bad("max_iterations and starts must be >= 1".into()));
    }
    if let Some((n, v)) = positive.iter().find(|(_, v)| !(v.is_finite() && *v > 0.0)) {
        return Err(bad(format!("{n} = {v} must be finite and > 0")));
    }
    if let Some((n, v)) = non_negative
        .iter()
        .find(|(_, v)| !(v.is_finite() && *v >= 0.0))
    {
        return Err(bad(format!("{n} = {v} must be finite and >= 0")));
    }
    Ok(())
}

/// A fixed-capacity list of IK solutions (no allocation).
#[derive(Debug, Clone, Copy)]
pub struct SolutionList<T: Copy, const N: usize> {
    items: [Option<T>; N],
    len: usize,
}

impl<T: Copy, const N: usize> SolutionList<T, N> {
    pub(crate) fn new() -> Self {
        SolutionList {
            items: [None; N],
            len: 0,
        }
    }
    pub(crate) fn push(&mut self, v: T) {
        if self.len < N {
            self.items[self.len] = Some(v);
            self.len += 1;
        }
    }
    /// Number of solutions.
    pub fn len(&self) -> usize {
        self.len
    }
    /// Whether there is no solution.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }
    /// The solutions.
    pub fn iter(&self) -> impl Iterator<Item = &T> + '_ {
        self.items[..self.len].iter().filter_map(|o| o.as_ref())
    }
    /// Solution `i`.
    pub fn get(&self, i: usize) -> Option<&T> {
        self.items
            .get(i)
            .and_then(|o| o.as_ref())
            .filter(|_| i < self.len)
    }
}

/// Wraps an angle into (−π, π].
pub fn wrap_angle(a: f64) -> f64 {
    let mut w = a.rem_euclid(TAU);
    if w > PI {
        w -= TAU;
    }
    w
}

/// The representative `angle + 2πk` inside `[lower, upper]` (1e-9 rad slack, then clamped
/// onto the range) nearest `reference`; `None` if no representative is inside. For joints
/// with a range wider than 2π (Puma joint 6) several representatives exist and the one
/// nearest the reference wins.
pub fn nearest_in_limits(angle: f64, reference: f64, lower: f64, upper: f64) -> Option<f64> {
    const SLACK: f64 = 1e-9;
    if !angle.is_finite() {
        return None;
    }
    let r = if reference.is_finite() {
        reference
    } else {
        0.0
    };
    // The representative nearest the reference, then its neighbours.
    let base = angle + TAU * ((r - angle) / TAU).round();
    let mut best: Option<f64> = None;
    for k in -2..=2 {
        let c = base + TAU * f64::from(k);
        if c >= lower - SLACK && c <= upper + SLACK {
            let c = c.clamp(lower, upper);
            if best.is_none_or(|b| (c - r).abs() < (b - r).abs()) {
                best = Some(c);
            }
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wrap_and_nearest_representative() {
        assert!((wrap_angle(3.0 * PI) - PI).abs() < 1e-12);
        assert!((wrap_angle(-PI) - PI).abs() < 1e-12);
        assert!((wrap_angle(0.5) - 0.5).abs() < 1e-15);
        // Joint 6 style range ±266°: 170° is reachable as 170° and as −190°.
        let (lo, hi) = (-266f64.to_radians(), 266f64.to_radians());
        let a = 170f64.to_radians();
        let near_neg = nearest_in_limits(a, -3.0, lo, hi).unwrap();
        assert!((near_neg - (a - TAU)).abs() < 1e-12);
        let near_pos = nearest_in_limits(a, 2.0, lo, hi).unwrap();
        assert!((near_pos - a).abs() < 1e-12);
        // Outside a narrow range: none.
        assert!(nearest_in_limits(2.0, 0.0, -1.0, 1.0).is_none());
        // Joint 2 style range −45…225°: −160° maps to 200°.
        let j2 = nearest_in_limits(
            -160f64.to_radians(),
            0.0,
            -45f64.to_radians(),
            225f64.to_radians(),
        )
        .unwrap();
        assert!((j2 - 200f64.to_radians()).abs() < 1e-12);
    }
}
