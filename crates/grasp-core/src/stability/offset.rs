//! The plane offset (§3.1.2, see `docs/design.md` §2.5) and the focus there, for one
//! orientation: the offset LP for convex faces ([`offset_lp`], with the LP's columns in
//! [`col`]), the regions method's breakpoint search ([`regions_offset`]), the sampled
//! search for non-convex faces ([`offset_search`]) and the common second stage
//! ([`second_stage`]: a unique optimum as it is, else ties broken toward the middle by
//! [`offset_tie_break`]).

// `!(x > 0.0)` is deliberate: it is also true for NaN.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use super::outcome::NoGraspReason;
use super::settings::StabilitySettings;
use super::triple_geometry::Triple;
use crate::focus::{
    ContactEdge2, FocusMethod, FocusResult, FocusStatus, focus_point, regions_optimum,
};
use crate::lp::{
    DENSE_MAX_ROWS, Dense, DenseRows, Problem, maximize, min_linear_plus_norm, solve_square,
};
use crate::plane::{PlaneFrame, edge_frame, polygon_chords};
use arrayvec::ArrayVec;
use nalgebra::{Point2, Vector2, Vector3};

/// Columns (variables) of the offset LP of [`offset_lp`], in scaled coordinates
/// x' = (x − p0)/S: the focus f = (F1, F2), the offset d, the margin t, and per face i the
/// upper and lower segment ends Uᵢ, Wᵢ; the tie-break of [`offset_tie_break`] adds two.
pub(super) mod col {
    /// Focus, first in-plane coordinate.
    pub const F1: usize = 0;
    /// Focus, second in-plane coordinate.
    pub const F2: usize = 1;
    /// Plane offset d.
    pub const D: usize = 2;
    /// Margin t (maximised).
    pub const T: usize = 3;
    /// Uᵢ: upper end of the segment of face `i` (0, 1, 2).
    pub const fn u(i: usize) -> usize {
        4 + i
    }
    /// Wᵢ: lower end of the segment of face `i` (0, 1, 2).
    pub const fn w(i: usize) -> usize {
        7 + i
    }
    /// Number of columns of the offset LP.
    pub const COUNT: usize = 10;
    /// Tie-break: e ≥ |d − d_mid|.
    pub const OFFSET_DEVIATION: usize = 10;
    /// Tie-break: r ≥ ‖f‖.
    pub const FOCUS_NORM: usize = 11;
    /// Number of columns of the tie-break SOCP.
    pub const TIE_BREAK_COUNT: usize = 12;
}

/// The focus at one offset d and the contact edges it was found for.
pub(super) struct AtOffset {
    /// The focus result (status, focus, margin).
    pub(super) focus: FocusResult,
    /// The contact edges of the three faces (plane coordinates).
    pub(super) edges: [ContactEdge2; 3],
    /// An optimal basis of the offset LP with the segment ends eliminated, when its first
    /// stage was solved that way: a hint for the orientation bounds of the triple's other
    /// orientations ([`BoundLp::dual_bound`]).
    pub(super) basis: Option<LpBasis>,
}

/// An optimal basis (row indices, N = 4) of the offset LP with the segment ends eliminated
/// ([`eliminate_segment_ends`]).
pub(super) type LpBasis = [usize; 4];

/// The offset d and the focus there, for orientation `frame.normal` with effective
/// frictions `mu_eff` and offset interval `interval`: on convex faces the offset LP
/// ([`offset_lp`]) or the regions method's breakpoint search ([`regions_offset`]), which
/// optimise d exactly; otherwise the sampled search [`offset_search`] and the best chord
/// combination there ([`focus_at`]).
pub(super) fn offset_and_focus(
    tr: &Triple,
    frame: &PlaneFrame,
    mu_eff: &[f64; 3],
    interval: (f64, f64),
    s: &StabilitySettings,
) -> Result<(f64, AtOffset), NoGraspReason> {
    if tr.contact_polys.iter().any(|p| p.is_empty()) {
        // A face narrower than twice the edge margin leaves no room for a contact.
        return Err(NoGraspReason::NonPositiveMargin { margin: 0.0 });
    }
    let all_convex = tr.faces.iter().all(|&f| tr.poly.faces()[f].convex);
    if !all_convex {
        let d = offset_search(tr, frame, mu_eff, interval, s);
        let at = focus_at(tr, frame, mu_eff, d, s).ok_or(NoGraspReason::PlaneMissesFaces)?;
        return Ok((d, at));
    }
    let (d, t, f, basis) = match s.method {
        FocusMethod::Lp => offset_lp(tr, frame, mu_eff, interval, s),
        FocusMethod::Regions => regions_offset(tr, frame, mu_eff, interval, s),
    }
    .ok_or(NoGraspReason::SolverFailed)?;
    if !(t > s.min_margin * tr.scale) {
        return Err(NoGraspReason::NonPositiveMargin { margin: t.max(0.0) });
    }
    // Convex faces: one chord each.
    let ch = chords_at(tr, frame, mu_eff, d).ok_or(NoGraspReason::PlaneMissesFaces)?;
    let edges = [ch[0][0], ch[1][0], ch[2][0]];
    let margin = crate::focus::min_segment(&edges, &f);
    let status = if margin > 0.0 {
        FocusStatus::Optimal
    } else {
        FocusStatus::NoPositiveMargin
    };
    let focus = FocusResult {
        status,
        focus: f,
        margin,
        optimum: t,
    };
    Ok((
        d,
        AtOffset {
            focus,
            edges,
            basis,
        },
    ))
}

/// The contact edges (plane coordinates) of the three faces at offset d: one list of
/// chords per face (several on non-convex faces); `None` when a face is missed.
fn chords_at(
    tr: &Triple,
    frame: &PlaneFrame,
    mu_eff: &[f64; 3],
    d: f64,
) -> Option<[Vec<ContactEdge2>; 3]> {
    let m = frame.normal;
    let mut chords: [Vec<ContactEdge2>; 3] = Default::default();
    for i in 0..3 {
        let (_, u) = edge_frame(&m, &tr.normals[i])?;
        let hint = Vector2::new(frame.e1.dot(&u), frame.e2.dot(&u));
        let n = tr.normals[i];
        chords[i] = polygon_chords(&tr.contact_polys[i], &n, &m, d, 1e-12 * tr.scale)
            .into_iter()
            .filter_map(|c| shrink_chord(c, &tr.contact_polys[i], &tr.edge_margins[i]))
            .map(|[a, b]| {
                ContactEdge2::new(frame.to_plane(&a), frame.to_plane(&b), hint, mu_eff[i])
            })
            .collect();
        if chords[i].is_empty() {
            return None;
        }
    }
    Some(chords)
}

/// A chord `[a, b]` of a non-convex face's contact polygon `pts` shrunk at each end by
/// the margin of the polygon edge that end lies on (`margins[j]` for edge j, as
/// [`super::edge_margin_across`] gives; at a vertex the larger of its two edges');
/// `None` when nothing is left. Convex faces' chords come from the inset polygon
/// (`margins` empty) and stay as they are.
fn shrink_chord(
    [a, b]: [nalgebra::Point3<f64>; 2],
    pts: &[nalgebra::Point3<f64>],
    margins: &[f64],
) -> Option<[nalgebra::Point3<f64>; 2]> {
    if margins.len() != pts.len() {
        return Some([a, b]);
    }
    let (ea, eb) = (end_margin(&a, pts, margins), end_margin(&b, pts, margins));
    if !(ea > 0.0 || eb > 0.0) {
        return Some([a, b]);
    }
    let v = b - a;
    let len = v.norm();
    (len > ea + eb).then(|| {
        let u = v / len;
        [a + u * ea, b - u * eb]
    })
}

