//! The focus point (§3.2; see `docs/design.md` §2.7).
//!
//! Edge i (a chord **a**ᵢ → **b**ᵢ of length lᵢ with effective friction μ'ᵢ) has a local
//! frame: x from **a**ᵢ along the chord, y along the in-plane inward direction. The friction
//! cone of slope μ'ᵢ projected back from a focus **f** = (x, y) onto the edge gives the
//! contact segment [x − μ'y, x + μ'y] ∩ [0, l], of size
//!
//! sᵢ(f) = max(0, min(l, x + μ'y) − max(0, x − μ'y))        (y ≥ 0; 0 for y < 0)
//!
//! The stability margin is t* = max_f minᵢ sᵢ(f), in metres.
//!
//! Two methods, selectable by [`FocusMethod`]:
//! * [`focus_point_lp`] — without the outer max(0, ·) the size is the concave
//!   s̃ᵢ = min(l, x + μ'y, l − x + μ'y, 2μ'y), so max_f minᵢ s̃ᵢ over {yᵢ ≥ 0} is **one LP**
//!   in (f, t), solved exactly by a dense simplex (Clarabel as the reference). For t* > 0
//!   it equals the true optimum.
//! * [`focus_point_regions`] — the paper's enumeration of Figure 3: on each edge the four
//!   non-zero regions (2: 2μ'y, 4: x + μ'y, 5: (l − x) + μ'y, 6: l), 4³ = 64 combinations,
//!   each a 3-variable LP solved exactly by enumerating its vertices.
//!
//! Ties (flat optima) are broken by a second stage common to both methods: the focus
//! nearest (Euclidean, so frame-independent) to the centroid of the chord midpoints among
//! the foci with minᵢ s̃ᵢ ≥ t* − tol (in closed form: the nearest point of a polygon).
//!
//! The LPs work in coordinates centred on that centroid and scaled by the largest endpoint
//! distance from it, so tolerances are relative. A box |fₖ| ≤ 4 (scaled) keeps them
//! bounded; it is inactive unless the optimum lies at infinity (all segments full at a
//! far focus), which the equilibrium check later rejects.

// `!(x > 0.0)` is deliberate: it is also true for NaN.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use crate::lp::{Dense3, Problem, maximize3};
use nalgebra::{Matrix3, Point2, Vector2, Vector3};
use serde::{Deserialize, Serialize};
use std::str::FromStr;

/// A contact edge in plane coordinates (see `docs/design.md` §2.6).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactEdge2 {
    /// Chord start **a** (local x = 0).
    pub a: Point2<f64>,
    /// Chord end **b** (local x = l).
    pub b: Point2<f64>,
    /// Unit inward direction (local y), ⟂ **b** − **a**.
    pub inward: Vector2<f64>,
    /// Effective friction μ'.
    pub mu: f64,
}

impl ContactEdge2 {
    /// The edge from `a` to `b`; `inward` is made ⟂ to the chord, on the side of
    /// `inward_hint`.
    pub fn new(a: Point2<f64>, b: Point2<f64>, inward_hint: Vector2<f64>, mu: f64) -> Self {
        let d = b - a;
        let mut inward = Vector2::new(-d.y, d.x).normalize();
        if inward.dot(&inward_hint) < 0.0 {
            inward = -inward;
        }
        Self { a, b, inward, mu }
    }
    /// Chord length l.
    pub fn length(&self) -> f64 {
        (self.b - self.a).norm()
    }
    /// Unit chord direction (local x).
    pub fn direction(&self) -> Vector2<f64> {
        (self.b - self.a).normalize()
    }
    /// Local coordinates (x, y) of a point.
    pub fn local(&self, f: &Point2<f64>) -> (f64, f64) {
        let v = f - self.a;
        (v.dot(&self.direction()), v.dot(&self.inward))
    }
    /// The contact segment [max(0, x − μ'y), min(l, x + μ'y)] in local x, or `None` when
    /// empty or y < 0.
    pub fn segment(&self, f: &Point2<f64>) -> Option<(f64, f64)> {
        let (x, y) = self.local(f);
        if y < 0.0 {
            return None;
        }
        let lo = (x - self.mu * y).max(0.0);
        let hi = (x + self.mu * y).min(self.length());
        (hi > lo).then_some((lo, hi))
    }
    /// Contact segment size sᵢ(f) (Figure 3).
    pub fn segment_size(&self, f: &Point2<f64>) -> f64 {
        self.segment(f).map_or(0.0, |(lo, hi)| hi - lo)
    }
}

