//! A thin builder over Clarabel for the small LPs/SOCPs of the planner.
//!
//! Rows follow Clarabel's convention `A z + s = b`, `s ∈ K`: an inequality `a·z ≤ b` has
//! slack `b − a·z ≥ 0`; a 3-D second-order cone row block asks `(b − A z) ∈ SOC₃`.

// `!(x > 0.0)` is deliberate: it is also true for NaN.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use arrayvec::ArrayVec;
use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettings, DefaultSolver, IPSolver, SolverStatus, SupportedConeT::*};

/// A sparse row: `(variable, coefficient)` pairs and the right-hand side.
type Row = (Vec<(usize, f64)>, f64);

/// Minimise `c·z` subject to equalities, inequalities and 3-D second-order cones.
#[derive(Debug, Clone, Default)]
pub(crate) struct Problem {
    n: usize,
    c: Vec<f64>,
    eq: Vec<Row>,
    ineq: Vec<Row>,
    soc: Vec<[Row; 3]>,
}

impl Problem {
    pub(crate) fn new(n: usize) -> Self {
        Self {
            n,
            c: vec![0.0; n],
            ..Default::default()
        }
    }
    /// Adds variables (zero cost) up to `n`.
    pub(crate) fn grow(&mut self, n: usize) {
        if n > self.n {
            self.n = n;
            self.c.resize(n, 0.0);
        }
    }
    pub(crate) fn set_cost(&mut self, var: usize, c: f64) {
        self.c[var] = c;
    }
    /// `a·z ≤ b`.
    pub(crate) fn le(&mut self, a: Vec<(usize, f64)>, b: f64) {
        self.ineq.push((a, b));
    }
    /// `a·z = b`.
    pub(crate) fn eq(&mut self, a: Vec<(usize, f64)>, b: f64) {
        self.eq.push((a, b));
    }
    /// `‖(g₁(z), g₂(z))‖ ≤ g₀(z)` with `gₖ(z) = bₖ − aₖ·z`.
    pub(crate) fn soc(&mut self, rows: [Row; 3]) {
        self.soc.push(rows);
    }

    /// The LP with the dense rows `a·z ≤ b` of [`DenseRows`] (no cost): the Clarabel
    /// reference of the dense solver is built from the same rows.
    pub(crate) fn from_dense<const N: usize>(rows: &[([f64; N], f64)]) -> Self {
        let mut p = Self::new(N);
        for (a, b) in rows {
            let sparse = a
                .iter()
                .enumerate()
                .filter(|(_, v)| **v != 0.0)
                .map(|(k, v)| (k, *v))
                .collect();
            p.le(sparse, *b);
        }
        p
    }
    /// Solves with Clarabel; `Some(z)` when solved (also at reduced accuracy).
    pub(crate) fn solve(&self, tol: f64, max_iter: u32) -> Option<Vec<f64>> {
        let m = self.eq.len() + self.ineq.len() + 3 * self.soc.len();
        let (mut ii, mut jj, mut vv) = (Vec::new(), Vec::new(), Vec::new());
        let mut b = Vec::with_capacity(m);
        let mut row = 0;
        let mut add = |r: &Row, b: &mut Vec<f64>| {
            for &(j, v) in &r.0 {
                ii.push(row);
                jj.push(j);
                vv.push(v);
            }
            b.push(r.1);
            row += 1;
        };
        for r in &self.eq {
            add(r, &mut b);
        }
        for r in &self.ineq {
            add(r, &mut b);
        }
        for block in &self.soc {
            for r in block {
                add(r, &mut b);
            }
        }
        let a = CscMatrix::new_from_triplets(m, self.n, ii, jj, vv);
        let p = CscMatrix::<f64>::zeros((self.n, self.n));
        let mut cones = Vec::with_capacity(2 + self.soc.len());
        if !self.eq.is_empty() {
            cones.push(ZeroConeT(self.eq.len()));
        }
        if !self.ineq.is_empty() {
            cones.push(NonnegativeConeT(self.ineq.len()));
        }
        for _ in &self.soc {
            cones.push(SecondOrderConeT(3));
        }
        let settings = DefaultSettings {
            verbose: false,
            max_iter,
            tol_gap_abs: tol,
            tol_gap_rel: tol,
            tol_feas: tol,
            tol_ktratio: tol.max(1e-10),
            ..DefaultSettings::default()
        };
        let mut solver = DefaultSolver::new(&p, &self.c, &a, &b, &cones, settings).ok()?;
        solver.solve();
        match solver.solution.status {
            SolverStatus::Solved | SolverStatus::AlmostSolved => Some(solver.solution.x.clone()),
            _ => None,
        }
    }
}