/// The margin of the edge of polygon `pts` nearest to the chord end `p` (ends lie on an
/// edge; within round-off of two edges, i.e. at a vertex, the larger margin).
fn end_margin(p: &nalgebra::Point3<f64>, pts: &[nalgebra::Point3<f64>], margins: &[f64]) -> f64 {
    let k = pts.len();
    let dist = |j: usize| {
        let (u, w) = (pts[j], pts[(j + 1) % k]);
        let d = w - u;
        let t = ((p - u).dot(&d) / d.norm_squared()).clamp(0.0, 1.0);
        let q = u + d * if t.is_finite() { t } else { 0.0 };
        (p - q).norm()
    };
    let d: Vec<f64> = (0..k).map(dist).collect();
    let dmin = d.iter().copied().fold(f64::INFINITY, f64::min);
    let scale = pts.iter().map(|q| (q - pts[0]).norm()).fold(0.0, f64::max);
    let tol = dmin + 1e-9 * scale;
    (0..k)
        .filter(|&j| d[j] <= tol)
        .map(|j| margins[j])
        .fold(f64::NEG_INFINITY, f64::max)
}

/// The best focus at offset d over all chord combinations of the three faces (several
/// on non-convex faces); `None` when a face is missed.
fn focus_at(
    tr: &Triple,
    frame: &PlaneFrame,
    mu_eff: &[f64; 3],
    d: f64,
    s: &StabilitySettings,
) -> Option<AtOffset> {
    let chords = chords_at(tr, frame, mu_eff, d)?;
    let mut best: Option<AtOffset> = None;
    for e0 in &chords[0] {
        for e1 in &chords[1] {
            for e2 in &chords[2] {
                let edges = [*e0, *e1, *e2];
                let r = focus_point(&edges, s.method, &s.focus);
                let key = |r: &FocusResult| {
                    if r.status == FocusStatus::SolverFailed {
                        f64::NEG_INFINITY
                    } else {
                        r.margin
                    }
                };
                if best
                    .as_ref()
                    .is_none_or(|b| key(&r) > key(&b.focus) * (1.0 + 1e-12) + 1e-300)
                {
                    best = Some(AtOffset {
                        focus: r,
                        edges,
                        basis: None,
                    });
                }
            }
        }
    }
    best
}

/// Offset LP (§3.1.2; the "neater" variant of `docs/design.md` §2.5) for three convex
/// faces: the offset d is a further variable. In absolute chord coordinates
/// X = **t**ᵢ·p, the face slice at height d is [loᵢ(d), hiᵢ(d)] with hiᵢ concave and loᵢ
/// convex piecewise-linear (pieces: the polygon edges, in face coordinates
/// (η, τ) = (**m**·v, **t**ᵢ·v)), so
///   max t  s.t.  t ≤ Uᵢ − Wᵢ,  Uᵢ ≤ hiᵢ(d),  Uᵢ ≤ Xᵢ + μ'yᵢ,  Wᵢ ≥ loᵢ(d),  Wᵢ ≥ Xᵢ − μ'yᵢ,
///                yᵢ ≥ 0,  d ∈ [d_lo, d_hi]
/// is one LP in (f, d, t, U, W) (columns [`col`]); yᵢ(f, d) = **u**ᵢ·f + (hᵢ − d cᵢ)/ρᵢ
/// with cᵢ = **m**·**n**ᵢ, ρᵢ = √(1 − cᵢ²). It is solved exactly by the dense dual
/// simplex ([`maximize`]; Clarabel when that cannot decide), then the common second stage
/// ([`second_stage`]) keeps a unique optimum or picks, among optimal offsets, the one
/// nearest the middle of the interval. Returns (d, t*, focus) in world units.
fn offset_lp(
    tr: &Triple,
    frame: &PlaneFrame,
    mu_eff: &[f64; 3],
    interval: (f64, f64),
    s: &StabilitySettings,
) -> Option<OffsetChoice> {
    offset_lp_with(tr, frame, mu_eff, interval, s, FirstStage::Exact)
}

/// How the first stage of the offset LP is solved.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum FirstStage {
    /// The dense dual simplex ([`maximize`]); Clarabel when it cannot decide.
    Exact,
    /// Clarabel's interior-point method (the reference of the exact path).
    #[cfg_attr(not(test), allow(dead_code))]
    Clarabel,
}

/// A first-stage optimum of the offset LP (scaled): t*, one optimal (d, f), whether
/// that (d, f) is the only optimal one (`None`: not decided by the first stage), and the
/// reduced LP's optimal basis when it was solved that way.
struct FirstOptimum {
    t: f64,
    d: f64,
    f: Vector2<f64>,
    unique: Option<bool>,
    basis: Option<LpBasis>,
}

/// An optimal basis of the first stage on the reduced rows and its vertex in the reduced
/// columns (F1, F2, D, T): the warm start of [`exact_tie_break`].
type TieStart = (LpBasis, [f64; 4]);

impl FirstOptimum {
    /// The [`TieStart`] of this optimum, when it was solved on the reduced rows.
    fn tie_start(&self) -> Option<TieStart> {
        self.basis
            .map(|b| (b, [self.f.x, self.f.y, self.d, self.t]))
    }
}

/// The offset chosen by [`offset_lp`] or [`regions_offset`]: (d, t*, focus) in world
/// units and the first stage's [`LpBasis`] when it has one.
type OffsetChoice = (f64, f64, Point2<f64>, Option<LpBasis>);

/// [`offset_lp`] with the first stage solved by `how`, then [`second_stage`].
fn offset_lp_with(
    tr: &Triple,
    frame: &PlaneFrame,
    mu_eff: &[f64; 3],
    interval: (f64, f64),
    s: &StabilitySettings,
    how: FirstStage,
) -> Option<OffsetChoice> {
    let mut rows = OffsetRows::default();
    let lp = OffsetLp::new(tr, frame, mu_eff, interval, &mut rows)?;
    let exact = match (how, lp.dense.rows()) {
        (FirstStage::Exact, Some(rows)) => exact_first_stage(rows),
        _ => None,
    };
    let first = match exact {
        Some(first) => first,
        None => {
            let mut p1 = lp.problem()?;
            p1.set_cost(col::T, -1.0);
            let z = p1.solve(s.focus.solver_tolerance, s.focus.max_iter)?;
            FirstOptimum {
                t: z[col::T],
                d: z[col::D],
                f: Vector2::new(z[col::F1], z[col::F2]),
                unique: Some(false),
                basis: None,
            }
        }
    };
    second_stage(&lp, first, s)
}

/// The offset LP of one orientation: its rows (built once, [`offset_lp_rows`]) and the
/// scaling of its coordinates.
struct OffsetLp<'a> {
    tr: &'a Triple<'a>,
    frame: &'a PlaneFrame,
    mu_eff: &'a [f64; 3],
    interval: (f64, f64),
    /// The dense rows, in storage the caller owns (filled in place: the fixed-size row
    /// buffer is never moved).
    dense: &'a OffsetRows,
    /// m·p0: the offset of the scaled origin.
    h0: f64,
    /// The scaled offset interval.
    d_range: (f64, f64),
}

impl<'a> OffsetLp<'a> {
    fn new(
        tr: &'a Triple<'a>,
        frame: &'a PlaneFrame,
        mu_eff: &'a [f64; 3],
        interval: (f64, f64),
        dense: &'a mut OffsetRows,
    ) -> Option<Self> {
        dense.clear();
        offset_lp_rows(tr, frame, mu_eff, interval, &mut |a, b| dense.push(a, b))?;
        Some(Self {
            tr,
            frame,
            mu_eff,
            interval,
            dense,
            h0: frame.normal.dot(&tr.p0.coords),
            d_range: scaled_interval(tr, frame, interval),
        })
    }
    /// The rows as a Clarabel problem (no cost).
    fn problem(&self) -> Option<Problem> {
        match self.dense.rows() {
            Some(rows) => Some(Problem::from_dense(rows)),
            None => offset_lp_base(self.tr, self.frame, self.mu_eff, self.interval),
        }
    }
}