/// minᵢ sᵢ(f): the stability margin of focus `f`.
pub fn min_segment(edges: &[ContactEdge2; 3], f: &Point2<f64>) -> f64 {
    edges
        .iter()
        .map(|e| e.segment_size(f))
        .fold(f64::INFINITY, f64::min)
}

/// Which focus-point method to use. Written `"lp"` or `"regions"` (serde, [`FromStr`],
/// [`Display`](std::fmt::Display)).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum FocusMethod {
    /// The single LP (default).
    #[default]
    Lp,
    /// The paper's 64-region enumeration.
    Regions,
}

impl FocusMethod {
    /// Every method, in the order of the allowed names.
    pub const ALL: [FocusMethod; 2] = [FocusMethod::Lp, FocusMethod::Regions];

    /// `"lp"` or `"regions"`.
    pub fn name(self) -> &'static str {
        match self {
            Self::Lp => "lp",
            Self::Regions => "regions",
        }
    }
}

impl std::fmt::Display for FocusMethod {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// A focus-method name other than `"lp"` or `"regions"`.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("must be \"lp\" or \"regions\", got {got:?}")]
pub struct ParseFocusMethodError {
    /// The name given.
    pub got: String,
}

impl FromStr for FocusMethod {
    type Err = ParseFocusMethodError;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Self::ALL
            .into_iter()
            .find(|m| m.name() == s)
            .ok_or_else(|| ParseFocusMethodError { got: s.to_owned() })
    }
}

/// Settings of the focus-point solvers.
#[derive(Debug, Clone, PartialEq)]
pub struct FocusSettings {
    /// Clarabel's gap/feasibility tolerance on the scaled problem (default: 1e-11).
    pub solver_tolerance: f64,
    /// Clarabel iteration limit (default: 100).
    pub max_iter: u32,
    /// Foci within this (relative to the scale) of the optimum count as ties
    /// (default: 1e-9).
    pub tie_tolerance: f64,
}

impl Default for FocusSettings {
    fn default() -> Self {
        Self {
            solver_tolerance: 1e-11,
            max_iter: 100,
            tie_tolerance: 1e-9,
        }
    }
}

impl FocusSettings {
    /// Checks the ranges.
    pub fn validate(&self) -> Result<(), crate::Error> {
        let bad = |field: &str, reason: String| crate::Error::InvalidSetting {
            field: format!("FocusSettings::{field}"),
            reason,
        };
        if !(self.solver_tolerance > 0.0 && self.solver_tolerance <= 1e-4) {
            return Err(bad(
                "solver_tolerance",
                format!("{} not in (0, 1e-4]", self.solver_tolerance),
            ));
        }
        if self.max_iter == 0 {
            return Err(bad("max_iter", "must be ≥ 1".into()));
        }
        if !(self.tie_tolerance > 0.0 && self.tie_tolerance <= 1e-3) {
            return Err(bad(
                "tie_tolerance",
                format!("{} not in (0, 1e-3]", self.tie_tolerance),
            ));
        }
        Ok(())
    }
}

/// Outcome of a focus-point computation.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FocusStatus {
    /// Optimum found with t* > 0.
    Optimal,
    /// The best margin is ≤ 0: no stable grasp in this plane.
    NoPositiveMargin,
    /// The solver did not converge.
    SolverFailed,
}

/// A focus point and its margin.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FocusResult {
    /// Status.
    pub status: FocusStatus,
    /// The focus **f** (plane coordinates), after the tie-break.
    pub focus: Point2<f64>,
    /// minᵢ sᵢ(**f**) evaluated exactly at the returned focus (m).
    pub margin: f64,
    /// The first-stage optimum t* (m; for the LP it may be ≤ 0).
    pub optimum: f64,
}

/// Focus point by the chosen method.
pub fn focus_point(
    edges: &[ContactEdge2; 3],
    method: FocusMethod,
    s: &FocusSettings,
) -> FocusResult {
    match method {
        FocusMethod::Lp => focus_point_lp(edges, s),
        FocusMethod::Regions => focus_point_regions(edges, s),
    }
}

/// Scaled copy of the edges: centre c (centroid of chord midpoints) and scale S.
struct Scaled {
    edges: [ContactEdge2; 3],
    c: Point2<f64>,
    s: f64,
}

fn scale(edges: &[ContactEdge2; 3]) -> Scaled {
    let c = Point2::from(
        edges
            .iter()
            .map(|e| (e.a.coords + e.b.coords) / 2.0)
            .sum::<Vector2<f64>>()
            / 3.0,
    );
    let s = edges
        .iter()
        .flat_map(|e| [(e.a - c).norm(), (e.b - c).norm()])
        .fold(0.0, f64::max)
        .max(1e-300);
    let map = |p: &Point2<f64>| Point2::from((p - c) / s);
    Scaled {
        edges: edges.map(|e| ContactEdge2 {
            a: map(&e.a),
            b: map(&e.b),
            inward: e.inward,
            mu: e.mu,
        }),
        c,
        s,
    }
}