impl Problem {
    /// An upper bound on max −c·z over {A z ≤ b} (inequalities only, z free), from a
    /// dual-feasible point: by weak duality every y ≥ 0 with Aᵀy = −c gives
    /// −c·z = yᵀA z ≤ yᵀb for every feasible z. The dual min b·y s.t. Aᵀy = −c, y ≥ 0 is
    /// solved exactly (up to round-off) by a dense two-phase simplex (Dantzig pricing,
    /// Bland's rule after 50 pivots). `None` when the problem has equalities or cones,
    /// the dual is infeasible or unbounded, or the residual ‖Aᵀy + c‖∞ exceeds 1e-9 —
    /// callers then treat the bound as +∞.
    pub(crate) fn max_upper_bound(&self) -> Option<f64> {
        if !self.eq.is_empty() || !self.soc.is_empty() {
            return None;
        }
        let (n, m) = (self.n, self.ineq.len());
        // Tableau rows: one per primal variable (dual equality); columns y (m),
        // artificials (n), right-hand side.
        let w = m + n + 1;
        let mut tab = vec![0.0; n * w];
        for (j, (row, _)) in self.ineq.iter().enumerate() {
            for &(i, v) in row {
                tab[i * w + j] += v;
            }
        }
        for i in 0..n {
            let rhs = -self.c[i];
            let sgn = if rhs < 0.0 { -1.0 } else { 1.0 };
            for v in &mut tab[i * w..i * w + m] {
                *v *= sgn;
            }
            tab[i * w + m + i] = 1.0;
            tab[i * w + w - 1] = rhs * sgn;
        }
        let mut basis: Vec<usize> = (m..m + n).collect();
        // Phase 1: minimise the sum of the artificials.
        let mut cost = vec![0.0; m + n];
        cost[m..].iter_mut().for_each(|c| *c = 1.0);
        simplex(&mut tab, &mut basis, &cost, n, w, m + n)?;
        let infeasible: f64 = (0..n)
            .filter(|&r| basis[r] >= m)
            .map(|r| tab[r * w + w - 1])
            .sum();
        if !(infeasible <= 1e-10) {
            return None;
        }
        drive_out_artificials(&mut tab, &mut basis, n, w, m);
        // Phase 2: minimise b·y over the real columns only.
        let mut cost2 = vec![0.0; m + n];
        for (j, (_, b)) in self.ineq.iter().enumerate() {
            cost2[j] = *b;
        }
        simplex(&mut tab, &mut basis, &cost2, n, w, m)?;
        let mut y = vec![0.0; m];
        for r in 0..n {
            if basis[r] < m {
                y[basis[r]] = tab[r * w + w - 1].max(0.0);
            }
        }
        // Check Aᵀy = −c on the original data.
        let mut res = self.c.clone();
        for (j, (row, _)) in self.ineq.iter().enumerate() {
            for &(i, v) in row {
                res[i] += v * y[j];
            }
        }
        if !res.iter().all(|r| r.abs() <= 1e-9) {
            return None;
        }
        Some(self.ineq.iter().zip(&y).map(|((_, b), y)| b * y).sum())
    }
}

/// After phase 1: pivots zero artificials (columns ≥ `m`) out of the basis on the largest
/// real column of their row; a row without one is redundant and keeps its artificial.
// Inlined so the dense solver's fixed N unrolls the row loops.
#[inline(always)]
fn drive_out_artificials(tab: &mut [f64], basis: &mut [usize], n: usize, w: usize, m: usize) {
    for r in 0..n {
        if basis[r] < m {
            continue;
        }
        let (j, a) = (0..m)
            .filter(|j| !basis.contains(j))
            .map(|j| (j, tab[r * w + j].abs()))
            .fold((0, 0.0), |b, x| if x.1 > b.1 { x } else { b });
        if a > 1e-8 {
            pivot(tab, basis, n, w, r, j);
        }
    }
}

/// Pivots the tableau on (row r, column j).
// Inlined so the dense solver's fixed N unrolls the row loops.
#[inline(always)]
fn pivot(tab: &mut [f64], basis: &mut [usize], n: usize, w: usize, r: usize, j: usize) {
    let p = tab[r * w + j];
    for v in &mut tab[r * w..(r + 1) * w] {
        *v /= p;
    }
    for i in 0..n {
        if i != r {
            let f = tab[i * w + j];
            if f != 0.0 {
                for k in 0..w {
                    tab[i * w + k] -= f * tab[r * w + k];
                }
            }
        }
    }
    basis[r] = j;
}

/// Primal simplex on a tableau in canonical form: minimise `cost`·y over columns
/// `0..ncols`; `None` when unbounded or out of pivots.
// Inlined so the dense solver's fixed N unrolls the row loops.
#[inline(always)]
fn simplex(
    tab: &mut [f64],
    basis: &mut [usize],
    cost: &[f64],
    n: usize,
    w: usize,
    ncols: usize,
) -> Option<()> {
    const EPS: f64 = 1e-11;
    let mut priced = [0.0; PRICING_WIDTH];
    for it in 0..2000 {
        // Reduced costs dⱼ = cⱼ − Σᵣ c_{B(r)} tab[r][j]. A basic column is a unit column
        // (pivots make it exactly so), so its dⱼ is exactly 0 and never enters.
        let sums = price(tab, basis, cost, n, w, ncols, &mut priced);
        let mut enter: Option<(usize, f64)> = None;
        for j in 0..ncols {
            let d = cost[j]
                - match sums {
                    Some(s) => s[j],
                    None => (0..n).map(|r| cost[basis[r]] * tab[r * w + j]).sum::<f64>(),
                };
            if d < -EPS {
                if it >= 50 {
                    enter = Some((j, d));
                    break; // Bland: first improving column
                }
                if enter.is_none_or(|(_, dm)| d < dm) {
                    enter = Some((j, d));
                }
            }
        }
        let Some((j, _)) = enter else {
            return Some(());
        };
        // Ratio test (ties: smallest basic index, Bland).
        let mut leave: Option<(usize, f64)> = None;
        for r in 0..n {
            let a = tab[r * w + j];
            if a > 1e-9 {
                let ratio = tab[r * w + w - 1] / a;
                if leave.is_none_or(|(lr, lv)| {
                    ratio < lv - 1e-15 || (ratio <= lv + 1e-15 && basis[r] < basis[lr])
                }) {
                    leave = Some((r, ratio));
                }
            }
        }
        let (r, _) = leave?;
        pivot(tab, basis, n, w, r, j);
    }
    None
}