/// Stage 2, common to both focus methods: from a first-stage optimum (scaled), the
/// chosen (d, f) in world units as (d, t*, focus), t* being the method's own. It starts
/// from the exact dense-simplex optimum of the offset LP: the LP method's own, and for
/// the regions method (whose first stage is a search resolving d to 1e-10 of the scale)
/// the dense solve's, provided the two t* agree to the tie tolerance — so both methods
/// break ties alike and the regions search stays an independent check of t*. When that optimum's (d, f)
/// is unique, decided exactly from the optimal basis ([`optimum_is_unique`]), the tie
/// set is that point to round-off and it is the answer; otherwise the tie-break
/// [`offset_tie_break`] picks among the ties.
fn second_stage(
    lp: &OffsetLp,
    mut first: FirstOptimum,
    s: &StabilitySettings,
) -> Option<OffsetChoice> {
    let (tr, sc, h0) = (lp.tr, lp.tr.scale, lp.h0);
    let (dlo, dhi) = lp.d_range;
    let t_own = first.t;
    if first.unique.is_none()
        && let Some(exact) = lp.dense.rows().and_then(exact_first_stage)
        && (exact.t - t_own).abs() <= s.focus.tie_tolerance
    {
        first = exact;
    }
    let t_star = first.t;
    let f0 = lp.frame.to_plane(&tr.p0);
    let (d, f) = if first.unique == Some(true) {
        (first.d, first.f)
    } else {
        let margin_at = |d: f64, f: Vector2<f64>| {
            exact_margin(tr, lp.frame, lp.mu_eff, h0 + sc * d, &(f0 + f * sc)) / sc
        };
        let start = first.tie_start();
        offset_tie_break(lp, t_star, (first.d, first.f), start, margin_at, s)?
    };
    Some((
        h0 + sc * d.clamp(dlo, dhi),
        t_own * sc,
        f0 + f * sc,
        first.basis,
    ))
}

/// The offset LP's first stage by the dense simplex; `None` when it cannot decide. Only
/// (t*, d, f) are read, so it solves the LP with the segment ends eliminated
/// ([`eliminate_segment_ends`]: 4 columns, the same optimal set projected onto (f, d, t),
/// so the same t* and the same answer to "is (f, d) unique"), else the 10 columns.
fn exact_first_stage(rows: &[([f64; col::COUNT], f64)]) -> Option<FirstOptimum> {
    let mut reduced = DenseRows::default();
    if eliminate_segment_ends(rows, &mut reduced)
        && let Some(r) = reduced.rows()
        && let Dense::Optimal { z, basis, y, .. } = maximize([0.0, 0.0, 0.0, 1.0], r)
    {
        // The reduced columns are (F1, F2, D, T) = the first four of `col`.
        return Some(FirstOptimum {
            t: z[col::T],
            d: z[col::D],
            f: Vector2::new(z[col::F1], z[col::F2]),
            unique: Some(optimum_is_unique(r, &basis, &y)),
            basis: Some(basis),
        });
    }
    let mut c = [0.0; col::COUNT];
    c[col::T] = 1.0;
    match maximize(c, rows) {
        Dense::Optimal { z, basis, y, .. } => Some(FirstOptimum {
            t: z[col::T],
            d: z[col::D],
            f: Vector2::new(z[col::F1], z[col::F2]),
            unique: Some(optimum_is_unique(rows, &basis, &y)),
            basis: None,
        }),
        Dense::Undecided => None,
    }
}

/// The offset LP's optimum t* (scaled) of [`BoundLp::optimum`].
pub(super) enum OffsetOptimum {
    /// t* by the dense simplex.
    Value(f64),
    /// The rows do not fit the dense solver or it cannot decide.
    Undecided,
}

/// The offset LP of one orientation as the orientation bound reads it (scaled
/// coordinates, on the stack): the rows of [`offset_lp_rows`] and, when they reduce, the
/// same LP with the segment ends eliminated ([`eliminate_segment_ends`]: 4 columns
/// instead of 10, the same optimum t*).
#[derive(Default)]
pub(super) struct BoundLp {
    full: OffsetRows,
    reduced: DenseRows<4>,
    /// Whether `reduced` holds the reduced rows.
    reduces: bool,
    /// max(|d_lo|, |d_hi|) of the scaled offset interval: |D| ≤ this at every feasible
    /// point (the LP has both rows).
    d_abs: f64,
}

impl BoundLp {
    /// Fills in the rows for orientation `frame.normal` (in place: the buffers are a few
    /// KB, not moved); `None` when a face is parallel to the plane (no rows).
    pub(super) fn fill(
        &mut self,
        tr: &Triple,
        frame: &PlaneFrame,
        mu_eff: &[f64; 3],
        interval: (f64, f64),
    ) -> Option<()> {
        self.full.clear();
        offset_lp_rows(tr, frame, mu_eff, interval, &mut |a, b| {
            self.full.push(a, b)
        })?;
        self.reduces = match self.full.rows() {
            Some(rows) => eliminate_segment_ends(rows, &mut self.reduced),
            None => false,
        };
        let (dlo, dhi) = scaled_interval(tr, frame, interval);
        self.d_abs = dlo.abs().max(dhi.abs());
        Some(())
    }

    fn reduced_rows(&self) -> Option<&[([f64; 4], f64)]> {
        if self.reduces {
            self.reduced.rows()
        } else {
            None
        }
    }

    /// t* by the dense simplex (no allocation), and the reduced LP's optimal basis when
    /// it was solved that way: the reduced rows, else the full rows.
    pub(super) fn optimum(&self) -> (OffsetOptimum, Option<LpBasis>) {
        const T: [f64; 4] = [0.0, 0.0, 0.0, 1.0];
        if let Some(r) = self.reduced_rows()
            && let Dense::Optimal { value, basis, .. } = maximize(T, r)
        {
            return (OffsetOptimum::Value(value), Some(basis));
        }
        let Some(rows) = self.full.rows() else {
            return (OffsetOptimum::Undecided, None);
        };
        let mut c = [0.0; col::COUNT];
        c[col::T] = 1.0;
        match maximize(c, rows) {
            Dense::Optimal { value, .. } => (OffsetOptimum::Value(value), None),
            Dense::Undecided => (OffsetOptimum::Undecided, None),
        }
    }

    /// An upper bound on t* (scaled) from a basis `basis` of the reduced rows that need
    /// not be optimal, or even feasible, here — typically the optimal basis of another
    /// orientation of the same triple — without solving the LP. With A_B, b_B the basis
    /// rows and y the solution of A_Bᵀy = e_T: when y ≥ 0 (dual feasible), weak duality
    /// gives, for every feasible x = (f, d, t), t = yᵀA_B x − rᵀx ≤ yᵀb_B − rᵀx, where
    /// r = A_Bᵀy − e_T is the solve's round-off; |rᵀx| is bounded by |r_T||t| plus the
    /// box rows |fₖ| ≤ [`FOCUS_BOX`] and |d| ≤ `d_abs`, so
    /// t ≤ u/(1 ∓ |r_T|) with u = yᵀb_B + |r_F|·4 + |r_D|·d_abs (− for u ≥ 0).
    /// Entries of y in [−10⁻⁹ max|y|, 0) (a degenerate basis) are set to 0 first; r is
    /// computed after that, so the bound stays valid. `None` when y has a negative entry
    /// beyond that, the basis is singular or out of range, or the rows did not reduce.
    pub(super) fn dual_bound(&self, basis: &LpBasis) -> Option<f64> {
        let rows = self.reduced_rows()?;
        if basis.iter().any(|&k| k >= rows.len()) {
            return None;
        }
        let a_bt: [[f64; 4]; 4] =
            std::array::from_fn(|c| std::array::from_fn(|r| rows[basis[r]].0[c]));
        let mut y = solve_square(a_bt, [0.0, 0.0, 0.0, 1.0])?;
        // A degenerate basis has multipliers that are 0 up to round-off: clamped to 0 (the
        // residual r below accounts for the change, so the bound stays valid).
        let y_max = y.iter().fold(0.0, |m: f64, v| m.max(v.abs()));
        for v in &mut y {
            if *v < 0.0 && *v >= -1e-9 * y_max {
                *v = 0.0;
            }
        }
        if !y.iter().all(|&v| v >= 0.0) {
            return None;
        }
        let resid = |c: usize| {
            let e = if c == col::T { 1.0 } else { 0.0 };
            ((0..4).map(|r| a_bt[c][r] * y[r]).sum::<f64>() - e).abs()
        };
        let u = (0..4).map(|r| y[r] * rows[basis[r]].1).sum::<f64>()
            + (resid(col::F1) + resid(col::F2)) * FOCUS_BOX
            + resid(col::D) * self.d_abs;
        let r_t = resid(col::T);
        if !(r_t < 0.5) || !u.is_finite() {
            return None;
        }
        Some(if u >= 0.0 {
            u / (1.0 - r_t)
        } else {
            u / (1.0 + r_t)
        })
    }
}

