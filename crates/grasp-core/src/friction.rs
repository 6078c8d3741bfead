//! Effective coefficient of friction of a contact edge (§3.1.1, eq. 1; `docs/design.md` §2.2).

// `!(x > 0.0)` is deliberate: it is also true for NaN.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use nalgebra::Vector3;

/// Effective friction of the contact edge cut by a grasp plane with unit normal `m` from
/// a face with outward unit normal `n`, eq. (1):
///
/// μ' = √(μ² − tan²θ) / sec θ = cos θ · √(μ² − tan²θ),   θ = asin |m·n|,
///
/// and 0 when tan θ ≥ μ (no valid contact: the plane slices the friction cone outside).
/// Derivation: a force a·u + b·t in the plane (t along the edge, u the in-plane inward
/// direction at angle θ from −n) has normal component a cos θ and tangential part
/// √(b² + a² sin²θ); it is in the 3-D cone iff b² ≤ a²(μ² cos²θ − sin²θ).
pub fn effective_friction(m: &Vector3<f64>, n: &Vector3<f64>, mu: f64) -> f64 {
    let s = m.dot(n).abs().min(1.0);
    // cos²θ·(μ² − tan²θ) = μ² cos²θ − sin²θ
    let r = mu * mu * (1.0 - s * s) - s * s;
    if r > 0.0 { r.sqrt() } else { 0.0 }
}

/// sin(atan μ) = μ / √(1 + μ²): the value of |m·n| at which μ' reaches 0.
pub fn critical_sine(mu: f64) -> f64 {
    mu / (1.0 + mu * mu).sqrt()
}