/// Columns [`price`] handles on the stack (wider tableaus price column by column).
const PRICING_WIDTH: usize = 128;

/// The sums Σᵣ c_{B(r)} tab[r][j] for every column j < `ncols`, accumulated row by row
/// into `out` (the same additions in the same order as the column-wise sum, so the same
/// values, but along the rows in memory order); `None` when `ncols` exceeds
/// [`PRICING_WIDTH`].
// Inlined so the dense solver's fixed N unrolls the row loops.
#[inline(always)]
fn price<'a>(
    tab: &[f64],
    basis: &[usize],
    cost: &[f64],
    n: usize,
    w: usize,
    ncols: usize,
    out: &'a mut [f64; PRICING_WIDTH],
) -> Option<&'a [f64]> {
    if ncols > PRICING_WIDTH {
        return None;
    }
    let acc = &mut out[..ncols];
    acc.fill(-0.0);
    for r in 0..n {
        let cb = cost[basis[r]];
        for (a, t) in acc.iter_mut().zip(&tab[r * w..r * w + ncols]) {
            *a += cb * t;
        }
    }
    Some(acc)
}

/// Rows a [`maximize`] problem may have (its tableau lives on the stack).
pub(crate) const DENSE_MAX_ROWS: usize = 96;

/// Variables a [`maximize`] problem may have.
pub(crate) const DENSE_MAX_VARS: usize = 12;

/// Tableau width bound: rows (dual columns) + artificials + right-hand side.
const DENSE_WIDTH: usize = DENSE_MAX_ROWS + DENSE_MAX_VARS + 1;

/// Dense rows `a·z ≤ b` of a small LP in `N` variables, in a fixed-capacity stack buffer
/// of [`DENSE_MAX_ROWS`] rows (only the rows pushed are written: no zeroing of the rest).
#[derive(Debug, Clone)]
pub(crate) struct DenseRows<const N: usize> {
    rows: ArrayVec<([f64; N], f64), DENSE_MAX_ROWS>,
    overflow: bool,
}

impl<const N: usize> Default for DenseRows<N> {
    fn default() -> Self {
        Self {
            rows: ArrayVec::new(),
            overflow: false,
        }
    }
}

impl<const N: usize> DenseRows<N> {
    /// Appends `a·z ≤ b`; past the capacity the rows are marked overflowed (see
    /// [`DenseRows::rows`]).
    pub(crate) fn push(&mut self, a: [f64; N], b: f64) {
        if self.rows.try_push((a, b)).is_err() {
            self.overflow = true;
        }
    }
    /// Removes every row (and the overflow mark).
    pub(crate) fn clear(&mut self) {
        self.rows.clear();
        self.overflow = false;
    }
    /// The rows, or `None` when more were pushed than fit.
    pub(crate) fn rows(&self) -> Option<&[([f64; N], f64)]> {
        (!self.overflow).then_some(&self.rows[..])
    }
}

/// Outcome of [`maximize`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Dense<const N: usize> {
    /// The optimum `z` (a vertex: `N` active rows) and its value `c·z`.
    Optimal {
        /// Optimal point.
        z: [f64; N],
        /// `c·z`.
        value: f64,
        /// The active rows (the optimal dual basis).
        basis: [usize; N],
        /// The dual multipliers of the basis rows (yᵣ ≥ 0, Σᵣ yᵣ a_{basis r} = c).
        y: [f64; N],
    },
    /// Not decided exactly (infeasible, unbounded, a degenerate final basis, or a
    /// re-check that failed): callers fall back to Clarabel.
    Undecided,
}

/// [`Dense`] for the 3-variable focus LP.
pub(crate) type Dense3 = Dense<3>;

/// [`maximize`] in three variables (the focus LP of §3.2, 19 rows).
pub(crate) fn maximize3(c: [f64; 3], rows: &[([f64; 3], f64)]) -> Dense3 {
    maximize(c, rows)
}

/// max c·z over {aⱼ·z ≤ bⱼ} for z ∈ Rᴺ free (N ≤ [`DENSE_MAX_VARS`], at most
/// [`DENSE_MAX_ROWS`] rows), solved exactly (up to round-off) and without allocation: the
/// focus LP of §3.2 and the offset LP of §3.1.2.
///
/// It solves the dual, min b·y s.t. Σⱼ yⱼ aⱼ = c, y ≥ 0 — N equality rows, so the
/// tableau is N × (m + N + 1) — with the two-phase simplex of [`Problem::max_upper_bound`]
/// (Dantzig pricing, Bland's rule after 50 pivots). An optimal dual basis B of N real
/// columns names N primal rows active at a primal optimum: z solves A_B z = b_B. The
/// answer is re-checked on the data: every row satisfied to 1e-9 (relative) and
/// c·z = b·y (strong duality) to 1e-9; otherwise [`Dense::Undecided`].
pub(crate) fn maximize<const N: usize>(c: [f64; N], rows: &[([f64; N], f64)]) -> Dense<N> {
    let Some(mut t) = DualTableau::new(c, rows) else {
        return Dense::Undecided;
    };
    t.cold(c, rows)
}