/// The offset LP's rows in the columns (F1, F2, D, T) only, the segment ends Uᵢ, Wᵢ
/// eliminated by Fourier–Motzkin: each face's row t − Uᵢ + Wᵢ ≤ 0 plus one upper bound
/// Uᵢ + g·x ≤ b and one lower bound −Wᵢ + h·x ≤ c gives t + (g + h)·x ≤ b + c, for
/// every pair (exact: given such x and t, Uᵢ = the least upper bound and Wᵢ = the
/// greatest lower bound are feasible). Written into `out` (in place: no copy of the
/// buffer); `false` when the rows are not of that form (a coefficient other than ±1 on
/// Uᵢ or Wᵢ) or the pairs do not fit a [`DenseRows`].
fn eliminate_segment_ends(rows: &[([f64; col::COUNT], f64)], out: &mut DenseRows<4>) -> bool {
    const KEEP: [usize; 4] = [col::F1, col::F2, col::D, col::T];
    out.clear();
    // One pass: the rows free of every Uᵢ, Wᵢ go straight out; per face, the row indices
    // of its t row and of its upper (Uᵢ coefficient 1) and lower (Wᵢ coefficient −1)
    // bounds, in row order (so the pairs come out in the order of a nested scan).
    let mut t_row: [Option<usize>; 3] = [None; 3];
    let mut upper: [ArrayVec<usize, DENSE_MAX_ROWS>; 3] = Default::default();
    let mut lower: [ArrayVec<usize, DENSE_MAX_ROWS>; 3] = Default::default();
    for (j, (a, b)) in rows.iter().enumerate() {
        let mut free = true;
        for i in 0..3 {
            let pushed = match (a[col::u(i)], a[col::w(i)]) {
                (0.0, 0.0) => continue,
                (1.0, 0.0) => upper[i].try_push(j).is_ok(),
                (0.0, -1.0) => lower[i].try_push(j).is_ok(),
                (-1.0, 1.0) if t_row[i].is_none() => {
                    t_row[i] = Some(j);
                    true
                }
                _ => false,
            };
            if !pushed {
                return false;
            }
            free = false;
        }
        if free {
            out.push(KEEP.map(|k| a[k]), *b);
        }
    }
    for i in 0..3 {
        let Some(t) = t_row[i] else {
            return false;
        };
        let (ta, tb) = &rows[t];
        for &p in &upper[i] {
            let (pa, pb) = &rows[p];
            for &q in &lower[i] {
                let (qa, qb) = &rows[q];
                out.push(KEEP.map(|k| ta[k] + pa[k] + qa[k]), tb + pb + qb);
            }
        }
    }
    out.rows().is_some()
}

/// Dual multipliers at most this fraction of the largest count as zero in
/// [`optimum_is_unique`] (so a near-flat optimum still goes to the tie-break).
const ZERO_MULTIPLIER: f64 = 1e-6;

/// Whether the optimal basis (active rows `basis`, multipliers `y`) proves that (f, d) is
/// the same at every optimum. Every optimum satisfies the rows with yᵣ > 0 with equality
/// (complementary slackness), and those solutions form the vertex plus the span of the
/// columns r of A_B⁻¹ with yᵣ = 0; (f, d) is unique when none of these moves f or d.
/// A sufficient test: `false` sends the problem to the tie-break.
fn optimum_is_unique<const N: usize>(
    rows: &[([f64; N], f64)],
    basis: &[usize; N],
    y: &[f64; N],
) -> bool {
    let y_max = y.iter().copied().fold(0.0, f64::max);
    if !(y_max > 0.0) {
        return false;
    }
    if y.iter().all(|&v| v > ZERO_MULTIPLIER * y_max) {
        return true;
    }
    let a_b: [[f64; N]; N] = std::array::from_fn(|r| rows[basis[r]].0);
    (0..N)
        .filter(|&r| !(y[r] > ZERO_MULTIPLIER * y_max))
        .all(|r| {
            // v = A_B⁻¹ eᵣ: the direction that loosens row r alone.
            let mut e = [0.0; N];
            e[r] = 1.0;
            let Some(v) = solve_square(a_b, e) else {
                return false;
            };
            let moved = [col::F1, col::F2, col::D]
                .iter()
                .map(|&k| v[k].abs())
                .fold(0.0, f64::max);
            let size = v.iter().fold(0.0, |m: f64, x| m.max(x.abs()));
            moved <= 1e-9 * size
        })
}

/// Dense rows of the offset LP (columns [`col`]).
type OffsetRows = DenseRows<{ col::COUNT }>;

/// A dense row of the offset LP from `(column, coefficient)` pairs.
fn dense_row(entries: &[(usize, f64)]) -> [f64; col::COUNT] {
    let mut a = [0.0; col::COUNT];
    for &(k, v) in entries {
        a[k] += v;
    }
    a
}

/// The constraints of the offset LP of [`offset_lp`] (no cost) as a Clarabel problem, in
/// coordinates scaled by the triple's reference point and scale; `None` when a face is
/// parallel to the plane. The rows are those of [`offset_lp_rows`].
pub(super) fn offset_lp_base(
    tr: &Triple,
    frame: &PlaneFrame,
    mu_eff: &[f64; 3],
    interval: (f64, f64),
) -> Option<Problem> {
    let mut base = Problem::new(col::COUNT);
    offset_lp_rows(tr, frame, mu_eff, interval, &mut |a, b| {
        let sparse = (0..col::COUNT)
            .filter(|&k| a[k] != 0.0)
            .map(|k| (k, a[k]))
            .collect();
        base.le(sparse, b);
    })?;
    Some(base)
}

/// The rows `a·z ≤ b` of the offset LP of [`offset_lp`] (columns [`col`]), each handed
/// to `push`, in coordinates scaled by the triple's reference point and scale; `None`
/// when a face is parallel to the plane. The one place these rows are built: the exact
/// solver, Clarabel, the tie-break and the orientation bound all read them.
fn offset_lp_rows(
    tr: &Triple,
    frame: &PlaneFrame,
    mu_eff: &[f64; 3],
    interval: (f64, f64),
    push: &mut impl FnMut([f64; col::COUNT], f64),
) -> Option<()> {
    let (dlo, dhi) = scaled_interval(tr, frame, interval);
    for (i, &mu) in mu_eff.iter().enumerate() {
        add_face_rows(push, tr, frame, i, mu)?;
    }
    push(dense_row(&[(col::D, 1.0)]), dhi);
    push(dense_row(&[(col::D, -1.0)]), -dlo);
    for k in [col::F1, col::F2] {
        push(dense_row(&[(k, 1.0)]), FOCUS_BOX);
        push(dense_row(&[(k, -1.0)]), FOCUS_BOX);
    }
    Some(())
}

/// The offset interval in the LP's scaled coordinates x' = (x − p0)/S:
/// d' = (d − **m**·p0)/S.
fn scaled_interval(tr: &Triple, frame: &PlaneFrame, interval: (f64, f64)) -> (f64, f64) {
    let h0 = frame.normal.dot(&tr.p0.coords);
    ((interval.0 - h0) / tr.scale, (interval.1 - h0) / tr.scale)
}

/// Bound on each scaled focus coordinate |fₖ| of the offset LP (the faces lie within 1).
const FOCUS_BOX: f64 = 4.0;