const BOX: f64 = 4.0;

/// An affine function g·f + g0 of the focus.
#[derive(Clone, Copy)]
struct Aff {
    g: Vector2<f64>,
    g0: f64,
}

/// x(f), y(f) and l of a (scaled) edge.
fn xy(e: &ContactEdge2) -> (Aff, Aff, f64) {
    let t = e.direction();
    let u = e.inward;
    (
        Aff {
            g: t,
            g0: -t.dot(&e.a.coords),
        },
        Aff {
            g: u,
            g0: -u.dot(&e.a.coords),
        },
        e.length(),
    )
}

/// The four concave pieces of s̃ = min(l, x + μ'y, l − x + μ'y, 2μ'y), and y.
fn pieces(e: &ContactEdge2) -> ([Aff; 4], Aff) {
    let (x, y, l) = xy(e);
    let m = e.mu;
    (
        [
            Aff {
                g: Vector2::zeros(),
                g0: l,
            },
            Aff {
                g: x.g + y.g * m,
                g0: x.g0 + y.g0 * m,
            },
            Aff {
                g: -x.g + y.g * m,
                g0: l - x.g0 + y.g0 * m,
            },
            Aff {
                g: y.g * (2.0 * m),
                g0: y.g0 * 2.0 * m,
            },
        ],
        y,
    )
}

/// Single LP (see `docs/design.md` §2.7): maximise t over (f, t) with t ≤ each concave
/// piece and yᵢ ≥ 0. (The design's form with uᵢ, wᵢ is the same LP with the min/max split
/// into variables.)
///
/// Solved exactly by a dense simplex on its 3 × 19 dual (no allocation; `lp::maximize3`),
/// re-checked on the data; the rare case it cannot decide (a degenerate final basis) goes
/// to Clarabel ([`focus_point_lp_clarabel`], the reference the tests compare with).
pub fn focus_point_lp(edges: &[ContactEdge2; 3], s: &FocusSettings) -> FocusResult {
    let sc = scale(edges);
    match maximize3([0.0, 0.0, 1.0], &single_lp_rows(&sc)) {
        Dense3::Optimal { z, .. } => finish(
            edges,
            &sc,
            Point2::new(z[col::F1], z[col::F2]),
            z[col::T],
            s,
        ),
        Dense3::Undecided => focus_point_lp_clarabel(edges, s),
    }
}

/// [`focus_point_lp`] with the first stage solved by Clarabel's interior-point method (the
/// reference for the exact dense path).
pub fn focus_point_lp_clarabel(edges: &[ContactEdge2; 3], s: &FocusSettings) -> FocusResult {
    let sc = scale(edges);
    let p = single_lp(&sc);
    let Some(z) = p.solve(s.solver_tolerance, s.max_iter) else {
        return failed(&sc);
    };
    finish(
        edges,
        &sc,
        Point2::new(z[col::F1], z[col::F2]),
        z[col::T],
        s,
    )
}

/// Columns of the two focus problems on scaled edges: the focus f = (F1, F2) and one
/// scalar, the margin t of [`single_lp`] or the radius r ≥ ‖f‖ of [`tie_break`].
mod col {
    /// Focus, first in-plane coordinate.
    pub const F1: usize = 0;
    /// Focus, second in-plane coordinate.
    pub const F2: usize = 1;
    /// [`super::single_lp`]: the margin t (maximised).
    pub const T: usize = 2;
    /// [`super::tie_break_socp`]: the radius r ≥ ‖f‖ (minimised).
    #[cfg(test)]
    pub const R: usize = 2;
    /// Number of columns of either problem.
    #[cfg(test)]
    pub const COUNT: usize = 3;
}

/// Rows of the single LP: 3 edges × (4 pieces + yᵢ ≥ 0) + the 4 box rows.
const SINGLE_LP_ROWS: usize = 19;

/// The single LP on the scaled edges as dense rows `a·(f₁, f₂, t) ≤ b` (see [`single_lp`]).
fn single_lp_rows(sc: &Scaled) -> [([f64; 3], f64); SINGLE_LP_ROWS] {
    let mut rows = [([0.0; 3], 0.0); SINGLE_LP_ROWS];
    let mut k = 0;
    let mut push = |a: [f64; 3], b: f64| {
        rows[k] = (a, b);
        k += 1;
    };
    for e in &sc.edges {
        let (pc, y) = pieces(e);
        for a in pc {
            push([-a.g.x, -a.g.y, 1.0], a.g0);
        }
        push([-y.g.x, -y.g.y, 0.0], y.g0);
    }
    push([1.0, 0.0, 0.0], BOX);
    push([-1.0, 0.0, 0.0], BOX);
    push([0.0, 1.0, 0.0], BOX);
    push([0.0, -1.0, 0.0], BOX);
    rows
}