/// [`maximize`] started from a guessed optimal basis `guess` (N row indices, e.g. the
/// optimal basis of the same rows under another `c`, or of a neighbouring problem with the
/// same row layout): the dual tableau is put in canonical form on those columns by N
/// pivots, then
/// * primal feasible (y_B ≥ 0): the phase-2 simplex goes on from there;
/// * dual feasible only (every reduced cost b_j − b_B·A_B⁻¹a_j ≥ 0 — always so when only
///   `c` changed, since the reduced costs do not depend on it): the dual simplex restores
///   y_B ≥ 0 (leaving row the most negative y, entering column by the ratio of reduced
///   cost to pivot, ties to the lowest index);
/// * neither, a singular or out-of-range guess, or a dual simplex that cannot go on: the
///   two-phase [`maximize`] from scratch.
///
/// The answer is re-checked on the data exactly as [`maximize`]'s, so a guess changes only
/// which optimal vertex is returned among ties and the work, never what is accepted.
pub(crate) fn maximize_from<const N: usize>(
    c: [f64; N],
    rows: &[([f64; N], f64)],
    guess: &[usize; N],
) -> Dense<N> {
    match warm_started(c, rows, guess) {
        Some(answer) => answer,
        None => maximize(c, rows),
    }
}

/// [`maximize_from`] without the cold fallback: `None` when the guess cannot be used.
fn warm_started<const N: usize>(
    c: [f64; N],
    rows: &[([f64; N], f64)],
    guess: &[usize; N],
) -> Option<Dense<N>> {
    let mut t = DualTableau::new(c, rows)?;
    t.start_from(rows, guess).then(|| t.finish(c, rows))
}

/// The dual tableau of [`maximize`]: min b·y s.t. Σⱼ yⱼ aⱼ = c, y ≥ 0, one row per primal
/// variable (signs flipped so the right-hand side is ≥ 0), columns the m rows' duals, N
/// artificials and the right-hand side; on the stack, only the N·w entries used written.
struct DualTableau<const N: usize> {
    store: [[f64; DENSE_WIDTH]; N],
    basis: [usize; N],
    m: usize,
    w: usize,
}

impl<const N: usize> DualTableau<N> {
    fn new(c: [f64; N], rows: &[([f64; N], f64)]) -> Option<Self> {
        let m = rows.len();
        if N > DENSE_MAX_VARS || !(N..=DENSE_MAX_ROWS).contains(&m) {
            return None;
        }
        let w = m + N + 1;
        // One zeroing memset of the fixed block (far cheaper than writing N·w entries
        // one by one); the tableau is its first N·w entries.
        let mut store = [[0.0; DENSE_WIDTH]; N];
        let tab = &mut store.as_flattened_mut()[..N * w];
        for (j, (a, _)) in rows.iter().enumerate() {
            for i in 0..N {
                tab[i * w + j] = a[i];
            }
        }
        for (i, &ci) in c.iter().enumerate() {
            let sgn = if ci < 0.0 { -1.0 } else { 1.0 };
            for v in &mut tab[i * w..i * w + m] {
                *v *= sgn;
            }
            tab[i * w + m + i] = 1.0;
            tab[i * w + w - 1] = ci * sgn;
        }
        let basis = std::array::from_fn(|r| m + r);
        Some(Self { store, basis, m, w })
    }

    /// Phase 2's costs: b on the real columns, 0 on the artificials.
    fn phase2_costs(rows: &[([f64; N], f64)]) -> [f64; DENSE_MAX_ROWS + DENSE_MAX_VARS] {
        let mut cost2 = [0.0; DENSE_MAX_ROWS + DENSE_MAX_VARS];
        for (j, (_, b)) in rows.iter().enumerate() {
            cost2[j] = *b;
        }
        cost2
    }

    /// The two-phase simplex from the artificial basis, then [`DualTableau::finish`]'s
    /// extraction and check.
    fn cold(&mut self, c: [f64; N], rows: &[([f64; N], f64)]) -> Dense<N> {
        let (m, w) = (self.m, self.w);
        let tab = &mut self.store.as_flattened_mut()[..N * w];
        // Phase 1: minimise the artificials.
        let mut cost = [0.0; DENSE_MAX_ROWS + DENSE_MAX_VARS];
        cost[m..m + N].iter_mut().for_each(|v| *v = 1.0);
        if simplex(tab, &mut self.basis, &cost[..m + N], N, w, m + N).is_none() {
            return Dense::Undecided;
        }
        let infeasible: f64 = (0..N)
            .filter(|&r| self.basis[r] >= m)
            .map(|r| tab[r * w + w - 1])
            .sum();
        if !(infeasible <= 1e-12) {
            return Dense::Undecided;
        }
        drive_out_artificials(tab, &mut self.basis, N, w, m);
        self.finish(c, rows)
    }