/// The rows of face `i` in the offset LP: t ≤ Uᵢ − Wᵢ, the friction-cone bounds
/// Uᵢ ≤ Xᵢ + μ'yᵢ and Wᵢ ≥ Xᵢ − μ'yᵢ, yᵢ ≥ 0, and the slice bounds
/// ([`add_slice_rows`]); `None` when the face is parallel to the plane.
fn add_face_rows(
    push: &mut impl FnMut([f64; col::COUNT], f64),
    tr: &Triple,
    frame: &PlaneFrame,
    i: usize,
    mu: f64,
) -> Option<()> {
    let m = frame.normal;
    let n = tr.normals[i];
    let face = &tr.poly.faces()[tr.faces[i]];
    let (t, u) = edge_frame(&m, &n)?;
    let c = m.dot(&n);
    let rho = (1.0 - c * c).sqrt();
    let h = n.dot(&(face.centroid - tr.p0)) / tr.scale;
    let (t2, u2) = (
        Vector2::new(frame.e1.dot(&t), frame.e2.dot(&t)),
        Vector2::new(frame.e1.dot(&u), frame.e2.dot(&u)),
    );
    let (ui, wi) = (col::u(i), col::w(i));
    push(dense_row(&[(col::T, 1.0), (ui, -1.0), (wi, 1.0)]), 0.0);
    // Uᵢ − t₂·f − μ'u₂·f + μ'(c/ρ) d ≤ μ'h/ρ
    push(
        dense_row(&[
            (ui, 1.0),
            (col::F1, -t2.x - mu * u2.x),
            (col::F2, -t2.y - mu * u2.y),
            (col::D, mu * c / rho),
        ]),
        mu * h / rho,
    );
    // t₂·f − μ'u₂·f + μ'(c/ρ) d − Wᵢ ≤ μ'h/ρ
    push(
        dense_row(&[
            (wi, -1.0),
            (col::F1, t2.x - mu * u2.x),
            (col::F2, t2.y - mu * u2.y),
            (col::D, mu * c / rho),
        ]),
        mu * h / rho,
    );
    // −u₂·f + (c/ρ) d ≤ h/ρ   (yᵢ ≥ 0)
    push(
        dense_row(&[(col::F1, -u2.x), (col::F2, -u2.y), (col::D, c / rho)]),
        h / rho,
    );
    add_slice_rows(push, tr, &m, &t, i);
    Some(())
}

/// The slice bounds Wᵢ ≥ loᵢ(d), Uᵢ ≤ hiᵢ(d) of face `i` (chord direction **t**): one row
/// per polygon edge not parallel to the plane, the edge's line τ = α + βη in face
/// coordinates (η, τ) = (**m**·v, **t**·v); the polygon's signed area gives its
/// orientation, hence which edges bound from below.
fn add_slice_rows(
    push: &mut impl FnMut([f64; col::COUNT], f64),
    tr: &Triple,
    m: &Vector3<f64>,
    t: &Vector3<f64>,
    i: usize,
) {
    let (ui, wi) = (col::u(i), col::w(i));
    let poly = &tr.contact_polys[i];
    let k = poly.len();
    let at = |j: usize| {
        let q = (poly[j % k] - tr.p0) / tr.scale;
        (m.dot(&q), t.dot(&q))
    };
    let area: f64 = (0..k)
        .map(|j| {
            let (a, b) = (at(j), at(j + 1));
            a.0 * b.1 - b.0 * a.1
        })
        .sum();
    for j in 0..k {
        let (a, b) = (at(j), at(j + 1));
        let de = b.0 - a.0;
        if de.abs() <= 1e-9 {
            continue; // parallel to the plane: bounded by its neighbours and the d range
        }
        let beta = (b.1 - a.1) / de;
        let alpha = a.1 - beta * a.0;
        // Counter-clockwise in (η, τ): edges with η increasing bound from below.
        if (de > 0.0) == (area > 0.0) {
            push(dense_row(&[(wi, -1.0), (col::D, beta)]), -alpha); // Wᵢ ≥ α + βd
        } else {
            push(dense_row(&[(ui, 1.0), (col::D, -beta)]), alpha); // Uᵢ ≤ α + βd
        }
    }
}

/// The margin minᵢ sᵢ(f) (world units) recomputed from the face polygons' chords at
/// offset d (convex faces: one chord each); 0 when the plane misses a face.
fn exact_margin(
    tr: &Triple,
    frame: &PlaneFrame,
    mu_eff: &[f64; 3],
    d: f64,
    f: &Point2<f64>,
) -> f64 {
    chords_at(tr, frame, mu_eff, d).map_or(0.0, |c| {
        crate::focus::min_segment(&[c[0][0], c[1][0], c[2][0]], f)
    })
}

/// Ties of the offset tie-break are capped at this fraction of the optimum t*, so the
/// margin it gives up is never more than 1e-10 of the optimum (and so of the best margin
/// over foci at the chosen offset, which is ≤ t*), whatever the object's scale.
const TIE_RELATIVE: f64 = 1e-10;

/// Stage 2 of the offset problem, common to both focus methods (as the focus tie-break
/// of [`crate::focus`] is): given the first-stage optimum `t_star` (scaled) and one
/// optimal (d, f), pick among (f, d) with t ≥ t* − tol, tol = min(tie tolerance,
/// [`TIE_RELATIVE`] · t*), the minimiser of
/// [`TIE_OFFSET_WEIGHT`]·|d − d_mid| + ‖f − f₀‖, f₀ = the projection of the faces' mean
/// centroid p0 (the scaled origin): exactly by [`exact_tie_break`] (the dense simplex;
/// 10⁴ random non-unique problems agree with Clarabel, see the tests), else, when that
/// cannot decide, as one Clarabel SOCP ([`clarabel_tie_break`]). Euclidean
/// and offset terms are frame-independent, so the answer moves rigidly with the object;
/// the weight makes the offset tie ("ties go to the middle", see `docs/design.md` §2.5)
/// dominate. The answer is checked with `margin_at(d, f)` (scaled margin recomputed from
/// the face polygons): when round-off lost more than 2·tol, the given (d, f) is kept
/// instead. Falls back to the given (d, f) when t* ≤ the tie tolerance or the solver
/// fails; `None` only when the LP's rows cannot be built. `start`: the warm start of
/// [`exact_tie_break`].
fn offset_tie_break(
    lp: &OffsetLp,
    t_star: f64,
    first: (f64, Vector2<f64>),
    start: Option<TieStart>,
    margin_at: impl Fn(f64, Vector2<f64>) -> f64,
    s: &StabilitySettings,
) -> Option<(f64, Vector2<f64>)> {
    if !(t_star > s.focus.tie_tolerance) {
        return Some(first);
    }
    let tol = s.focus.tie_tolerance.min(TIE_RELATIVE * t_star);
    let (dlo, dhi) = lp.d_range;
    let mid = 0.5 * (dlo + dhi);
    let exact = lp
        .dense
        .rows()
        .and_then(|rows| exact_tie_break(rows, t_star - tol, mid, start));
    let second = match exact {
        Some(second) => Some(second),
        None => clarabel_tie_break(
            lp.problem()?,
            t_star - tol,
            mid,
            (s.focus.solver_tolerance.max(1e-10), s.focus.max_iter),
        ),
    };
    let Some(second) = second else {
        return Some(first);
    };
    let lost = |(d, f): (f64, Vector2<f64>)| t_star - margin_at(d.clamp(dlo, dhi), f);
    Some(if lost(second) > 2.0 * tol && lost(first) < lost(second) {
        first
    } else {
        second
    })
}

/// Columns of [`exact_tie_break`]'s LP: the offset LP's, then e ≥ |d − d_mid|.
const TIE_EXACT_COUNT: usize = col::COUNT + 1;

