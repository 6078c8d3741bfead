//! A thin builder over Clarabel for the small LPs/SOCPs of the planner.
//!
//! Rows follow Clarabel's convention `A z + s = b`, `s ∈ K`: an inequality `a·z ≤ b` has
//! slack `b − a·z ≥ 0`; a 3-D second-order cone row block asks `(b − A z) ∈ SOC₃`.

// `!(x > 0.0)` is deliberate: it is also true for NaN.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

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
        // Drive zero artificials out of the basis (or leave redundant rows alone).
        for r in 0..n {
            if basis[r] < m {
                continue;
            }
            let (j, a) = (0..m)
                .filter(|j| !basis.contains(j))
                .map(|j| (j, tab[r * w + j].abs()))
                .fold((0, 0.0), |b, x| if x.1 > b.1 { x } else { b });
            if a > 1e-8 {
                pivot(&mut tab, &mut basis, n, w, r, j);
            }
        }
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

/// Pivots the tableau on (row r, column j).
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
fn simplex(
    tab: &mut [f64],
    basis: &mut [usize],
    cost: &[f64],
    n: usize,
    w: usize,
    ncols: usize,
) -> Option<()> {
    const EPS: f64 = 1e-11;
    for it in 0..2000 {
        // Reduced costs dⱼ = cⱼ − Σᵣ c_{B(r)} tab[r][j].
        let mut enter: Option<(usize, f64)> = None;
        for j in 0..ncols {
            if basis.contains(&j) {
                continue;
            }
            let d = cost[j] - (0..n).map(|r| cost[basis[r]] * tab[r * w + j]).sum::<f64>();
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