    /// Canonical form on the guessed columns, then primal or dual simplex to an optimal
    /// real basis; `false` when the guess cannot be used (see [`maximize_from`]).
    fn start_from(&mut self, rows: &[([f64; N], f64)], guess: &[usize; N]) -> bool {
        let (m, w) = (self.m, self.w);
        if guess
            .iter()
            .enumerate()
            .any(|(k, &j)| j >= m || guess[..k].contains(&j))
        {
            return false;
        }
        let tab = &mut self.store.as_flattened_mut()[..N * w];
        let scale = tab.iter().fold(0.0, |s: f64, v| s.max(v.abs()));
        for &j in guess {
            // Partial pivoting among the rows still holding an artificial.
            let Some(r) = (0..N)
                .filter(|&r| self.basis[r] >= m)
                .max_by(|&a, &b| tab[a * w + j].abs().total_cmp(&tab[b * w + j].abs()))
            else {
                return false;
            };
            if !(tab[r * w + j].abs() > 1e-9 * scale) {
                return false;
            }
            pivot(tab, &mut self.basis, N, w, r, j);
        }
        let cost2 = Self::phase2_costs(rows);
        let primal_feasible = (0..N).all(|r| tab[r * w + w - 1] >= 0.0);
        if primal_feasible {
            return true;
        }
        // Dual simplex: needs every reduced cost ≥ 0 at the start.
        let reduced = |tab: &[f64], basis: &[usize; N], j: usize| {
            cost2[j]
                - (0..N)
                    .map(|r| cost2[basis[r]] * tab[r * w + j])
                    .sum::<f64>()
        };
        if (0..m).any(|j| reduced(tab, &self.basis, j) < -1e-11) {
            return false;
        }
        for _ in 0..200 {
            let (r, y) = (0..N)
                .map(|r| (r, tab[r * w + w - 1]))
                .fold((0, f64::INFINITY), |b, x| if x.1 < b.1 { x } else { b });
            if y >= 0.0 {
                return true;
            }
            let mut enter: Option<(usize, f64)> = None;
            for j in 0..m {
                let a = tab[r * w + j];
                if a < -1e-9 && !self.basis.contains(&j) {
                    let ratio = reduced(tab, &self.basis, j).max(0.0) / -a;
                    if enter.is_none_or(|(_, best)| ratio < best) {
                        enter = Some((j, ratio));
                    }
                }
            }
            let Some((j, _)) = enter else {
                return false;
            };
            pivot(tab, &mut self.basis, N, w, r, j);
        }
        false
    }

    /// Phase 2 from a primal-feasible real (or artificial-free) basis, then the answer
    /// extracted and re-checked on the data (see [`maximize`]).
    fn finish(&mut self, c: [f64; N], rows: &[([f64; N], f64)]) -> Dense<N> {
        let (m, w) = (self.m, self.w);
        let tab = &mut self.store.as_flattened_mut()[..N * w];
        let cost2 = Self::phase2_costs(rows);
        if simplex(tab, &mut self.basis, &cost2[..m + N], N, w, m).is_none()
            || self.basis.iter().any(|&j| j >= m)
        {
            return Dense::Undecided;
        }
        let basis = self.basis;
        let mut y = [0.0; N];
        for (r, yr) in y.iter_mut().enumerate() {
            *yr = tab[r * w + w - 1].max(0.0);
        }
        let dual_value: f64 = (0..N).map(|r| rows[basis[r]].1 * y[r]).sum();
        let a_b: [[f64; N]; N] = std::array::from_fn(|r| rows[basis[r]].0);
        let b_b: [f64; N] = std::array::from_fn(|r| rows[basis[r]].1);
        let Some(z) = solve_square(a_b, b_b) else {
            return Dense::Undecided;
        };
        let dot = |a: &[f64; N]| a.iter().zip(&z).map(|(a, z)| a * z).sum::<f64>();
        let feasible = rows
            .iter()
            .all(|(a, b)| dot(a) <= b + 1e-9 * (1.0 + b.abs()));
        let value = dot(&c);
        if !feasible || !((value - dual_value).abs() <= 1e-9 * (1.0 + value.abs())) {
            return Dense::Undecided;
        }
        Dense::Optimal { z, value, basis, y }
    }
}

/// LP vertices the outer model of [`min_linear_plus_norm`] may hold.
const NORM_MAX_CUTS: usize = 24;

/// One cut of the outer model of [`min_linear_plus_norm`]: an LP vertex z, its linear
/// cost a = c·z and its norm coordinates g = (z_{k₁}, z_{k₂}).
#[derive(Debug, Clone, Copy)]
struct NormCut<const N: usize> {
    a: f64,
    g: [f64; 2],
    z: [f64; N],
}