/// The tie-break of [`offset_tie_break`] solved exactly: min w·e + ‖f‖ over the offset
/// LP's rows with t ≥ `t_min` and e ≥ |d − `mid`| (w = [`TIE_OFFSET_WEIGHT`]), by
/// [`min_linear_plus_norm`] (dense simplex only). Returns (d, f) scaled; `None` when it
/// cannot decide.
///
/// Only (d, f) are read, so the segment ends are eliminated first
/// ([`eliminate_segment_ends`]; the feasible (f, d, t) are the same): 5 columns
/// (F1, F2, D, T, e) instead of 11, the 11 as they are when the elimination does not fit.
///
/// `start`: an optimal basis of the first stage on the reduced rows and its vertex. That
/// vertex, with e = |d − mid|, is a vertex of the tie-break's LP
/// (t ≥ `t_min`; the basis plus the active e row): [`min_linear_plus_norm`] starts there.
fn exact_tie_break(
    rows: &[([f64; col::COUNT], f64)],
    t_min: f64,
    mid: f64,
    start: Option<TieStart>,
) -> Option<(f64, Vector2<f64>)> {
    let mut reduced = DenseRows::default();
    if eliminate_segment_ends(rows, &mut reduced)
        && let Some(r) = reduced.rows()
        && let Some(answer) = tie_break_over(r, t_min, mid, start.as_ref())
    {
        return Some(answer);
    }
    tie_break_over(rows, t_min, mid, None)
}

/// [`exact_tie_break`] over rows in M columns whose first four are (F1, F2, D, T): an
/// extra column e ≥ |d − `mid`|, t ≥ `t_min`, min w·e + ‖f‖; `start` (used only when the
/// rows are the reduced ones, M = 4) a vertex of `rows`.
fn tie_break_over<const M: usize>(
    rows: &[([f64; M], f64)],
    t_min: f64,
    mid: f64,
    start: Option<&TieStart>,
) -> Option<(f64, Vector2<f64>)> {
    // N = M + 1 columns: const generic arithmetic is not stable, so both sizes are listed.
    match M {
        4 => tie_break_with::<M, 5>(rows, t_min, mid, start),
        col::COUNT => tie_break_with::<M, TIE_EXACT_COUNT>(rows, t_min, mid, start),
        _ => None,
    }
}

/// [`tie_break_over`] with N = M + 1.
fn tie_break_with<const M: usize, const N: usize>(
    rows: &[([f64; M], f64)],
    t_min: f64,
    mid: f64,
    start: Option<&TieStart>,
) -> Option<(f64, Vector2<f64>)> {
    if N != M + 1 {
        return None;
    }
    // The start vertex (zero beyond its (F1, F2, D, T), e = |d − mid|) and its basis: its
    // rows, then the e row active there, d − e ≤ mid when d ≥ mid, else −d − e ≤ −mid
    // (rows m + 1 and m + 2 below). Only for the reduced rows (M = 4).
    let m = rows.len();
    let guess = start.filter(|_| M == 4).map(|(b, x)| {
        let (mut g, mut z) = ([0; N], [0.0; N]);
        g[..4].copy_from_slice(b);
        z[..4].copy_from_slice(x);
        let d = x[col::D];
        g[M] = if d >= mid { m + 1 } else { m + 2 };
        z[M] = (d - mid).abs();
        (g, z)
    });
    let e = M;
    let mut tie = DenseRows::<N>::default();
    let widen = |entries: &[(usize, f64)]| {
        let mut a = [0.0; N];
        for &(k, v) in entries {
            a[k] += v;
        }
        a
    };
    for (a, b) in rows {
        let mut wide = [0.0; N];
        wide[..M].copy_from_slice(a);
        tie.push(wide, *b);
    }
    tie.push(widen(&[(col::T, -1.0)]), -t_min);
    tie.push(widen(&[(col::D, 1.0), (e, -1.0)]), mid);
    tie.push(widen(&[(col::D, -1.0), (e, -1.0)]), -mid);
    let mut c = [0.0; N];
    c[e] = TIE_OFFSET_WEIGHT;
    let z = min_linear_plus_norm(
        c,
        [col::F1, col::F2],
        tie.rows()?,
        guess.as_ref().map(|(g, z)| (g, *z)),
    )?;
    Some((z[col::D], Vector2::new(z[col::F1], z[col::F2])))
}

/// The tie-break of [`offset_tie_break`] as one Clarabel SOCP over `base` (the offset LP's
/// rows) with t ≥ `t_min`, to Clarabel's tolerance `tol`: the reference of
/// [`exact_tie_break`]. Returns (d, f) scaled.
fn clarabel_tie_break(
    base: Problem,
    t_min: f64,
    mid: f64,
    (tol, max_iter): (f64, u32),
) -> Option<(f64, Vector2<f64>)> {
    let (e, r) = (col::OFFSET_DEVIATION, col::FOCUS_NORM);
    let mut p2 = base;
    p2.grow(col::TIE_BREAK_COUNT);
    p2.le(vec![(col::T, -1.0)], -t_min);
    // e ≥ |d − d_mid|
    p2.le(vec![(col::D, 1.0), (e, -1.0)], mid);
    p2.le(vec![(col::D, -1.0), (e, -1.0)], -mid);
    // r ≥ ‖f‖
    p2.soc([
        (vec![(r, -1.0)], 0.0),
        (vec![(col::F1, -1.0)], 0.0),
        (vec![(col::F2, -1.0)], 0.0),
    ]);
    p2.set_cost(e, TIE_OFFSET_WEIGHT);
    p2.set_cost(r, 1.0);
    let z2 = p2.solve(tol, max_iter)?;
    Some((z2[col::D], Vector2::new(z2[col::F1], z2[col::F2])))
}

/// Weight of |d − d_mid| against ‖f − f₀‖ in the cost of [`offset_tie_break`].
const TIE_OFFSET_WEIGHT: f64 = 10.0;

/// The offset for [`FocusMethod::Regions`] on convex faces: the margin
/// v(d) = max_f minᵢ sᵢ(f, d) is maximised over d with the paper's 64-region method
/// ([`crate::focus::focus_point_regions`]) evaluating v at each d.
///
/// Between breakpoints (the heights **m**·v of the three faces' vertices) every chord end
/// moves linearly in d, so each region LP is a parametric LP whose right-hand side is
/// affine in d, and v is concave piecewise-linear there. Across breakpoints it stays
/// concave for convex faces: the slice [loᵢ(d), hiᵢ(d)] has hiᵢ concave and loᵢ convex
/// (see [`offset_lp`]), so s̃ᵢ(f, d) is jointly concave in (f, d) and so is its max over f.
/// Hence: evaluate v at the breakpoints, and golden-section search the (at most two)
/// breakpoint intervals next to the best one down to a width of 1e-10 × the object's
/// scale — the true maximum, to round-off. The offset tie-break is then the common
/// second stage ([`offset_tie_break`]), so both methods pick the same (f, d) among ties.
/// Returns (d, t*, f) in world units like [`offset_lp`].
fn regions_offset(
    tr: &Triple,
    frame: &PlaneFrame,
    mu_eff: &[f64; 3],
    interval: (f64, f64),
    s: &StabilitySettings,
) -> Option<OffsetChoice> {
    let (lo, hi) = interval;
    let m = frame.normal;
    // v(d) by the regions' first stage (convex faces: one chord each); −∞ off the faces.
    let mut value = |d: f64| -> (f64, Point2<f64>) {
        chords_at(tr, frame, mu_eff, d)
            .and_then(|c| regions_optimum(&[c[0][0], c[1][0], c[2][0]]))
            .map_or((f64::NEG_INFINITY, frame.to_plane(&tr.p0)), |(t, f)| {
                (t.max(0.0), f)
            })
    };
    let mut bps: Vec<f64> = tr
        .contact_polys
        .iter()
        .flat_map(|poly| poly.iter().map(|p| m.dot(&p.coords)))
        .filter(|&h| h > lo && h < hi)
        .chain([lo, hi])
        .collect();
    bps.sort_by(f64::total_cmp);
    bps.dedup_by(|a, b| (*a - *b).abs() <= 1e-14 * tr.scale);
    let vals: Vec<(f64, Point2<f64>)> = bps.iter().map(|&d| value(d)).collect();
    let kb = (0..bps.len()).max_by(|&a, &b| vals[a].0.total_cmp(&vals[b].0))?;
    let mut best = (vals[kb].0, bps[kb], vals[kb].1);
    // The maximum of a concave v lies in an interval adjacent to the best breakpoint.
    for (a, b) in [(kb.wrapping_sub(1), kb), (kb, kb + 1)] {
        if a >= bps.len() || b >= bps.len() {
            continue;
        }
        // Width 1e-10 × scale, or round-off of d for an object far from the origin.
        let tol = (1e-10 * tr.scale).max(1e-15 * lo.abs().max(hi.abs()));
        let probes = golden_section_max(&mut value, |v| v.0, bps[a], bps[b], tol, 200);
        for (x, v) in probes {
            if v.0 > best.0 {
                best = (v.0, x, v.1);
            }
        }
    }
    let (t, d, f) = best;
    if !t.is_finite() {
        return None;
    }
    // Scaled coordinates of the common stage 2.
    let mut rows = OffsetRows::default();
    let lp = OffsetLp::new(tr, frame, mu_eff, interval, &mut rows)?;
    let (sc, h0, f0) = (tr.scale, lp.h0, frame.to_plane(&tr.p0));
    let first = FirstOptimum {
        t: t / sc,
        d: (d - h0) / sc,
        f: (f - f0) / sc,
        unique: None,
        basis: None,
    };
    second_stage(&lp, first, s)
}