/// The single LP on the scaled edges: columns [`col`] (f, t), minimise −t; the same rows
/// as the exact path ([`single_lp_rows`]).
fn single_lp(sc: &Scaled) -> Problem {
    let mut p = Problem::from_dense(&single_lp_rows(sc));
    p.set_cost(col::T, -1.0);
    p
}

#[cfg(test)]
fn add_box(p: &mut Problem) {
    for k in [col::F1, col::F2] {
        p.le(vec![(k, 1.0)], BOX);
        p.le(vec![(k, -1.0)], BOX);
    }
}

fn failed(sc: &Scaled) -> FocusResult {
    FocusResult {
        status: FocusStatus::SolverFailed,
        focus: sc.c,
        margin: 0.0,
        optimum: f64::NAN,
    }
}

/// Second stage and un-scaling.
fn finish(
    edges: &[ContactEdge2; 3],
    sc: &Scaled,
    f1: Point2<f64>,
    t_star: f64,
    s: &FocusSettings,
) -> FocusResult {
    let optimum = t_star * sc.s;
    if !(t_star > s.tie_tolerance) {
        let focus = sc.c + f1.coords * sc.s;
        return FocusResult {
            status: FocusStatus::NoPositiveMargin,
            focus,
            margin: min_segment(edges, &focus),
            optimum,
        };
    }
    let f = tie_break(&sc.edges, t_star - s.tie_tolerance).unwrap_or(f1);
    let focus = sc.c + f.coords * sc.s;
    let margin = min_segment(edges, &focus);
    FocusResult {
        status: if margin > 0.0 {
            FocusStatus::Optimal
        } else {
            FocusStatus::NoPositiveMargin
        },
        focus,
        margin,
        optimum,
    }
}

/// Half-planes a·f ≥ b of the foci within `t_lo` of the optimum: every concave piece
/// ≥ `t_lo` (the constant piece l is skipped: t ≤ l holds for t_lo < t*), yᵢ ≥ 0.
fn near_optimal_half_planes(
    edges: &[ContactEdge2; 3],
    t_lo: f64,
) -> ([(Vector2<f64>, f64); 15], usize) {
    let mut out = [(Vector2::zeros(), 0.0); 15];
    let mut k = 0;
    for e in edges {
        let (pc, y) = pieces(e);
        for a in pc {
            if a.g.norm() == 0.0 {
                continue;
            }
            out[k] = (a.g, t_lo - a.g0);
            k += 1;
        }
        out[k] = (y.g, -y.g0);
        k += 1;
    }
    (out, k)
}

/// Nearest focus to the origin (the scaled centroid of the chord midpoints) with every
/// concave piece ≥ `t_lo` and yᵢ ≥ 0, in closed form: the set is a convex polygon (the box
/// clipped by the half-planes, Sutherland–Hodgman); its nearest point to the origin is the
/// origin itself when inside, else the nearest point of one of its edges. `None` when the
/// polygon is empty (round-off at a point optimum): the first-stage focus is kept.
fn tie_break(edges: &[ContactEdge2; 3], t_lo: f64) -> Option<Point2<f64>> {
    const CAP: usize = 4 + 15 + 1;
    let (planes, n) = near_optimal_half_planes(edges, t_lo);
    let planes = &planes[..n];
    if planes.iter().all(|(_, b)| *b <= 0.0) {
        return Some(Point2::origin());
    }
    let mut poly = [Point2::origin(); CAP];
    let mut next = [Point2::origin(); CAP];
    let square = [(-BOX, -BOX), (BOX, -BOX), (BOX, BOX), (-BOX, BOX)];
    for (p, (x, y)) in poly.iter_mut().zip(square) {
        *p = Point2::new(x, y);
    }
    let mut len = 4;
    for (a, b) in planes {
        let side = |p: &Point2<f64>| a.dot(&p.coords) - b;
        let mut out = 0;
        for i in 0..len {
            let (p, q) = (poly[i], poly[(i + 1) % len]);
            let (sp, sq) = (side(&p), side(&q));
            if sp >= 0.0 {
                next[out] = p;
                out += 1;
            }
            if (sp >= 0.0) != (sq >= 0.0) && out < CAP {
                next[out] = p + (q - p) * (sp / (sp - sq));
                out += 1;
            }
        }
        if out == 0 {
            return None;
        }
        std::mem::swap(&mut poly, &mut next);
        len = out.min(CAP);
    }
    let nearest_on = |p: Point2<f64>, q: Point2<f64>| {
        let d = q - p;
        let dd = d.norm_squared();
        let u = if dd > 0.0 {
            (-p.coords.dot(&d) / dd).clamp(0.0, 1.0)
        } else {
            0.0
        };
        p + d * u
    };
    (0..len)
        .map(|i| nearest_on(poly[i], poly[(i + 1) % len]))
        .min_by(|x, y| x.coords.norm_squared().total_cmp(&y.coords.norm_squared()))
}

