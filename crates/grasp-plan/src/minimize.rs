//! A small derivative-free minimiser (Nelder–Mead) for the few-variable problems of the
//! default wrist placement (§4.1). Deterministic: fixed initial simplex, fixed rules.

/// Result of [`nelder_mead`].
#[derive(Debug, Clone, PartialEq)]
pub struct Minimum<const N: usize> {
    /// The best point found.
    pub x: [f64; N],
    /// Its objective value.
    pub value: f64,
    /// Objective evaluations used.
    pub evaluations: usize,
}

/// Minimises `f` from `x0` with initial simplex steps `step` (per coordinate), standard
/// coefficients (reflection 1, expansion 2, contraction ½, shrink ½), stopping when the
/// simplex's value spread falls below `tol` or after `max_evaluations`.
pub fn nelder_mead<const N: usize, F>(
    mut f: F,
    x0: [f64; N],
    step: [f64; N],
    tol: f64,
    max_evaluations: usize,
) -> Minimum<N>
where
    F: FnMut(&[f64; N]) -> f64,
{
    let mut evaluations = 0;
    let mut eval = |x: &[f64; N], evaluations: &mut usize| {
        *evaluations += 1;
        let v = f(x);
        if v.is_nan() { f64::INFINITY } else { v }
    };
    // N + 1 vertices; stored in a fixed array of N + 1 entries via Vec (N is small, one
    // allocation per call).
    let mut simplex: Vec<([f64; N], f64)> = Vec::with_capacity(N + 1);
    let v0 = eval(&x0, &mut evaluations);
    simplex.push((x0, v0));
    for i in 0..N {
        let mut x = x0;
        x[i] += step[i];
        let v = eval(&x, &mut evaluations);
        simplex.push((x, v));
    }
    let lerp = |a: &[f64; N], b: &[f64; N], t: f64| -> [f64; N] {
        let mut out = [0.0; N];
        for k in 0..N {
            out[k] = a[k] + t * (b[k] - a[k]);
        }
        out
    };
    while evaluations < max_evaluations {
        simplex.sort_by(|a, b| a.1.total_cmp(&b.1));
        let spread = simplex[N].1 - simplex[0].1;
        if spread.abs() <= tol {
            break;
        }
        let mut centroid = [0.0; N];
        for (x, _) in &simplex[..N] {
            for k in 0..N {
                centroid[k] += x[k] / N as f64;
            }
        }
        let worst = simplex[N];
        // Reflection x_r = c + (c − x_w).
        let xr = lerp(&centroid, &worst.0, -1.0);
        let vr = eval(&xr, &mut evaluations);
        if vr < simplex[0].1 {
            let xe = lerp(&centroid, &worst.0, -2.0);
            let ve = eval(&xe, &mut evaluations);
            simplex[N] = if ve < vr { (xe, ve) } else { (xr, vr) };
        } else if vr < simplex[N - 1].1 {
            simplex[N] = (xr, vr);
        } else {
            // Contraction toward the better of worst / reflected.
            let (xc, vc) = if vr < worst.1 {
                let xc = lerp(&centroid, &worst.0, -0.5);
                let vc = eval(&xc, &mut evaluations);
                (xc, vc)
            } else {
                let xc = lerp(&centroid, &worst.0, 0.5);
                let vc = eval(&xc, &mut evaluations);
                (xc, vc)
            };
            if vc < worst.1.min(vr) {
                simplex[N] = (xc, vc);
            } else {
                let best = simplex[0].0;
                for entry in simplex.iter_mut().skip(1) {
                    let x = lerp(&best, &entry.0, 0.5);
                    *entry = (x, eval(&x, &mut evaluations));
                }
            }
        }
    }
    simplex.sort_by(|a, b| a.1.total_cmp(&b.1));
    Minimum {
        x: simplex[0].0,
        value: simplex[0].1,
        evaluations,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn finds_the_minimum_of_rosenbrock() {
        let m = nelder_mead(
            |x: &[f64; 2]| (1.0 - x[0]).powi(2) + 100.0 * (x[1] - x[0] * x[0]).powi(2),
            [-1.2, 1.0],
            [0.1, 0.1],
            1e-14,
            5000,
        );
        assert!(
            (m.x[0] - 1.0).abs() < 1e-3 && (m.x[1] - 1.0).abs() < 1e-3,
            "{m:?}"
        );
    }

    #[test]
    fn finds_a_shifted_quadratic_minimum_in_four_variables() {
        let target = [0.3, -0.2, 0.05, 1.0];
        let m = nelder_mead(
            |x: &[f64; 4]| {
                x.iter()
                    .zip(target)
                    .enumerate()
                    .map(|(i, (a, b))| (i as f64 + 1.0) * (a - b).powi(2))
                    .sum()
            },
            [0.0; 4],
            [0.1; 4],
            1e-16,
            5000,
        );
        for (a, b) in m.x.iter().zip(target) {
            assert!((a - b).abs() < 1e-5, "{m:?}");
        }
    }

    #[test]
    fn nan_objective_is_treated_as_infinite() {
        let m = nelder_mead(
            |x: &[f64; 1]| {
                if x[0] < 0.0 {
                    f64::NAN
                } else {
                    (x[0] - 0.5).powi(2)
                }
            },
            [0.2],
            [0.1],
            1e-14,
            500,
        );
        assert!((m.x[0] - 0.5).abs() < 1e-5);
    }
}