/// 1-D offset search: samples plus golden-section refinement of the best bracket; ties
/// go to the sample nearest the middle of the interval.
fn offset_search(
    tr: &Triple,
    frame: &PlaneFrame,
    mu_eff: &[f64; 3],
    interval: (f64, f64),
    s: &StabilitySettings,
) -> f64 {
    let (lo, hi) = interval;
    let n = s.offset_samples;
    let mut value =
        |d: f64| focus_at(tr, frame, mu_eff, d, s).map_or(f64::NEG_INFINITY, |a| a.focus.margin);
    // Interior samples plus the middle of the interval (where ties go).
    let mut ds: Vec<f64> = (0..n)
        .map(|k| lo + (k as f64 + 0.5) / n as f64 * (hi - lo))
        .collect();
    ds.push(0.5 * (lo + hi));
    ds.sort_by(f64::total_cmp);
    let n = ds.len();
    let vs: Vec<f64> = ds.iter().map(|&d| value(d)).collect();
    let vmax = vs.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let mid = 0.5 * (lo + hi);
    let tol = s.focus.tie_tolerance * tr.scale;
    let kbest = (0..n)
        .filter(|&k| vs[k] >= vmax - tol)
        .min_by(|&a, &b| (ds[a] - mid).abs().total_cmp(&(ds[b] - mid).abs()))
        .unwrap_or(n / 2);
    let (a, b) = (
        if kbest == 0 { lo } else { ds[kbest - 1] },
        if kbest + 1 == n { hi } else { ds[kbest + 1] },
    );
    let [(x1, f1), (x2, f2)] = golden_section_max(&mut value, |v| *v, a, b, 0.0, 30);
    let (dr, vr) = if f1 >= f2 { (x1, f1) } else { (x2, f2) };
    if vr > vs[kbest] + tol { dr } else { ds[kbest] }
}