/// The tie-break as an SOCP in Clarabel (the reference [`tie_break`] is tested against):
/// minimise r s.t. ‖f‖ ≤ r over the same set.
#[cfg(test)]
fn tie_break_socp(edges: &[ContactEdge2; 3], t_lo: f64, s: &FocusSettings) -> Option<Point2<f64>> {
    // Columns [`col`]: (f, r).
    let mut p = Problem::new(col::COUNT);
    p.set_cost(col::R, 1.0);
    let (planes, n) = near_optimal_half_planes(edges, t_lo);
    for (a, b) in &planes[..n] {
        // a·f ≥ b  ⇔  −a·f ≤ −b
        p.le(vec![(col::F1, -a.x), (col::F2, -a.y)], -b);
    }
    add_box(&mut p);
    // (r, f₁, f₂) ∈ SOC: slack = b − A z with A = −I, b = 0.
    p.soc([
        (vec![(col::R, -1.0)], 0.0),
        (vec![(col::F1, -1.0)], 0.0),
        (vec![(col::F2, -1.0)], 0.0),
    ]);
    let z = p.solve(s.solver_tolerance.max(1e-10), s.max_iter)?;
    Some(Point2::new(z[col::F1], z[col::F2]))
}

/// Region of Figure 3 on one edge.
#[derive(Clone, Copy, Debug)]
enum Region {
    /// x − μ'y ≥ 0, x + μ'y ≤ l: size 2μ'y.
    R2,
    /// x − μ'y ≤ 0 ≤ x + μ'y ≤ l: size x + μ'y.
    R4,
    /// 0 ≤ x − μ'y ≤ l ≤ x + μ'y: size (l − x) + μ'y.
    R5,
    /// x − μ'y ≤ 0, x + μ'y ≥ l: size l.
    R6,
}

/// The paper's method (§3.2, Figure 3): maximise minᵢ sᵢ in each of the 4³ = 64
/// combinations of non-zero regions; each region LP (variables f, t) is solved exactly by
/// enumerating the vertices of its feasible polytope (every triple of constraints).
pub fn focus_point_regions(edges: &[ContactEdge2; 3], s: &FocusSettings) -> FocusResult {
    let sc = scale(edges);
    match regions_scaled(&sc) {
        Some((t, f)) => finish(edges, &sc, f, t, s),
        // Every region empty: all sizes are 0 everywhere.
        None => FocusResult {
            status: FocusStatus::NoPositiveMargin,
            focus: sc.c,
            margin: 0.0,
            optimum: 0.0,
        },
    }
}

/// First stage of [`focus_point_regions`] alone (no tie-break): the best t over the 64
/// regions and a focus attaining it, in plane units; `None` when every region is empty.
pub fn regions_optimum(edges: &[ContactEdge2; 3]) -> Option<(f64, Point2<f64>)> {
    let sc = scale(edges);
    regions_scaled(&sc).map(|(t, f)| (t * sc.s, sc.c + f.coords * sc.s))
}