/// min c·z + ‖(z_{k₁}, z_{k₂})‖ over the bounded polytope {aⱼ·z ≤ bⱼ} (`norm` = [k₁, k₂]),
/// solved exactly up to round-off with the dense simplex as the only solver, for the
/// offset tie-break of §3.1.2 (`docs/design.md` §2.5). `None` when it cannot be decided
/// (an LP undecided, the model full, or the certificate below failing): callers then use
/// Clarabel.
///
/// By minimax, the optimum V* = max_{‖u‖≤1} L(u) with L(u) = min_z c·z + u·(z_{k₁}, z_{k₂}),
/// an LP in z whose value is a concave piecewise-linear function of u (a minimum over the
/// polytope's vertices). Kelley's cutting planes on that 2-D function are exact and
/// finite: the outer model M(u) = minₖ aₖ + u·gₖ over the vertices found so far is
/// maximised over the unit disc exactly by enumeration ([`norm_master`]); the LP at the
/// maximiser either returns a new vertex (a cut) or proves L = M there. The optimal z is a
/// convex combination of the (at most three) vertices active at the maximiser (the
/// model's dual), found exactly by minimising the objective over each segment in closed
/// form and each triangle's point with (z_{k₁}, z_{k₂}) = 0 ([`norm_recover`]). The answer is
/// feasible by construction (a convex combination of vertices) and certified: its value
/// exceeds the lower bound L(u) by at most 1e-10 (relative).
///
/// `start`, when given, is a feasible vertex z₀ of the rows and its basis (N row
/// indices): z₀ is the first cut in place of the LP at u = 0 (any feasible point is an
/// upper bound on L, so the model stays an outer one and the certificate is the same),
/// and the basis starts the first LP ([`maximize_from`]: an unusable guess falls back to
/// the cold solve, and the answer is checked the same way either way).
pub(crate) fn min_linear_plus_norm<const N: usize>(
    c: [f64; N],
    norm: [usize; 2],
    rows: &[([f64; N], f64)],
    start: Option<(&[usize; N], [f64; N])>,
) -> Option<[f64; N]> {
    let mut cuts = [NormCut {
        a: 0.0,
        g: [0.0; 2],
        z: [0.0; N],
    }; NORM_MAX_CUTS];
    let mut count = 0;
    let (mut u, mut model) = ([0.0; 2], f64::INFINITY);
    if let Some((_, z)) = start {
        let a = c.iter().zip(&z).map(|(c, z)| c * z).sum::<f64>();
        cuts[0] = NormCut {
            a,
            g: [z[norm[0]], z[norm[1]]],
            z,
        };
        count = 1;
        (u, model) = norm_master(&cuts[..count]);
    }
    // Each LP has the same rows and another cost: the last optimal basis stays dual
    // feasible, so it is the start of the next ([`maximize_from`]); the first starts from
    // `start` when given.
    let mut last_basis: Option<[usize; N]> = start.map(|(b, _)| *b);
    let lower = loop {
        let mut cost = c.map(|v| -v);
        cost[norm[0]] -= u[0];
        cost[norm[1]] -= u[1];
        let solved = match &last_basis {
            Some(b) => maximize_from(cost, rows, b),
            None => maximize(cost, rows),
        };
        let Dense::Optimal { z, basis, .. } = solved else {
            return None;
        };
        last_basis = Some(basis);
        let a = c.iter().zip(&z).map(|(c, z)| c * z).sum::<f64>();
        let g = [z[norm[0]], z[norm[1]]];
        let value = a + u[0] * g[0] + u[1] * g[1];
        if value >= model - 1e-12 * (1.0 + model.abs()) {
            break value;
        }
        if count == NORM_MAX_CUTS {
            return None;
        }
        cuts[count] = NormCut { a, g, z };
        count += 1;
        (u, model) = norm_master(&cuts[..count]);
    };
    let z = norm_recover(&cuts[..count], u, model)?;
    let value = c.iter().zip(&z).map(|(c, z)| c * z).sum::<f64>() + z[norm[0]].hypot(z[norm[1]]);
    (value - lower <= 1e-10 * (1.0 + lower.abs())).then_some(z)
}

/// The outer model's value minₖ aₖ + u·gₖ at u.
fn norm_model<const N: usize>(cuts: &[NormCut<N>], u: [f64; 2]) -> f64 {
    cuts.iter()
        .map(|k| k.a + u[0] * k.g[0] + u[1] * k.g[1])
        .fold(f64::INFINITY, f64::min)
}

/// The maximiser over the unit disc of the outer model of [`min_linear_plus_norm`] and its
/// value, by enumeration: a concave piecewise-linear function attains its maximum over the
/// disc at u = 0, at a cut's own maximiser gₖ/‖gₖ‖ on the circle, where two cuts tie on
/// the circle, or where three tie inside it.
fn norm_master<const N: usize>(cuts: &[NormCut<N>]) -> ([f64; 2], f64) {
    let mut best = ([0.0; 2], norm_model(cuts, [0.0; 2]));
    let mut consider = |u: [f64; 2]| {
        if u[0].hypot(u[1]) <= 1.0 + 1e-12 {
            let v = norm_model(cuts, u);
            if v > best.1 {
                best = (u, v);
            }
        }
    };
    for (i, ci) in cuts.iter().enumerate() {
        let len = ci.g[0].hypot(ci.g[1]);
        if len > 0.0 {
            consider([ci.g[0] / len, ci.g[1] / len]);
        }
        for (j, cj) in cuts.iter().enumerate().skip(i + 1) {
            // u·nᵢⱼ = rᵢⱼ: the line where cuts i and j tie.
            let n = [ci.g[0] - cj.g[0], ci.g[1] - cj.g[1]];
            let r = cj.a - ci.a;
            let nn = n[0] * n[0] + n[1] * n[1];
            if !(nn > 0.0) {
                continue;
            }
            let p = [n[0] * r / nn, n[1] * r / nn];
            let half = (1.0 - r * r / nn).max(0.0).sqrt() / nn.sqrt();
            if r * r / nn <= 1.0 {
                consider([p[0] - half * n[1], p[1] + half * n[0]]);
                consider([p[0] + half * n[1], p[1] - half * n[0]]);
            }
            for ck in &cuts[j + 1..] {
                let m = [ci.g[0] - ck.g[0], ci.g[1] - ck.g[1]];
                let q = ck.a - ci.a;
                let det = n[0] * m[1] - n[1] * m[0];
                if det.abs() > 1e-14 * nn.max(m[0] * m[0] + m[1] * m[1]) {
                    consider([(r * m[1] - q * n[1]) / det, (n[0] * q - m[0] * r) / det]);
                }
            }
        }
    }
    best
}