/// Golden-section search for the maximum of a unimodal `value` on [a, b]: at most
/// `max_iter` shrink steps, stopping once the bracket is no wider than `tol`. Returns the
/// two final probes `(x, value(x))`; `key` reads the number to maximise from a value.
fn golden_section_max<T, F, K>(
    value: &mut F,
    key: K,
    mut a: f64,
    mut b: f64,
    tol: f64,
    max_iter: usize,
) -> [(f64, T); 2]
where
    F: FnMut(f64) -> T,
    K: Fn(&T) -> f64,
    T: Copy,
{
    let g = 0.5 * (5f64.sqrt() - 1.0);
    let (mut x1, mut x2) = (b - g * (b - a), a + g * (b - a));
    let (mut v1, mut v2) = (value(x1), value(x2));
    for _ in 0..max_iter {
        if b - a <= tol {
            break;
        }
        if key(&v1) >= key(&v2) {
            b = x2;
            x2 = x1;
            v2 = v1;
            x1 = b - g * (b - a);
            v1 = value(x1);
        } else {
            a = x1;
            x1 = x2;
            v1 = v2;
            x2 = a + g * (b - a);
            v2 = value(x2);
        }
    }
    [(x1, v1), (x2, v2)]
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plane::offset_interval;
    use crate::stability::orientation::candidates;
    use crate::stability::test_shapes::random_hull;
    use crate::stability::triple_geometry::effective_mus;
    use rand::{Rng, SeedableRng, rngs::StdRng};

    /// One random offset-LP problem of [`for_random_offset_lps`].
    #[derive(Clone, Copy)]
    struct RandomLp<'a> {
        tr: &'a Triple<'a>,
        frame: &'a PlaneFrame,
        mu_eff: &'a [f64; 3],
        interval: (f64, f64),
        lp: &'a OffsetLp<'a>,
    }

    /// Random (triple, orientation) offset LPs: random hulls from `hull_seed` + 1 on, 40
    /// face triples and μ ∈ [0.2, 1.2) per hull drawn from `rng_seed`, every candidate
    /// orientation with an offset interval and an LP; each is handed to `visit` until it
    /// has counted `cases` of them (`visit` says whether it counted this one).
    fn for_random_offset_lps(
        rng_seed: u64,
        hull_seed: u64,
        cases: usize,
        mut visit: impl FnMut(&RandomLp) -> bool,
    ) {
        let s = StabilitySettings::default().without_quality();
        let mut rng = StdRng::seed_from_u64(rng_seed);
        let (mut counted, mut seed) = (0, hull_seed);
        while counted < cases {
            seed += 1;
            let poly = random_hull(seed);
            let nf = poly.face_count();
            for _ in 0..40 {
                let mut f = [0; 3];
                while f[0] == f[1] || f[1] == f[2] || f[0] == f[2] {
                    f = std::array::from_fn(|_| rng.random_range(0..nf));
                }
                let mu = rng.random_range(0.2..1.2);
                let tr = Triple::new(&poly, f, mu, &s).unwrap();
                for c in candidates(&tr, &s) {
                    let frame = PlaneFrame::new(&c.normal);
                    let (Ok(mu_eff), Some(interval)) = (
                        effective_mus(&tr, &c.normal),
                        offset_interval(&poly, &tr.faces, &c.normal),
                    ) else {
                        continue;
                    };
                    let mut rows = OffsetRows::default();
                    let Some(lp) = OffsetLp::new(&tr, &frame, &mu_eff, interval, &mut rows) else {
                        continue;
                    };
                    let problem = RandomLp {
                        tr: &tr,
                        frame: &frame,
                        mu_eff: &mu_eff,
                        interval,
                        lp: &lp,
                    };
                    counted += usize::from(visit(&problem));
                }
            }
        }
    }

    /// A chord of a non-convex face's region is pulled in at each end by the margin of
    /// the edge that end lies on (the larger one at a vertex); too short, it is gone; a
    /// convex face's chord (no margins) is kept as it is.
    #[test]
    fn chords_shrink_by_the_margin_of_each_ends_edge() {
        use nalgebra::Point3;
        let sq = [
            Point3::new(0.0, 0.0, 0.0),
            Point3::new(1.0, 0.0, 0.0),
            Point3::new(1.0, 1.0, 0.0),
            Point3::new(0.0, 1.0, 0.0),
        ];
        let margins = [0.1, 0.2, 0.3, 0.4];
        let chord = [Point3::new(0.0, 0.5, 0.0), Point3::new(1.0, 0.5, 0.0)];
        let [a, b] = shrink_chord(chord, &sq, &margins).unwrap();
        assert!((a.x - 0.4).abs() < 1e-15 && (b.x - 0.8).abs() < 1e-15);
        let diagonal = [sq[0], sq[2]];
        let [a, _] = shrink_chord(diagonal, &sq, &margins).unwrap();
        // At vertex 0 (edges 3 and 0) the larger margin 0.4 applies.
        assert!(((a - sq[0]).norm() - 0.4).abs() < 1e-15);
        let wide = [0.6; 4];
        assert!(shrink_chord(chord, &sq, &wide).is_none());
        assert_eq!(shrink_chord(chord, &sq, &[]), Some(chord));
    }

    /// The exact offset LP against its Clarabel reference on 10⁴ random (triple,
    /// orientation) problems of random hulls: first-stage optima to 1e-9 (relative; for
    /// optima near 0, to 1e-11 of the triple's scale, Clarabel's accuracy), and the
    /// margins at the chosen (d, f) equal to the same tolerance.
    #[test]
    fn exact_offset_lp_matches_clarabel_on_random_triples() {
        let s = StabilitySettings::default().without_quality();
        let (mut cases, mut undecided, mut unique, mut positive) = (0, 0, 0, 0);
        for_random_offset_lps(15, 100, 10_000, |p| {
            let RandomLp {
                tr,
                frame,
                mu_eff,
                interval,
                lp,
            } = *p;
            let (f, mu) = (tr.faces, tr.mu);
            let mut p = lp.problem().unwrap();
            p.set_cost(col::T, -1.0);
            let reference = p.solve(1e-11, 200).expect("Clarabel solves it")[col::T];
            cases += 1;
            let Some(exact) = exact_first_stage(lp.dense.rows().unwrap()) else {
                undecided += 1;
                return true;
            };
            assert!(
                (exact.t - reference).abs() <= 1e-9 * reference.abs().max(1e-2),
                "{f:?} μ {mu}: exact {} Clarabel {reference}",
                exact.t
            );
            unique += usize::from(exact.unique == Some(true));
            if !(exact.t > s.focus.tie_tolerance) {
                return true;
            }
            positive += 1;
            let margin = |how| {
                let (d, t, focus, _) =
                    offset_lp_with(tr, frame, mu_eff, interval, &s, how).unwrap();
                (exact_margin(tr, frame, mu_eff, d, &focus), t)
            };
            let ((me, te), (mc, tc)) = (margin(FirstStage::Exact), margin(FirstStage::Clarabel));
            assert!(
                (me - mc).abs() <= 1e-9 * te.max(tc).max(1e-2 * tr.scale),
                "{f:?} μ {mu}: margin exact {me} Clarabel {mc} (t* {te})"
            );
            true
        });
        eprintln!("{cases} cases: {undecided} undecided, {unique} unique, {positive} with t* > 0");
        assert!(undecided * 100 <= cases, "{undecided} of {cases} undecided");
        assert!(positive >= 1000, "only {positive} with a positive optimum");
    }

    /// The orientation bound's LP with the segment ends eliminated has the optimum of the
    /// full offset LP (both by the dense simplex) on 10⁴ random (triple, orientation)
    /// problems of random hulls, to 1e-9 relative; the elimination applies to almost all.
    #[test]
    fn offset_lp_without_segment_ends_has_the_same_optimum() {
        let (mut cases, mut reduced) = (0, 0);
        for_random_offset_lps(1507, 300, 10_000, |p| {
            let RandomLp { tr, lp, .. } = *p;
            let (f, mu) = (tr.faces, tr.mu);
            let rows = lp.dense.rows().unwrap();
            let mut c10 = [0.0; col::COUNT];
            c10[col::T] = 1.0;
            let Dense::Optimal { value: full, .. } = maximize(c10, rows) else {
                return false;
            };
            cases += 1;
            let mut four = DenseRows::default();
            assert!(
                eliminate_segment_ends(rows, &mut four),
                "rows of the offset form"
            );
            if let Dense::Optimal { value, .. } =
                maximize([0.0, 0.0, 0.0, 1.0], four.rows().unwrap())
            {
                reduced += 1;
                assert!(
                    (value - full).abs() <= 1e-9 * full.abs().max(1e-2),
                    "{f:?} μ {mu}: eliminated {value} full {full}"
                );
            }
            true
        });
        assert!(reduced * 100 >= cases * 99, "{reduced} of {cases} reduced");
    }

    /// The exact tie-break against its Clarabel reference (solved to 1e-12) on 10⁴ random
    /// non-unique (triple, orientation) problems of random hulls: the exact objective
    /// 10·|d − d_mid| + ‖f‖ is never worse than Clarabel's by more than 1e-8 (relative; the
    /// problems are scaled by the triple's scale; the dense simplex re-checks its vertices
    /// to 1e-9) and at most 1e-7 better (where Clarabel stops short), and the exact
    /// answer keeps the margin recomputed from the face polygons (loses at most 2·tol).
    #[test]
    fn exact_tie_break_matches_clarabel_on_random_triples() {
        let s = StabilitySettings::default().without_quality();
        let (mut cases, mut clarabel_behind, mut exact_behind) = (0, 0, 0);
        // Undecided cold and warm-started (see below).
        let mut undecided = [0usize; 2];
        let (mut worst_above, mut worst_below) = (0.0f64, 0.0f64);
        for_random_offset_lps(1515, 5000, 10_000, |p| {
            let RandomLp {
                tr,
                frame,
                mu_eff,
                lp,
                ..
            } = *p;
            let (f, mu) = (tr.faces, tr.mu);
            let rows = lp.dense.rows().unwrap();
            let Some(first) = exact_first_stage(rows) else {
                return false;
            };
            if first.unique == Some(true) || !(first.t > s.focus.tie_tolerance) {
                return false;
            }
            cases += 1;
            let tol = s.focus.tie_tolerance.min(TIE_RELATIVE * first.t);
            let mid = 0.5 * (lp.d_range.0 + lp.d_range.1);
            let objective =
                |(d, f): (f64, Vector2<f64>)| TIE_OFFSET_WEIGHT * (d - mid).abs() + f.norm();
            let reference =
                clarabel_tie_break(lp.problem().unwrap(), first.t - tol, mid, (1e-12, 400))
                    .expect("Clarabel solves the tie-break");
            // Cold, and warm from the first stage's basis as the pipeline solves it.
            let starts = [None, first.tie_start()];
            for (k, start) in starts.into_iter().enumerate() {
                let Some(exact) = exact_tie_break(rows, first.t - tol, mid, start) else {
                    undecided[k] += 1;
                    continue;
                };
                // Relative gap: > 0 when the exact answer is worse than Clarabel's.
                let gap = (objective(exact) - objective(reference)) / (1.0 + objective(reference));
                worst_above = worst_above.max(gap);
                worst_below = worst_below.min(gap);
                clarabel_behind += usize::from(gap < -1e-9);
                exact_behind += usize::from(gap > 1e-9);
                assert!(
                    (-1e-7..=1e-8).contains(&gap),
                    "{f:?} μ {mu}: exact {:?} ({}) Clarabel {:?} ({})",
                    exact,
                    objective(exact),
                    reference,
                    objective(reference)
                );
                let (sc, h0, f0) = (tr.scale, lp.h0, frame.to_plane(&tr.p0));
                let kept = exact_margin(tr, frame, mu_eff, h0 + sc * exact.0, &(f0 + exact.1 * sc));
                assert!(
                    kept / sc >= first.t - 2.0 * tol - 1e-12,
                    "{f:?} μ {mu}: margin {kept} of t* {}",
                    first.t * sc
                );
            }
            true
        });
        eprintln!(
            "{cases} tie-breaks: {undecided:?} undecided (cold, warm); exact − Clarabel objective (relative) \
             in [{worst_below:e}, {worst_above:e}]; Clarabel behind by > 1e-9 in {clarabel_behind}, \
             exact behind by > 1e-9 in {exact_behind}"
        );
        for u in undecided {
            assert!(u * 100 <= cases, "{u} of {cases} undecided");
        }
    }
}