/// The 64 region LPs on the scaled edges: (t, f) scaled.
fn regions_scaled(sc: &Scaled) -> Option<(f64, Point2<f64>)> {
    const R: [Region; 4] = [Region::R2, Region::R4, Region::R5, Region::R6];
    // Rows a·(f₁, f₂, t) ≤ b.
    let mut rows: Vec<(Vector3<f64>, f64)> = Vec::with_capacity(20);
    let mut best: Option<(f64, Point2<f64>)> = None;
    let row = |g: Vector2<f64>, gt: f64, b: f64| (Vector3::new(g.x, g.y, gt), b);
    for r0 in R {
        for r1 in R {
            for r2 in R {
                rows.clear();
                for (e, r) in sc.edges.iter().zip([r0, r1, r2]) {
                    let (x, y, l) = xy(e);
                    let m = e.mu;
                    // p = x − μ'y, q = x + μ'y (affine in f).
                    let pp = Aff {
                        g: x.g - y.g * m,
                        g0: x.g0 - y.g0 * m,
                    };
                    let qq = Aff {
                        g: x.g + y.g * m,
                        g0: x.g0 + y.g0 * m,
                    };
                    // "g(f) ≤ c" → g·f ≤ c − g0; "t ≤ h(f)" → t − h·f ≤ h0.
                    let le = |a: Aff, c: f64| row(a.g, 0.0, c - a.g0);
                    let ge = |a: Aff, c: f64| row(-a.g, 0.0, a.g0 - c);
                    let tle = |h: Aff| row(-h.g, 1.0, h.g0);
                    match r {
                        Region::R2 => {
                            rows.push(ge(pp, 0.0));
                            rows.push(le(qq, l));
                            rows.push(tle(Aff {
                                g: y.g * (2.0 * m),
                                g0: 2.0 * m * y.g0,
                            }));
                        }
                        Region::R4 => {
                            rows.push(le(pp, 0.0));
                            rows.push(ge(qq, 0.0));
                            rows.push(le(qq, l));
                            rows.push(tle(qq));
                        }
                        Region::R5 => {
                            rows.push(ge(pp, 0.0));
                            rows.push(le(pp, l));
                            rows.push(ge(qq, l));
                            rows.push(tle(Aff {
                                g: -pp.g,
                                g0: l - pp.g0,
                            }));
                        }
                        Region::R6 => {
                            rows.push(le(pp, 0.0));
                            rows.push(ge(qq, l));
                            rows.push(row(Vector2::zeros(), 1.0, l));
                        }
                    }
                }
                for k in 0..2 {
                    let mut g = Vector2::zeros();
                    g[k] = 1.0;
                    rows.push(row(g, 0.0, BOX));
                    rows.push(row(-g, 0.0, BOX));
                }
                if let Some((t, f)) = best_vertex(&rows)
                    && best.is_none_or(|(bt, _)| t > bt)
                {
                    best = Some((t, f));
                }
            }
        }
    }
    best
}

/// Maximum of t over the polytope {a·z ≤ b} by vertex enumeration; `None` when empty.
fn best_vertex(rows: &[(Vector3<f64>, f64)]) -> Option<(f64, Point2<f64>)> {
    let n = rows.len();
    let mut best: Option<(f64, Point2<f64>)> = None;
    for i in 0..n {
        for j in i + 1..n {
            for k in j + 1..n {
                let m = Matrix3::from_rows(&[
                    rows[i].0.transpose(),
                    rows[j].0.transpose(),
                    rows[k].0.transpose(),
                ]);
                let Some(lu) = m.try_inverse() else { continue };
                let z = lu * Vector3::new(rows[i].1, rows[j].1, rows[k].1);
                if !z.iter().all(|v| v.is_finite()) {
                    continue;
                }
                let ok = rows
                    .iter()
                    .all(|(a, b)| a.dot(&z) <= b + 1e-11 * (1.0 + b.abs()));
                if ok && best.is_none_or(|(bt, _)| z.z > bt) {
                    best = Some((z.z, Point2::new(z.x, z.y)));
                }
            }
        }
    }
    best
}