/// The optimum of [`min_linear_plus_norm`] from its outer model at the maximiser `u`
/// (value `model`): the best point of the convex hull of the active cuts (those within
/// 1e-8 of the model there), over each one, each segment (closed form,
/// [`segment_linear_plus_norm`]) and each triangle's zero of the norm coordinates.
fn norm_recover<const N: usize>(cuts: &[NormCut<N>], u: [f64; 2], model: f64) -> Option<[f64; N]> {
    let mut active = [0usize; 8];
    let mut na = 0;
    for (k, c) in cuts.iter().enumerate() {
        if c.a + u[0] * c.g[0] + u[1] * c.g[1] <= model + 1e-8 * (1.0 + model.abs()) && na < 8 {
            active[na] = k;
            na += 1;
        }
    }
    let value = |a: f64, g: [f64; 2]| a + g[0].hypot(g[1]);
    let mix = |w: &[(usize, f64)]| -> [f64; N] {
        std::array::from_fn(|i| w.iter().map(|&(k, l)| l * cuts[k].z[i]).sum())
    };
    let mut best: Option<(f64, [f64; N])> = None;
    let mut keep = |v: f64, z: [f64; N]| {
        if best.as_ref().is_none_or(|b| v < b.0) {
            best = Some((v, z));
        }
    };
    let active = &active[..na];
    for (x, &i) in active.iter().enumerate() {
        keep(value(cuts[i].a, cuts[i].g), cuts[i].z);
        for (y, &j) in active.iter().enumerate().skip(x + 1) {
            let (ci, cj) = (&cuts[i], &cuts[j]);
            let q = [cj.g[0] - ci.g[0], cj.g[1] - ci.g[1]];
            let l = segment_linear_plus_norm(cj.a - ci.a, ci.g, q);
            let g = [ci.g[0] + l * q[0], ci.g[1] + l * q[1]];
            keep(
                value(ci.a + l * (cj.a - ci.a), g),
                mix(&[(i, 1.0 - l), (j, l)]),
            );
            for &k in &active[y + 1..] {
                let ck = &cuts[k];
                let r = [ck.g[0] - ci.g[0], ck.g[1] - ci.g[1]];
                let det = q[0] * r[1] - q[1] * r[0];
                if !(det.abs() > 1e-14) {
                    continue;
                }
                // λ q + μ r = −gᵢ: the point of the triangle with zero norm coordinates.
                let lam = (-ci.g[0] * r[1] + ci.g[1] * r[0]) / det;
                let mu = (-q[0] * ci.g[1] + q[1] * ci.g[0]) / det;
                if lam >= 0.0 && mu >= 0.0 && lam + mu <= 1.0 {
                    let a = ci.a + lam * (cj.a - ci.a) + mu * (ck.a - ci.a);
                    keep(a, mix(&[(i, 1.0 - lam - mu), (j, lam), (k, mu)]));
                }
            }
        }
    }
    best.map(|b| b.1)
}

/// argmin over λ ∈ [0, 1] of s·λ + ‖p + λq‖ in closed form: with a = ‖q‖², λ₀ the
/// closest point of the line to the origin and h its distance, the derivative
/// s + a(λ − λ₀)/√(a(λ − λ₀)² + h²) vanishes at λ₀ − s·h/√(a(a − s²)) when s² < a;
/// otherwise the function is monotone. The objective is convex, so the clamp is exact.
fn segment_linear_plus_norm(s: f64, p: [f64; 2], q: [f64; 2]) -> f64 {
    let a = q[0] * q[0] + q[1] * q[1];
    if !(s * s < a) {
        return if s > 0.0 { 0.0 } else { 1.0 };
    }
    let pq = p[0] * q[0] + p[1] * q[1];
    let l0 = -pq / a;
    let h = (p[0] * p[0] + p[1] * p[1] - pq * pq / a).max(0.0).sqrt();
    (l0 - s * h / (a * (a - s * s)).sqrt()).clamp(0.0, 1.0)
}