/// Reference: the best focus on a dense `n × n` grid over the square of half-width
/// `2·S` around the centroid of the chord midpoints (S: largest endpoint distance from
/// it). Returns (focus, minᵢ sᵢ) — a check for the solvers, accurate to the grid spacing.
pub fn focus_point_grid(edges: &[ContactEdge2; 3], n: usize) -> (Point2<f64>, f64) {
    let sc = scale(edges);
    let half = 2.0 * sc.s;
    let mut best = (sc.c, f64::NEG_INFINITY);
    let n = n.max(2);
    for i in 0..n {
        for j in 0..n {
            let f = Point2::new(
                sc.c.x - half + 2.0 * half * i as f64 / (n - 1) as f64,
                sc.c.y - half + 2.0 * half * j as f64 / (n - 1) as f64,
            );
            let v = min_segment(edges, &f);
            if v > best.1 {
                best = (f, v);
            }
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng, rngs::StdRng};

    /// A random configuration: three chords on lines around the origin, inward toward it.
    pub(crate) fn random_edges(rng: &mut StdRng) -> [ContactEdge2; 3] {
        let base: f64 = rng.random_range(0.0..std::f64::consts::TAU);
        std::array::from_fn(|i| {
            let ang = base + i as f64 * 2.1 + rng.random_range(-0.6..0.6);
            let nrm = Vector2::new(ang.cos(), ang.sin()); // outward
            let dist = rng.random_range(0.3..1.5);
            let along = Vector2::new(-nrm.y, nrm.x);
            let c = Point2::from(nrm * dist) + along * rng.random_range(-0.8..0.8);
            let half = rng.random_range(0.05..1.2);
            ContactEdge2::new(
                c - along * half,
                c + along * half,
                -nrm,
                rng.random_range(0.05..1.2),
            )
        })
    }

    /// The exact dense path against Clarabel on 10⁴ random triples: the same first-stage
    /// optimum t* to 1e-9 relative, and almost every case decided without Clarabel.
    #[test]
    fn exact_focus_lp_matches_clarabel_on_10_000_triples() {
        let mut rng = StdRng::seed_from_u64(2026);
        let s = FocusSettings::default();
        let (mut undecided, mut positive) = (0, 0);
        for case in 0..10_000 {
            let e = random_edges(&mut rng);
            let sc = scale(&e);
            let reference = single_lp(&sc)
                .solve(s.solver_tolerance, s.max_iter)
                .expect("Clarabel solves the focus LP")[col::T];
            match maximize3([0.0, 0.0, 1.0], &single_lp_rows(&sc)) {
                Dense3::Optimal { z, value, .. } => {
                    assert_eq!(value, z[col::T]);
                    assert!(
                        (value - reference).abs() <= 1e-9 * reference.abs().max(1e-3),
                        "case {case}: exact {value} Clarabel {reference}"
                    );
                    positive += usize::from(value > 0.0);
                }
                Dense3::Undecided => undecided += 1,
            }
            // After the tie-break both foci lie in the set within the tie tolerance of the
            // optimum, so their margins agree to that (relative to the problem's scale).
            let (a, b) = (focus_point_lp(&e, &s), focus_point_lp_clarabel(&e, &s));
            assert_eq!(a.status, b.status, "case {case}");
            assert!(
                (a.margin - b.margin).abs() <= 2.0 * s.tie_tolerance * sc.s,
                "case {case}: margins {} vs {}",
                a.margin,
                b.margin
            );
        }
        assert!(undecided <= 10, "{undecided} of 10 000 undecided");
        assert!(positive > 3000, "only {positive} positive optima");
    }

    /// Nearest point to the origin of {a·f ≥ b} ∩ box by enumeration: the origin, the
    /// projections onto every line and every pairwise intersection, the feasible ones.
    fn nearest_by_enumeration(planes: &[(Vector2<f64>, f64)]) -> Point2<f64> {
        let mut all: Vec<(Vector2<f64>, f64)> = planes.to_vec();
        for (x, y) in [(1.0, 0.0), (-1.0, 0.0), (0.0, 1.0), (0.0, -1.0)] {
            all.push((Vector2::new(x, y), -BOX));
        }
        let feasible = |p: &Point2<f64>| all.iter().all(|(a, b)| a.dot(&p.coords) >= b - 1e-12);
        let mut candidates = vec![Point2::origin()];
        for (i, (a, b)) in all.iter().enumerate() {
            candidates.push(Point2::from(a * (b / a.norm_squared())));
            for (c, d) in &all[i + 1..] {
                let det = a.x * c.y - a.y * c.x;
                if det.abs() > 1e-14 {
                    candidates.push(Point2::new(
                        (b * c.y - a.y * d) / det,
                        (a.x * d - b * c.x) / det,
                    ));
                }
            }
        }
        candidates
            .into_iter()
            .filter(feasible)
            .min_by(|p, q| p.coords.norm_squared().total_cmp(&q.coords.norm_squared()))
            .expect("a feasible candidate")
    }

    /// The closed-form tie-break solves the SOCP's problem (nearest near-optimal focus to the
    /// centroid), including flat optima: its point is in the set, as near as the exact
    /// enumeration's (to 1e-12), and agrees with Clarabel's SOCP to the SOCP's accuracy.
    #[test]
    fn closed_form_tie_break_matches_the_socp() {
        let mut rng = StdRng::seed_from_u64(99);
        let s = FocusSettings::default();
        let mut compared = 0;
        for case in 0..2000 {
            let e = random_edges(&mut rng);
            let sc = scale(&e);
            let Dense3::Optimal { value, .. } = maximize3([0.0, 0.0, 1.0], &single_lp_rows(&sc))
            else {
                continue;
            };
            if !(value > 1e-6) {
                continue;
            }
            // A looser level than the default makes the near-optimal set a real polygon.
            for t_lo in [value - s.tie_tolerance, value * 0.9] {
                let exact = tie_break(&sc.edges, t_lo).expect("non-empty below the optimum");
                let socp = tie_break_socp(&sc.edges, t_lo, &s).expect("SOCP solves");
                let (planes, n) = near_optimal_half_planes(&sc.edges, t_lo);
                for (a, b) in &planes[..n] {
                    assert!(
                        a.dot(&exact.coords) >= b - 1e-12,
                        "case {case}: the closed-form focus leaves the set"
                    );
                }
                let brute = nearest_by_enumeration(&planes[..n]);
                assert!(
                    (exact.coords.norm() - brute.coords.norm()).abs() <= 1e-12,
                    "case {case}: closed form {exact} enumeration {brute}"
                );
                // The SOCP's answer is only as exact as its tolerances: within 1e-11 of the
                // set it can sit ~1e-8 nearer at an acute corner.
                assert!(
                    exact.coords.norm() <= socp.coords.norm() + 1e-6,
                    "case {case}: closed form {exact} farther than SOCP {socp}"
                );
                assert!(
                    (exact - socp).norm() <= 1e-4,
                    "case {case}: closed form {exact} SOCP {socp}"
                );
                compared += 1;
            }
        }
        assert!(compared > 1000, "only {compared} comparisons");
    }

    #[test]
    fn lp_and_regions_agree_on_random_configurations() {
        let mut rng = StdRng::seed_from_u64(7);
        let s = FocusSettings::default();
        let mut positive = 0;
        for case in 0..1000 {
            let e = random_edges(&mut rng);
            let a = focus_point_lp(&e, &s);
            let b = focus_point_regions(&e, &s);
            assert_ne!(a.status, FocusStatus::SolverFailed, "case {case}");
            let (ta, tb) = (a.optimum.max(0.0), b.optimum.max(0.0));
            let scale = ta.abs().max(tb.abs());
            if scale > 1e-12 {
                positive += 1;
            }
            assert!(
                (ta - tb).abs() <= 1e-9 * scale + 1e-14,
                "case {case}: lp {ta} regions {tb} diff {:e}",
                (ta - tb) / scale
            );
        }
        assert!(
            positive > 300,
            "only {positive} cases with a positive margin"
        );
    }

    #[test]
    fn dual_simplex_bound_matches_the_clarabel_optimum() {
        let mut rng = StdRng::seed_from_u64(23);
        let s = FocusSettings::default();
        for case in 0..300 {
            let e = random_edges(&mut rng);
            let p = single_lp(&scale(&e));
            let bound = p.max_upper_bound().expect("bound");
            let z = p.solve(s.solver_tolerance, s.max_iter).expect("solved");
            let regions = focus_point_regions(&e, &s).optimum / scale(&e).s;
            // Clarabel's t is feasible, so ≤ the bound; all three agree to tolerance.
            assert!(
                z[col::T] <= bound + 1e-9,
                "case {case}: lp {} > bound {bound}",
                z[col::T]
            );
            assert!(
                (z[col::T] - bound).abs() <= 1e-8,
                "case {case}: {} vs {bound}",
                z[col::T]
            );
            if regions > 0.0 {
                assert!(
                    (regions - bound).abs() <= 1e-8,
                    "case {case}: regions {regions} vs {bound}"
                );
            }
        }
    }

    #[test]
    fn both_methods_agree_with_a_dense_grid_search() {
        let mut rng = StdRng::seed_from_u64(11);
        let s = FocusSettings::default();
        let n = 301;
        let mut checked = 0;
        for case in 0..60 {
            let e = random_edges(&mut rng);
            let (_, grid) = focus_point_grid(&e, n);
            let sc = scale(&e);
            // Grid spacing h; minᵢ sᵢ is Lipschitz with L = max(√(1 + μ'²), 2μ').
            let h = 4.0 * sc.s / (n - 1) as f64;
            let lip = e
                .iter()
                .map(|x| (1.0 + x.mu * x.mu).sqrt().max(2.0 * x.mu))
                .fold(0.0, f64::max);
            for r in [focus_point_lp(&e, &s), focus_point_regions(&e, &s)] {
                let t = r.optimum.max(0.0);
                // The grid never beats the optimum, and comes within L·h/√2 of it.
                assert!(
                    grid <= t + 1e-9 * sc.s,
                    "case {case}: grid {grid} > optimum {t}"
                );
                assert!(
                    grid >= t - lip * h / 2f64.sqrt() - 1e-12,
                    "case {case}: grid {grid} ≪ optimum {t}"
                );
                // The returned focus achieves the optimum (after the tie-break).
                if r.status == FocusStatus::Optimal {
                    assert!(
                        (r.margin - t).abs() <= 1e-8 * sc.s,
                        "case {case}: {} vs {t}",
                        r.margin
                    );
                    checked += 1;
                }
            }
        }
        assert!(checked > 30);
    }
}