/// Solves the square system `a x = b` by Gaussian elimination with partial pivoting;
/// `None` when `a` is singular (a pivot below 1e-14 of the largest entry).
pub(crate) fn solve_square<const N: usize>(
    mut a: [[f64; N]; N],
    mut b: [f64; N],
) -> Option<[f64; N]> {
    let scale = a.iter().flatten().fold(0.0, |m: f64, v| m.max(v.abs()));
    if !(scale > 0.0) {
        return None;
    }
    for k in 0..N {
        let p = (k..N).max_by(|&i, &j| a[i][k].abs().total_cmp(&a[j][k].abs()))?;
        if !(a[p][k].abs() > 1e-14 * scale) {
            return None;
        }
        a.swap(k, p);
        b.swap(k, p);
        let (upper, lower) = a.split_at_mut(k + 1);
        let pivot_row = &upper[k];
        for (i, row) in lower.iter_mut().enumerate() {
            let f = row[k] / pivot_row[k];
            if f != 0.0 {
                for (x, p) in row[k..].iter_mut().zip(&pivot_row[k..]) {
                    *x -= f * p;
                }
                b[k + 1 + i] -= f * b[k];
            }
        }
    }
    let mut x = [0.0; N];
    for k in (0..N).rev() {
        let s: f64 = (k + 1..N).map(|j| a[k][j] * x[j]).sum();
        x[k] = (b[k] - s) / a[k][k];
    }
    x.iter().all(|v| v.is_finite()).then_some(x)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng, rngs::StdRng};

    /// Started from the optimal basis of another cost on the same rows, the dense solver
    /// finds the cold start's optimum, and the start is used (not thrown away) almost
    /// always.
    #[test]
    fn a_warm_start_from_another_costs_basis_gives_the_same_optimum() {
        let mut rng = StdRng::seed_from_u64(11);
        let (mut warm, mut cases) = (0, 0);
        for case in 0..3000 {
            let mut rows: Vec<([f64; 4], f64)> = Vec::new();
            for k in 0..4 {
                let mut e = [0.0; 4];
                e[k] = 1.0;
                rows.push((e, 2.0));
                e[k] = -1.0;
                rows.push((e, 2.0));
            }
            for _ in 0..rng.random_range(0..30) {
                let a: [f64; 4] = std::array::from_fn(|_| rng.random_range(-1.0..1.0));
                rows.push((a, rng.random_range(0.1..1.0)));
            }
            let c0: [f64; 4] = std::array::from_fn(|_| rng.random_range(-1.0..1.0));
            let Dense::Optimal { basis, .. } = maximize(c0, &rows) else {
                continue;
            };
            let step = rng.random_range(0.0..0.5);
            let c1: [f64; 4] = std::array::from_fn(|i| c0[i] + step * rng.random_range(-1.0..1.0));
            let cold = maximize(c1, &rows);
            let hot = warm_started(c1, &rows, &basis);
            cases += 1;
            if let (Dense::Optimal { value: vc, .. }, Some(Dense::Optimal { value: vw, .. })) =
                (cold, hot)
            {
                warm += 1;
                assert!(
                    (vc - vw).abs() <= 1e-9 * (1.0 + vc.abs()),
                    "case {case}: cold {vc} warm {vw}"
                );
            }
            assert_eq!(
                maximize_from(c1, &rows, &basis) == Dense::Undecided,
                cold == Dense::Undecided
            );
        }
        assert!(
            warm * 100 >= cases * 95,
            "warm start used in {warm} of {cases}"
        );
    }

    /// Random bounded LPs (a box plus random cuts through a feasible point): the dense
    /// solver's optimum equals Clarabel's.
    #[test]
    fn maximize3_matches_clarabel_on_random_lps() {
        let mut rng = StdRng::seed_from_u64(5);
        let mut decided = 0;
        for case in 0..2000 {
            let c = [
                rng.random_range(-1.0..1.0),
                rng.random_range(-1.0..1.0),
                rng.random_range(-1.0..1.0),
            ];
            let inside = [
                rng.random_range(-0.5..0.5),
                rng.random_range(-0.5..0.5),
                rng.random_range(-0.5..0.5),
            ];
            let mut rows: Vec<([f64; 3], f64)> = Vec::new();
            for k in 0..3 {
                let mut e = [0.0; 3];
                e[k] = 1.0;
                rows.push((e, 2.0));
                e[k] = -1.0;
                rows.push((e, 2.0));
            }
            for _ in 0..rng.random_range(0..16) {
                let a = [
                    rng.random_range(-1.0..1.0),
                    rng.random_range(-1.0..1.0),
                    rng.random_range(-1.0..1.0),
                ];
                let at = a[0] * inside[0] + a[1] * inside[1] + a[2] * inside[2];
                rows.push((a, at + rng.random_range(0.0..0.5)));
            }
            let mut p = Problem::new(3);
            for (k, ck) in c.iter().enumerate() {
                p.set_cost(k, -ck);
            }
            for (a, b) in &rows {
                p.le(vec![(0, a[0]), (1, a[1]), (2, a[2])], *b);
            }
            let zc = p.solve(1e-11, 200).expect("Clarabel solves a bounded LP");
            let vc = c[0] * zc[0] + c[1] * zc[1] + c[2] * zc[2];
            if let Dense3::Optimal { value, .. } = maximize3(c, &rows) {
                decided += 1;
                assert!(
                    (value - vc).abs() <= 1e-8 * (1.0 + vc.abs()),
                    "case {case}: dense {value} Clarabel {vc}"
                );
            }
        }
        assert!(decided >= 1990, "only {decided} of 2000 decided exactly");
    }
}
