//! A small d-dimensional convex hull (quickhull over simplicial facets).
//!
//! No pure-Rust crate computes hulls above 3-D (`docs/design.md` §2.9), and the Ferrari–Canny ε needs
//! the hull of a 6-D wrench set. This is the quickhull of C. B. Barber, D. P. Dobkin and
//! H. Huhdanpaa, *The Quickhull Algorithm for Convex Hulls*, ACM TOMS 22(4), 1996
//! (doi:10.1145/235815.235821), without facet merging: every facet is a simplex of `D`
//! input points; a non-simplicial face of the true hull comes out triangulated into several
//! simplicial facets on the same hyperplane.
//!
//! Robustness comes from one absolute distance tolerance `tol`:
//! * a point is *outside* a facet only if it lies more than `tol` beyond its hyperplane, so
//!   points coplanar with the hull (within `tol`) are never added (no zero-height facets);
//! * a facet is *visible* from the point being added under the same rule;
//! * the initial simplex is built greedily (each new vertex the farthest point from the
//!   affine hull of the previous ones); if no point is farther than `tol` the input is
//!   rank-deficient and the result is [`HullResult::Degenerate`] with its affine rank.
//!
//! The result is exact up to `tol`: every input point lies at most `tol` beyond every
//! facet hyperplane. [`nearest_facet`] runs the same steps as an expanding polytope that
//! builds only the part of the hull near the facet nearest the origin. Dimension is a const generic (`D = 6` for wrenches); the inner loops
//! run on fixed-size arrays and scratch vectors reused across iterations (and across calls
//! with [`nearest_facet_in`] and a [`HullWorkspace`]).
//!
//! Adjacency is explicit (each facet knows its `D` neighbours), so adding a point walks
//! rather than searches: the visible facets by breadth-first search from the facet it is
//! beyond, the horizon as the visible facets' slots with invisible neighbours, and the new
//! facets' mutual neighbours directly when they come from one visible facet, otherwise by
//! rotating about their horizon subridge (see `add_point`).

/// "No facet / no point" marker in the index links.
const NONE: u32 = u32::MAX;

/// One facet of a [`ConvexHull`]: the simplex of `D` input points on the hyperplane
/// `normal · x = offset`, with the hull on the side `normal · x ≤ offset`.
#[derive(Debug, Clone, PartialEq)]
pub struct Facet<const D: usize> {
    /// Indices into the input points of the facet's `D` vertices.
    pub vertices: [usize; D],
    /// Outward unit normal.
    pub normal: [f64; D],
    /// Offset of the hyperplane: `normal · v = offset` for each vertex `v` (least-squares
    /// mean over the vertices). The signed distance of the origin to the inside is `offset`.
    pub offset: f64,
}

/// A full-dimensional convex hull.
#[derive(Debug, Clone)]
pub struct ConvexHull<const D: usize> {
    /// The simplicial facets (a non-simplicial face appears as several coplanar facets).
    pub facets: Vec<Facet<D>>,
    /// A point strictly inside the hull (centroid of the initial simplex).
    pub interior: [f64; D],
}

/// Outcome of [`convex_hull`].
#[derive(Debug, Clone)]
pub enum HullResult<const D: usize> {
    /// The points span `D` dimensions; the hull has nonempty interior.
    Full(ConvexHull<D>),
    /// The points lie (within the tolerance) in an affine subspace of dimension `rank < D`;
    /// `rank = 0` also covers no points at all.
    Degenerate {
        /// Affine dimension of the point set found before the span stopped growing.
        rank: usize,
    },
    /// Numerical breakdown (horizon not a closed ridge cycle or a degenerate new facet).
    /// Not expected within the documented tolerances; a result, never a panic.
    Failed {
        /// What broke.
        reason: &'static str,
    },
}

/// Convex hull of `points` with absolute distance tolerance `tol` (> 0; see the module
/// docs). Non-finite coordinates or a non-positive tolerance give [`HullResult::Failed`].
pub fn convex_hull<const D: usize>(points: &[[f64; D]], tol: f64) -> HullResult<D> {
    Builder::new(points, tol, HullWorkspace::default()).run()
}

/// Outcome of [`nearest_facet`].
#[derive(Debug, Clone)]
pub enum NearestFacetResult<const D: usize> {
    /// A facet of the hull of all points (every point at most `tol` beyond its hyperplane)
    /// with the smallest offset among the facets of the partial hull built to find it.
    Found {
        /// The facet; its offset is the origin's distance to the hull boundary when
        /// positive (see [`nearest_facet`]).
        facet: Facet<D>,
        /// Simplicial facets of the partial hull when the facet was certified.
        facets: usize,
        /// Points added to the partial hull (the initial simplex's `D + 1` included).
        vertices: usize,
    },
    /// As [`HullResult::Degenerate`] (the same initial simplex as [`convex_hull`]).
    Degenerate {
        /// Affine dimension of the point set.
        rank: usize,
    },
    /// Numerical breakdown, as [`HullResult::Failed`].
    Failed {
        /// What broke.
        reason: &'static str,
    },
}

/// The hull facet nearest the origin by an expanding polytope (EPA, as in collision
/// detection; `docs/design.md` §2.9): from the initial simplex of [`convex_hull`], repeatedly
/// take the facet `F` of the partial hull with the smallest offset, query the support
/// point `argmaxⱼ n_F·pⱼ`, and stop when it lies at most `tol` beyond `F`; otherwise add it
/// (the quickhull step: visible facets removed, horizon coned to it). Only the region
/// near the nearest facet is ever refined.
///
/// When the certified facet's offset `d` is positive, the origin is inside the partial hull
/// `S`, so the inradius about the origin of the full hull `W ⊇ S` is at least `d`, and at
/// most `h_W(n_F) ≤ d + tol`: `d` is the distance from the origin to the boundary of `W`
/// (its minimum facet offset) up to `tol`, as [`ConvexHull::min_offset`] is. When `d ≤ 0`
/// the origin is on or outside `W` (the facet's hyperplane separates it, within `tol`), but
/// `F` need not be the facet of `W` with the smallest offset.
pub fn nearest_facet<const D: usize>(points: &[[f64; D]], tol: f64) -> NearestFacetResult<D> {
    nearest_facet_in(points, tol, &mut HullWorkspace::default())
}

/// [`nearest_facet`] with its storage taken from (and left in) `ws`, so that repeated calls
/// reusing one workspace allocate nothing once it has grown to the problem's size.
pub fn nearest_facet_in<const D: usize>(
    points: &[[f64; D]],
    tol: f64,
    ws: &mut HullWorkspace<D>,
) -> NearestFacetResult<D> {
    let mut builder = Builder::new(points, tol, std::mem::take(ws));
    builder.ridge_planes = true;
    let result = builder.expand_nearest();
    *ws = builder.into_workspace();
    result
}

/// Reusable storage of the hull builder (facets, links and scratch lists): see
/// [`nearest_facet_in`]. Contents between calls are meaningless; only capacity is kept.
#[derive(Debug, Default)]
pub struct HullWorkspace<const D: usize> {
    facets: Vec<WorkFacet<D>>,
    next_outside: Vec<u32>,
    visible: Vec<u32>,
    cone_of: Vec<(u32, u32, u8)>,
    pending: Vec<u32>,
    residual: Vec<[f64; D]>,
    is_vertex: Vec<bool>,
}

impl<const D: usize> ConvexHull<D> {
    /// Smallest facet offset: the distance from the origin to the hull boundary when the
    /// origin is inside (positive), ≤ 0 when it is on or outside the boundary. `None` for
    /// a hull without facets (impossible for a full hull, kept total).
    pub fn min_offset(&self) -> Option<&Facet<D>> {
        self.facets
            .iter()
            .min_by(|a, b| a.offset.total_cmp(&b.offset))
    }
}

/// The `D + 1` vertices of the initial simplex: `.0` then `.1`.
struct Simplex<const D: usize>([u32; D], u32);

impl<const D: usize> Simplex<D> {
    fn iter(&self) -> impl Iterator<Item = u32> + '_ {
        self.0.iter().copied().chain(std::iter::once(self.1))
    }
}

#[derive(Debug, Clone)]
struct WorkFacet<const D: usize> {
    vertices: [u32; D],
    /// `neighbors[i]` shares the ridge opposite `vertices[i]`.
    neighbors: [u32; D],
    normal: [f64; D],
    offset: f64,
    alive: bool,
    /// Head of this facet's outside-set linked list (through `Builder::next_outside`).
    outside: u32,
    furthest: u32,
    furthest_dist: f64,
    /// Iteration stamp of the last visibility test and its answer.
    stamp: u32,
    visible: bool,
    /// Distance of the point being added beyond this facet (set with `stamp`).
    dist: f64,
    /// While this facet is visible from the point being added: `cone[k]` is the new facet
    /// on its horizon ridge opposite `vertices[k]` (set only for horizon slots).
    cone: [u32; D],
}

struct Builder<'a, const D: usize> {
    pts: &'a [[f64; D]],
    tol: f64,
    interior: [f64; D],
    facets: Vec<WorkFacet<D>>,
    next_outside: Vec<u32>,
    // Scratch reused across iterations.
    visible: Vec<u32>,
    /// New facets of `add_point` (the facets pushed by it, `first_new..facets.len()`).
    first_new: u32,
    /// For each new facet: the visible facet of its horizon ridge, that facet's vertex the
    /// new facet replaced by the point, and its slot.
    cone_of: Vec<(u32, u32, u8)>,
    pending: Vec<u32>,
    /// Residuals of the points while the initial simplex is chosen.
    residual: Vec<[f64; D]>,
    /// Points of the partial hull ([`nearest_facet`]).
    is_vertex: Vec<bool>,
    /// New facets' planes from the two planes at their horizon ridge (checked on the
    /// vertices; Gram–Schmidt when the check fails) instead of Gram–Schmidt always.
    ridge_planes: bool,
}

#[inline]
fn dot<const D: usize>(a: &[f64; D], b: &[f64; D]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

#[inline]
fn sub<const D: usize>(a: &[f64; D], b: &[f64; D]) -> [f64; D] {
    std::array::from_fn(|i| a[i] - b[i])
}

/// Gradients of the barycentric coordinates `λ₀, …, λ_D` of the initial simplex `all`
/// (`all[0] = origin`), from the orthonormal `basis` its greedy construction produced:
/// `qₖ` is `all[k + 1] − origin` orthogonalised against `q₀, …, qₖ₋₁`, so the edge matrix
/// `M = [all[1] − origin, …, all[D] − origin]` is `Q T` with `T = QᵀM` upper triangular, and
/// `M⁻¹ = T⁻¹Qᵀ`: `∇λ_{c+1} = Σᵢ (T⁻¹)_{ci} qᵢ`, `∇λ₀ = −Σ_c ∇λ_{c+1}`. One triangular solve
/// for all `D + 1` facets instead of a Gram–Schmidt per facet. `None` if `T` has a
/// non-finite inverse (the caller then falls back to Gram–Schmidt).
fn simplex_gradients<const D: usize>(
    pts: &[[f64; D]],
    all: &Simplex<D>,
    origin: &[f64; D],
    basis: &[[f64; D]; D],
) -> Option<[[f64; D]; 8]> {
    if D + 1 > 8 {
        return None;
    }
    let mut t = [[0.0; D]; D];
    for c in 0..D {
        let u = sub(
            &pts[if c + 1 < D { all.0[c + 1] } else { all.1 } as usize],
            origin,
        );
        for (i, row) in t.iter_mut().enumerate().take(c + 1) {
            row[c] = dot(&basis[i], &u);
        }
    }
    // X = T⁻¹ (upper triangular) by back substitution, row by row from the last.
    let mut x = [[0.0; D]; D];
    for c in (0..D).rev() {
        let d = 1.0 / t[c][c];
        x[c][c] = d;
        // Row c is written from the rows below it (x[m][i], m > c): indices, not iterators.
        #[allow(clippy::needless_range_loop)]
        for i in c + 1..D {
            let s: f64 = (c + 1..=i).map(|m| t[c][m] * x[m][i]).sum();
            x[c][i] = -s * d;
        }
    }
    let mut g = [[0.0; D]; 8];
    for c in 0..D {
        let mut v = [0.0; D];
        for i in c..D {
            for (vk, qk) in v.iter_mut().zip(&basis[i]) {
                *vk += x[c][i] * qk;
            }
        }
        for (g0, vk) in g[0].iter_mut().zip(&v) {
            *g0 -= vk;
        }
        g[c + 1] = v;
    }
    g.iter().flatten().all(|x| x.is_finite()).then_some(g)
}

/// Remove from `v` its components along the orthonormal `basis` by modified Gram–Schmidt
/// and return the residual norm. A second pass runs when the first cancelled more than
/// half the norm (Kahan–Parlett "twice is enough": then the result is orthogonal to
/// working precision).
fn orthogonalise<const D: usize>(v: &mut [f64; D], basis: &[[f64; D]]) -> f64 {
    let before = dot(v, v);
    for pass in 0..2 {
        for q in basis {
            let c = dot(v, q);
            for (vi, qi) in v.iter_mut().zip(q) {
                *vi -= c * qi;
            }
        }
        let after = dot(v, v);
        if pass == 0 && after > 0.5 * before {
            return after.sqrt();
        }
    }
    dot(v, v).sqrt()
}

impl<'a, const D: usize> Builder<'a, D> {
    fn new(pts: &'a [[f64; D]], tol: f64, ws: HullWorkspace<D>) -> Self {
        // Sets of facet slots are bit masks in a `u32`.
        const { assert!(D <= 32, "hull dimension above 32") };
        let HullWorkspace {
            mut facets,
            mut next_outside,
            mut visible,
            mut cone_of,
            mut pending,
            mut residual,
            mut is_vertex,
        } = ws;
        facets.clear();
        facets.reserve(16 * D);
        next_outside.clear();
        next_outside.resize(pts.len(), NONE);
        visible.clear();
        cone_of.clear();
        pending.clear();
        residual.clear();
        is_vertex.clear();
        Self {
            pts,
            tol,
            interior: [0.0; D],
            facets,
            next_outside,
            visible,
            first_new: 0,
            cone_of,
            pending,
            residual,
            is_vertex,
            ridge_planes: false,
        }
    }

    /// The storage back, for the next call.
    fn into_workspace(self) -> HullWorkspace<D> {
        HullWorkspace {
            facets: self.facets,
            next_outside: self.next_outside,
            visible: self.visible,
            cone_of: self.cone_of,
            pending: self.pending,
            residual: self.residual,
            is_vertex: self.is_vertex,
        }
    }

    #[inline]
    fn dist(&self, f: u32, p: u32) -> f64 {
        let f = &self.facets[f as usize];
        dot(&f.normal, &self.pts[p as usize]) - f.offset
    }

    /// Hyperplane through the facet's vertices, normal oriented away from `interior`.
    // n = the part of (v₀ − interior) orthogonal to span{vₖ − v₀}; its norm is the distance
    // of the interior point from the hyperplane, bounded below because the interior point
    // stays strictly inside every intermediate hull.
    fn hyperplane(&self, vertices: &[u32; D]) -> Option<([f64; D], f64)> {
        let v0 = &self.pts[vertices[0] as usize];
        let mut basis = [[0.0; D]; D];
        for k in 1..D {
            let mut v = sub(&self.pts[vertices[k] as usize], v0);
            let scale = dot(&v, &v).sqrt();
            let r = orthogonalise(&mut v, &basis[..k - 1]);
            if !(r > 1e-12 * scale && r > 0.0) {
                return None;
            }
            basis[k - 1] = v.map(|x| x / r);
        }
        let mut n = sub(v0, &self.interior);
        let r = orthogonalise(&mut n, &basis[..D - 1]);
        if !(r > 0.0 && r.is_finite()) {
            return None;
        }
        let n = n.map(|x| x / r);
        let offset = vertices
            .iter()
            .map(|&v| dot(&n, &self.pts[v as usize]))
            .sum::<f64>()
            / D as f64;
        Some((n, offset))
    }

    /// The plane of the new facet through a horizon ridge and `p`, from the planes of the
    /// ridge's visible facet `v` and its invisible neighbour `nb` (normal and distance of `p`
    /// beyond it, as the visibility search computed them in `WorkFacet::dist`): both planes
    /// contain the ridge, so the new normal is `d_v·n_nb − d_nb·n_v` (zero on `p`, oriented
    /// away from the interior). Accepted only if all `D` vertices lie on it within
    /// `1e-3·tol`; `None` otherwise (then Gram–Schmidt decides).
    #[inline]
    fn ridge_plane(
        &self,
        vertices: &[u32; D],
        (n_v, d_v): (&[f64; D], f64),
        (n_nb, d_nb): (&[f64; D], f64),
    ) -> Option<([f64; D], f64)> {
        self.checked_plane(
            vertices,
            std::array::from_fn(|i| d_v * n_nb[i] - d_nb * n_v[i]),
        )
    }

    /// The plane with normal along `n` (any length, pointing away from the interior)
    /// through `vertices`: `None` unless all of them lie on it within `1e-3·tol` and the
    /// interior point is strictly inside.
    #[inline(always)]
    fn checked_plane(&self, vertices: &[u32; D], n: [f64; D]) -> Option<([f64; D], f64)> {
        let len = dot(&n, &n).sqrt();
        if !(len > 0.0 && len.is_finite()) {
            return None;
        }
        // Heights along the raw n, so they do not wait for the square root and the
        // normalisation (a latency chain per new facet); all compared scaled by `len`.
        let mut heights = [0.0; D];
        for (h, &v) in heights.iter_mut().zip(vertices) {
            *h = dot(&n, &self.pts[v as usize]);
        }
        let raw_offset = heights.iter().sum::<f64>() / D as f64;
        let spread = heights
            .iter()
            .map(|h| (h - raw_offset).abs())
            .fold(0.0, f64::max);
        let inside = dot(&n, &self.interior) < raw_offset;
        let inv = 1.0 / len;
        (spread <= 1e-3 * self.tol * len && inside)
            .then_some((n.map(|x| x * inv), raw_offset * inv))
    }

    fn push_plane(
        &mut self,
        vertices: [u32; D],
        neighbors: [u32; D],
        (normal, offset): ([f64; D], f64),
    ) -> u32 {
        self.facets.push(WorkFacet {
            vertices,
            neighbors,
            normal,
            offset,
            alive: true,
            outside: NONE,
            furthest: NONE,
            furthest_dist: 0.0,
            stamp: 0,
            visible: false,
            dist: 0.0,
            cone: [NONE; D],
        });
        (self.facets.len() - 1) as u32
    }

    fn add_outside(&mut self, f: u32, p: u32, d: f64) {
        let fw = &mut self.facets[f as usize];
        self.next_outside[p as usize] = fw.outside;
        fw.outside = p;
        if fw.furthest == NONE || d > fw.furthest_dist {
            fw.furthest = p;
            fw.furthest_dist = d;
        }
    }

    /// Validate the input, build the initial simplex (the same for [`convex_hull`] and
    /// [`nearest_facet`], so both agree on the rank) and its `D + 1` facets. `Err` is the
    /// final answer for invalid or rank-deficient input; `Ok` holds the simplex's vertices.
    fn start(&mut self) -> Result<Simplex<D>, HullResult<D>> {
        let bad_tol = self.tol.is_nan() || self.tol <= 0.0;
        let failed = HullResult::Failed {
            reason: "non-finite coordinate or non-positive tolerance",
        };
        let Some(&first) = self.pts.first() else {
            return Err(if bad_tol {
                failed
            } else {
                HullResult::Degenerate { rank: 0 }
            });
        };
        // One pass for the finiteness check (`0·x` is ±0 exactly when x is finite, NaN
        // otherwise) and the coordinates' extremes (`min`/`max` as the select chains
        // `if x < m { x } else { m }`, which vectorise).
        let (mut min, mut max, mut nonfinite) = (first, first, [0.0; D]);
        for p in self.pts {
            for a in 0..D {
                nonfinite[a] += p[a] * 0.0;
                min[a] = if p[a] < min[a] { p[a] } else { min[a] };
                max[a] = if p[a] > max[a] { p[a] } else { max[a] };
            }
        }
        if nonfinite.iter().any(|&x| x != 0.0) || bad_tol {
            return Err(failed);
        }
        // Initial simplex: first the two extremes along the axis of largest spread, then
        // repeatedly the point farthest from the affine hull of those chosen. The extreme
        // points are the first attaining the extreme value (those a strict-comparison scan
        // keeps).
        let mut simplex = [0u32; D];
        let mut axis_best = (0.0, 0, 0);
        for a in 0..D {
            let spread = max[a] - min[a];
            if spread > axis_best.0 {
                let at = |v: f64| self.pts.iter().position(|p| p[a] == v).unwrap_or(0);
                axis_best = (spread, at(min[a]), at(max[a]));
            }
        }
        if axis_best.0 <= self.tol {
            return Err(HullResult::Degenerate { rank: 0 });
        }
        simplex[0] = axis_best.1 as u32;
        let origin = self.pts[axis_best.1];
        let mut basis = [[0.0; D]; D];
        {
            let mut v = sub(&self.pts[axis_best.2], &origin);
            let r = orthogonalise(&mut v, &[]);
            basis[0] = v.map(|x| x / r);
        }
        let mut chosen = 1usize; // basis vectors so far
        let mut extra = axis_best.2 as u32;
        // Residuals of every point against the basis so far, one modified Gram–Schmidt
        // step per new basis vector (the first pass of `orthogonalise`, done
        // incrementally); the winner's residual is then recomputed in full (second pass
        // included) for its basis vector.
        let mut residual = std::mem::take(&mut self.residual);
        residual.clear();
        residual.extend(self.pts.iter().map(|p| sub(p, &origin)));
        while chosen < D {
            let q = basis[chosen - 1];
            let mut best = (0.0, NONE);
            for (i, v) in residual.iter_mut().enumerate() {
                let c = dot(v, &q);
                for (vi, qi) in v.iter_mut().zip(&q) {
                    *vi -= c * qi;
                }
                let r = dot(v, v);
                if r > best.0 {
                    best = (r, i as u32);
                }
            }
            let mut v = [0.0; D];
            let r = match best.1 {
                NONE => 0.0,
                i => {
                    v = sub(&self.pts[i as usize], &origin);
                    orthogonalise(&mut v, &basis[..chosen])
                }
            };
            if r <= self.tol {
                self.residual = residual;
                return Err(HullResult::Degenerate { rank: chosen });
            }
            simplex[chosen] = extra;
            extra = best.1;
            basis[chosen] = v.map(|x| x / r);
            chosen += 1;
        }
        self.residual = residual;
        // Vertices: simplex[0..D] plus `extra` (the D+1-th).
        let all = Simplex(simplex, extra);
        for (k, c) in self.interior.iter_mut().enumerate() {
            *c = all.iter().map(|v| self.pts[v as usize][k]).sum::<f64>() / (D + 1) as f64;
        }
        let gradients = match self.ridge_planes {
            true => simplex_gradients(self.pts, &all, &origin, &basis),
            false => None,
        };
        // Facet i omits vertex all[i]; its neighbour opposite all[j] is facet j.
        for i in 0..=D {
            let neighbors: [u32; D] = std::array::from_fn(|s| (s + usize::from(s >= i)) as u32);
            let vertices = neighbors.map(|j| all.0.get(j as usize).copied().unwrap_or(all.1));
            // λᵢ vanishes on facet i and is positive inside, so −∇λᵢ points out.
            let plane = gradients
                .as_ref()
                .and_then(|g| self.checked_plane(&vertices, g[i].map(|x| -x)));
            let Some(plane) = plane.or_else(|| self.hyperplane(&vertices)) else {
                return Err(HullResult::Failed {
                    reason: "degenerate initial simplex",
                });
            };
            self.push_plane(vertices, neighbors, plane);
        }
        Ok(all)
    }

    fn run(mut self) -> HullResult<D> {
        let n = self.pts.len();
        let all = match self.start() {
            Ok(all) => all,
            Err(done) => return done,
        };
        let mut in_simplex = vec![false; n];
        for v in all.iter() {
            in_simplex[v as usize] = true;
        }
        for p in 0..n as u32 {
            if in_simplex[p as usize] {
                continue;
            }
            let mut best = (self.tol, NONE);
            for f in 0..=D as u32 {
                let d = self.dist(f, p);
                if d > best.0 {
                    best = (d, f);
                }
            }
            if best.1 != NONE {
                self.add_outside(best.1, p, best.0);
            }
        }
        self.pending.extend(0..=D as u32);

        let mut stamp = 0u32;
        while let Some(f0) = self.pending.pop() {
            let fw = &self.facets[f0 as usize];
            if !fw.alive || fw.outside == NONE {
                continue;
            }
            let p = fw.furthest;
            stamp += 1;
            if let Err(reason) = self.add_point(f0, p, stamp) {
                return HullResult::Failed { reason };
            }
        }

        let facets = self
            .facets
            .iter()
            .filter(|f| f.alive)
            .map(|f| Facet {
                vertices: f.vertices.map(|v| v as usize),
                normal: f.normal,
                offset: f.offset,
            })
            .collect();
        HullResult::Full(ConvexHull {
            facets,
            interior: self.interior,
        })
    }

    /// [`nearest_facet`]'s loop on the builder (no outside sets: every support query scans
    /// all points, which are few).
    fn expand_nearest(&mut self) -> NearestFacetResult<D> {
        let all = match self.start() {
            Ok(all) => all,
            Err(HullResult::Degenerate { rank }) => return NearestFacetResult::Degenerate { rank },
            Err(HullResult::Failed { reason }) => return NearestFacetResult::Failed { reason },
            Err(HullResult::Full(_)) => {
                return NearestFacetResult::Failed {
                    reason: "start finished a hull",
                };
            }
        };
        self.is_vertex.clear();
        self.is_vertex.resize(self.pts.len(), false);
        for v in all.iter() {
            self.is_vertex[v as usize] = true;
        }
        let mut vertices = D + 1;
        let mut alive = D + 1;
        let mut stamp = 0u32;
        loop {
            // A linear scan: the few iterations (≈ 4 points added on a triple) make a heap
            // dearer than scanning the facets.
            let mut nearest = (f64::INFINITY, NONE);
            for (i, f) in self.facets.iter().enumerate() {
                if f.alive && f.offset < nearest.0 {
                    nearest = (f.offset, i as u32);
                }
            }
            let f0 = nearest.1;
            if f0 == NONE {
                return NearestFacetResult::Failed {
                    reason: "hull without facets",
                };
            }
            let mut support = (f64::NEG_INFINITY, NONE);
            let (n0, o0) = {
                let f = &self.facets[f0 as usize];
                (f.normal, f.offset)
            };
            for (p, x) in self.pts.iter().enumerate() {
                let d = dot(&n0, x) - o0;
                if d > support.0 {
                    support = (d, p as u32);
                }
            }
            if support.0 <= self.tol {
                let f = &self.facets[f0 as usize];
                return NearestFacetResult::Found {
                    facet: Facet {
                        vertices: f.vertices.map(|v| v as usize),
                        normal: f.normal,
                        offset: f.offset,
                    },
                    facets: alive,
                    vertices,
                };
            }
            let p = support.1;
            if self.is_vertex[p as usize] {
                // A vertex of the partial hull beyond one of its facets: round-off broke
                // convexity.
                return NearestFacetResult::Failed {
                    reason: "support point is already a hull vertex",
                };
            }
            stamp += 1;
            if let Err(reason) = self.add_point(f0, p, stamp) {
                return NearestFacetResult::Failed { reason };
            }
            self.is_vertex[p as usize] = true;
            vertices += 1;
            alive = alive + self.facets.len() - self.first_new as usize - self.visible.len();
        }
    }

    /// Add point `p` (outside facet `f0`): remove the facets it sees, cone the horizon to
    /// `p`, and hand the orphaned outside points to the new facets.
    fn add_point(&mut self, f0: u32, p: u32, stamp: u32) -> Result<(), &'static str> {
        // The facets' small arrays are copied into locals once per facet visited (one
        // bounds check each, no re-indexing of `self.facets` inside the slot loops).
        let pp = self.pts[p as usize];
        let tol = self.tol;
        // Visible region: breadth-first from f0 through visible facets.
        self.visible.clear();
        self.visible.push(f0);
        {
            let f = &mut self.facets[f0 as usize];
            f.dist = dot(&f.normal, &pp) - f.offset;
            f.stamp = stamp;
            f.visible = true;
        }
        let mut head = 0;
        while let Some(&v) = self.visible.get(head) {
            head += 1;
            let nbs = self.facets[v as usize].neighbors;
            for nb in nbs {
                let f = &mut self.facets[nb as usize];
                if f.stamp == stamp {
                    continue;
                }
                let d = dot(&f.normal, &pp) - f.offset;
                let vis = d > tol;
                f.stamp = stamp;
                f.visible = vis;
                f.dist = d;
                if vis {
                    self.visible.push(nb);
                }
            }
        }
        // Horizon ridges: (visible facet, slot k) whose neighbour across slot k is not
        // visible. The new facet keeps the visible facet's vertices with slot k → p, so its
        // neighbour opposite p is that invisible facet. Two horizon ridges (v, k), (v, i) of
        // one visible facet give new facets sharing the ridge v − {v[i], v[k]} + p (opposite
        // v[i] in the first, v[k] in the second): those links are set here, as the new
        // facets are pushed (their indices are known in advance), and only the links
        // between new facets of different visible facets are left to the walk below.
        self.first_new = self.facets.len() as u32;
        self.cone_of.clear();
        for vi in 0..self.visible.len() {
            let v = self.visible[vi];
            let (v_nbs, v_verts, n_v, d_v) = {
                let f = &self.facets[v as usize];
                (f.neighbors, f.vertices, f.normal, f.dist)
            };
            let mut cone = [NONE; D];
            let mut next = self.facets.len() as u32;
            for (c, &nb) in cone.iter_mut().zip(&v_nbs) {
                let nbf = &self.facets[nb as usize];
                if !(nbf.visible && nbf.stamp == stamp) {
                    *c = next;
                    next += 1;
                }
            }
            if next == self.facets.len() as u32 {
                continue;
            }
            for (k, &nb) in v_nbs.iter().enumerate() {
                if cone[k] == NONE {
                    continue;
                }
                let nbf = &self.facets[nb as usize];
                let mut vertices = v_verts;
                vertices[k] = p;
                let mut neighbors = cone;
                neighbors[k] = nb;
                // The invisible neighbour's slot towards v, to point it to the new facet.
                let slot = nbf.neighbors.iter().position(|&x| x == v);
                let plane = match self.ridge_planes {
                    true => self.ridge_plane(&vertices, (&n_v, d_v), (&nbf.normal, nbf.dist)),
                    false => None,
                };
                let nf = match plane.or_else(|| self.hyperplane(&vertices)) {
                    Some(plane) => self.push_plane(vertices, neighbors, plane),
                    None => return Err("degenerate new facet"),
                };
                debug_assert_eq!(nf, cone[k]);
                self.facets[nb as usize].neighbors[slot.ok_or("broken adjacency")?] = nf;
                self.cone_of.push((v, v_verts[k], k as u8));
            }
            self.facets[v as usize].cone = cone;
        }
        // The new facets' mutual neighbours, across the ridges through p, by walking the
        // old hull around each horizon subridge (no search): for new facet nf on horizon
        // ridge (v, k) and a slot i ≠ k, let S = v's vertices without v[i] and v[k] (D − 2
        // vertices, a face of the horizon). The facets of the old hull containing S form a
        // cycle; from v, cross the ridge opposite v[i] and keep rotating about S through
        // visible facets until the next facet is invisible. That last visible facet `cur`
        // and its crossing slot are a horizon ridge S ∪ {y}, whose new facet S ∪ {y, p}
        // shares the ridge S ∪ {p} with nf (opposite y in it, opposite v[i] in nf).
        let limit = self.visible.len();
        for (ni, nf) in (self.first_new..self.facets.len() as u32).enumerate() {
            let (v, y0, k) = self.cone_of[ni];
            let k = k as usize;
            // nf's unlinked slots (other than k, towards the invisible facet): those left
            // by the horizon and by the earlier walks' back links. The walks below write
            // only other facets' links, so the set is read once.
            let mut unlinked = self.facets[nf as usize]
                .neighbors
                .iter()
                .enumerate()
                .fold(0u32, |m, (i, &x)| m | (u32::from(x == NONE) << i));
            unlinked &= !(1 << k);
            let v_nbs = self.facets[v as usize].neighbors;
            while unlinked != 0 {
                let i = unlinked.trailing_zeros() as usize;
                unlinked &= unlinked - 1;
                // Unlinked, so v's neighbour across slot i is visible (the links towards
                // invisible ones were set with the horizon): step into it, then on until
                // the next crossing leaves the visible region. In the last visible facet
                // the crossing slot is `out` and y (its vertex off the ridge) is at slot z.
                let (mut cur, mut g, mut y) = (v, v_nbs[i], y0);
                let mut steps = 0;
                let (other, slot_y) = loop {
                    steps += 1;
                    if steps > limit {
                        return Err("horizon is not a closed ridge cycle");
                    }
                    let gf = &self.facets[g as usize];
                    debug_assert!(gf.visible && gf.stamp == stamp);
                    let z = gf
                        .neighbors
                        .iter()
                        .position(|&x| x == cur)
                        .ok_or("broken adjacency")?;
                    let out = gf
                        .vertices
                        .iter()
                        .position(|&x| x == y)
                        .ok_or("broken adjacency")?;
                    let h = gf.neighbors[out];
                    let hf = &self.facets[h as usize];
                    if !(hf.visible && hf.stamp == stamp) {
                        break (gf.cone[out], z);
                    }
                    y = gf.vertices[z];
                    cur = g;
                    g = h;
                };
                if other == nf {
                    return Err("horizon is not a closed ridge cycle");
                }
                let back = &mut self.facets[other as usize].neighbors[slot_y];
                if *back != NONE && *back != nf {
                    return Err("horizon is not a closed ridge cycle");
                }
                *back = nf;
                self.facets[nf as usize].neighbors[i] = other;
            }
        }
        // Orphaned outside points go to the first new facet they are beyond (as qhull
        // does; any outside facet is correct, the farthest only saves iterations): a point
        // beyond a removed facet and beyond no new facet is inside the new hull (Barber et
        // al. 1996, §3).
        // (The expanding polytope keeps no outside sets: then nothing is handed on.)
        let mut orphans = false;
        for vi in 0..self.visible.len() {
            let v = self.visible[vi] as usize;
            self.facets[v].alive = false;
            let mut q = self.facets[v].outside;
            self.facets[v].outside = NONE;
            orphans |= q != NONE;
            while q != NONE {
                let next = self.next_outside[q as usize];
                if q != p {
                    for nf in self.first_new..self.facets.len() as u32 {
                        let d = self.dist(nf, q);
                        if d > self.tol {
                            self.add_outside(nf, q, d);
                            break;
                        }
                    }
                }
                q = next;
            }
        }
        if orphans {
            for nf in self.first_new..self.facets.len() as u32 {
                if self.facets[nf as usize].outside != NONE {
                    self.pending.push(nf);
                }
            }
        }
        Ok(())
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use nalgebra::DMatrix;
    use rand::rngs::StdRng;
    use rand::{Rng, SeedableRng};

    /// Independent reference: every hyperplane through `D` affinely independent input
    /// points (null vector by SVD) that has all points on one side within `tol`, oriented
    /// with the points on the side `n·x ≤ offset`, de-duplicated. These are exactly the
    /// facet hyperplanes of the hull.
    pub(crate) fn brute_force_hyperplanes<const D: usize>(
        pts: &[[f64; D]],
        tol: f64,
    ) -> Vec<([f64; D], f64)> {
        let n = pts.len();
        let mut idx: Vec<usize> = (0..D).collect();
        let mut out: Vec<([f64; D], f64)> = Vec::new();
        loop {
            let mut m = DMatrix::<f64>::zeros(D, D);
            for k in 1..D {
                for c in 0..D {
                    m[(k - 1, c)] = pts[idx[k]][c] - pts[idx[0]][c];
                }
            }
            let svd = m.svd(false, true);
            let vt = svd.v_t.as_ref().unwrap();
            let mut order: Vec<usize> = (0..D).collect();
            order.sort_by(|&a, &b| svd.singular_values[a].total_cmp(&svd.singular_values[b]));
            // Rank D−1 of the differences: the second-smallest singular value is nonzero.
            if svd.singular_values[order[1]] > 1e-9 {
                let normal: [f64; D] = std::array::from_fn(|c| vt[(order[0], c)]);
                let off = dot(&normal, &pts[idx[0]]);
                let d: Vec<f64> = pts.iter().map(|p| dot(&normal, p) - off).collect();
                let (lo, hi) = d
                    .iter()
                    .fold((0.0f64, 0.0f64), |(l, h), &x| (l.min(x), h.max(x)));
                let plane = if hi <= tol {
                    Some((normal, off))
                } else if lo >= -tol {
                    Some((normal.map(|x| -x), -off))
                } else {
                    None
                };
                if let Some(pl) = plane
                    && !out.iter().any(|q| same_plane(q, &pl))
                {
                    out.push(pl);
                }
            }
            // Next D-subset in lexicographic order.
            let mut i = D;
            loop {
                if i == 0 {
                    return out;
                }
                i -= 1;
                if idx[i] < n - D + i {
                    idx[i] += 1;
                    for j in i + 1..D {
                        idx[j] = idx[j - 1] + 1;
                    }
                    break;
                }
            }
        }
    }

    pub(crate) fn same_plane<const D: usize>(a: &([f64; D], f64), b: &([f64; D], f64)) -> bool {
        let dn: f64 =
            a.0.iter()
                .zip(&b.0)
                .map(|(x, y)| (x - y).abs())
                .fold(0.0, f64::max);
        dn < 1e-7 && (a.1 - b.1).abs() < 1e-9
    }

    pub(crate) fn full<const D: usize>(r: HullResult<D>) -> ConvexHull<D> {
        match r {
            HullResult::Full(h) => h,
            other => panic!("expected a full hull, got {other:?}"),
        }
    }

    /// Distinct hyperplanes of a hull's facets.
    pub(crate) fn hull_hyperplanes<const D: usize>(h: &ConvexHull<D>) -> Vec<([f64; D], f64)> {
        let mut out: Vec<([f64; D], f64)> = Vec::new();
        for f in &h.facets {
            let pl = (f.normal, f.offset);
            if !out.iter().any(|q| same_plane(q, &pl)) {
                out.push(pl);
            }
        }
        out
    }

    /// Structural checks: every point inside every facet (within tol), every facet's
    /// vertices on its hyperplane, every input point extreme in the brute force is a vertex.
    pub(crate) fn check_valid<const D: usize>(h: &ConvexHull<D>, pts: &[[f64; D]], tol: f64) {
        for f in &h.facets {
            let nn = dot(&f.normal, &f.normal).sqrt();
            assert!((nn - 1.0).abs() < 1e-12);
            for &v in &f.vertices {
                assert!((dot(&f.normal, &pts[v]) - f.offset).abs() < 1e-9);
            }
            for p in pts {
                assert!(
                    dot(&f.normal, p) - f.offset <= tol + 1e-12,
                    "point outside facet"
                );
            }
            assert!(dot(&f.normal, &h.interior) < f.offset);
        }
    }

    pub(crate) fn compare_with_brute_force<const D: usize>(pts: &[[f64; D]], tol: f64) {
        let h = full(convex_hull(pts, tol));
        check_valid(&h, pts, tol);
        let mine = hull_hyperplanes(&h);
        let reference = brute_force_hyperplanes(pts, 1e-9);
        assert_eq!(mine.len(), reference.len(), "distinct facet hyperplanes");
        for pl in &reference {
            assert!(
                mine.iter().any(|q| same_plane(q, pl)),
                "facet missing: {pl:?}"
            );
        }
        let min_mine = h.min_offset().unwrap().offset;
        let min_ref = reference.iter().map(|p| p.1).fold(f64::INFINITY, f64::min);
        assert!((min_mine - min_ref).abs() < 1e-9, "{min_mine} vs {min_ref}");
    }

    fn random_points<const D: usize>(rng: &mut StdRng, n: usize, sphere: bool) -> Vec<[f64; D]> {
        (0..n)
            .map(|_| {
                let p: [f64; D] = std::array::from_fn(|_| rng.random_range(-1.0..1.0));
                if sphere {
                    let r = dot(&p, &p).sqrt();
                    p.map(|x| x / r)
                } else {
                    p
                }
            })
            .collect()
    }

    fn random_against_brute_force<const D: usize>(n: usize, trials: u64) {
        for seed in 0..trials {
            let mut rng = StdRng::seed_from_u64(1000 * D as u64 + seed);
            for sphere in [false, true] {
                let pts = random_points::<D>(&mut rng, n, sphere);
                compare_with_brute_force(&pts, 1e-10);
            }
        }
    }

    #[test]
    fn random_3d_matches_brute_force() {
        random_against_brute_force::<3>(30, 20);
    }

    #[test]
    fn random_4d_matches_brute_force() {
        random_against_brute_force::<4>(18, 15);
    }

    #[test]
    fn random_5d_matches_brute_force() {
        random_against_brute_force::<5>(15, 10);
    }

    #[test]
    fn random_6d_matches_brute_force() {
        random_against_brute_force::<6>(15, 10);
    }

    fn nearest<const D: usize>(pts: &[[f64; D]], tol: f64) -> (Facet<D>, usize) {
        match nearest_facet(pts, tol) {
            NearestFacetResult::Found { facet, facets, .. } => (facet, facets),
            other => panic!("expected a facet, got {other:?}"),
        }
    }

    /// The expanding polytope's nearest facet is the brute force's nearest hyperplane
    /// whenever the origin is inside, on random point sets in 3-D to 6-D (points around a
    /// shifted centre, so the origin is inside or outside); its facet supports every point.
    #[test]
    fn nearest_facet_matches_brute_force() {
        fn check<const D: usize>(n: usize, trials: u64) {
            let mut inside = 0;
            for seed in 0..trials {
                let mut rng = StdRng::seed_from_u64(77 * D as u64 + seed);
                let shift: [f64; D] = std::array::from_fn(|_| rng.random_range(-0.15..0.15));
                let pts: Vec<[f64; D]> = random_points::<D>(&mut rng, n, seed % 2 == 0)
                    .iter()
                    .map(|p| std::array::from_fn(|i| p[i] + shift[i]))
                    .collect();
                let (f, _) = nearest(&pts, 1e-10);
                for p in &pts {
                    assert!(dot(&f.normal, p) - f.offset <= 1e-10 + 1e-12);
                }
                let reference = brute_force_hyperplanes(&pts, 1e-9);
                let min_ref = reference.iter().map(|p| p.1).fold(f64::INFINITY, f64::min);
                if min_ref > 1e-9 {
                    inside += 1;
                    assert!(
                        (f.offset - min_ref).abs() < 1e-9,
                        "{} vs {min_ref}",
                        f.offset
                    );
                    assert!(
                        reference
                            .iter()
                            .any(|q| same_plane(q, &(f.normal, f.offset)))
                    );
                } else {
                    assert!(f.offset <= 1e-9);
                }
            }
            assert!(inside >= 2, "origin inside in {inside} of {trials}");
        }
        check::<3>(30, 20);
        check::<4>(18, 15);
        check::<6>(15, 10);
    }

    #[test]
    fn nearest_facet_of_structured_6d_polytopes() {
        let mut cross = Vec::new();
        for i in 0..6 {
            for s in [-1.0, 1.0] {
                let mut p = [0.0; 6];
                p[i] = s;
                cross.push(p);
            }
        }
        let (f, facets) = nearest(&cross, 1e-10);
        assert!((f.offset - 1.0 / 6f64.sqrt()).abs() < 1e-12);
        assert!(facets <= 64);
        // The hypercube [−1, 1]⁶ with coplanar extra points: inradius 1.
        let mut cube: Vec<[f64; 6]> = (0..64u32)
            .map(|b| std::array::from_fn(|i| if b >> i & 1 == 1 { 1.0 } else { -1.0 }))
            .collect();
        cube.extend(cross.iter().copied());
        cube.push([0.0; 6]);
        let (f, _) = nearest(&cube, 1e-10);
        assert!((f.offset - 1.0).abs() < 1e-12);
        assert_eq!(
            f.normal
                .iter()
                .filter(|x| (x.abs() - 1.0).abs() < 1e-12)
                .count(),
            1
        );
        assert!(matches!(
            nearest_facet(&[[1.0; 6]; 5], 1e-10),
            NearestFacetResult::Degenerate { rank: 0 }
        ));
    }

    #[test]
    fn cross_polytope_6d_inradius() {
        // conv{±eᵢ}: 2⁶ facets Σ sᵢxᵢ = 1, inradius 1/√6.
        let mut pts = Vec::new();
        for i in 0..6 {
            for s in [-1.0, 1.0] {
                let mut p = [0.0; 6];
                p[i] = s;
                pts.push(p);
            }
        }
        let h = full(convex_hull(&pts, 1e-10));
        check_valid(&h, &pts, 1e-10);
        assert_eq!(h.facets.len(), 64);
        for f in &h.facets {
            assert!((f.offset - 1.0 / 6f64.sqrt()).abs() < 1e-12);
        }
        compare_with_brute_force(&pts, 1e-10);
    }

    #[test]
    fn hypercube_6d_with_coplanar_points() {
        // [−1, 1]⁶: 12 facet hyperplanes xᵢ = ±1, inradius 1. Every facet holds 32 vertices
        // (heavily non-simplicial); add facet centres, edge midpoints and interior points.
        let mut pts: Vec<[f64; 6]> = (0..64u32)
            .map(|b| std::array::from_fn(|i| if b >> i & 1 == 1 { 1.0 } else { -1.0 }))
            .collect();
        for i in 0..6 {
            for s in [-1.0, 1.0] {
                let mut p = [0.0; 6];
                p[i] = s;
                pts.push(p);
            }
        }
        pts.push([1.0, 1.0, 1.0, 1.0, 1.0, 0.0]);
        pts.push([0.1, -0.2, 0.3, 0.0, 0.5, -0.9]);
        pts.push([0.0; 6]);
        let tol = 1e-10;
        let h = full(convex_hull(&pts, tol));
        check_valid(&h, &pts, tol);
        let planes = hull_hyperplanes(&h);
        assert_eq!(planes.len(), 12);
        for (n, off) in &planes {
            assert!((off - 1.0).abs() < 1e-12);
            assert_eq!(
                n.iter().filter(|x| (x.abs() - 1.0).abs() < 1e-12).count(),
                1
            );
        }
        // The simplicial facets tile each 5-cube facet exactly: per hyperplane their 5-volumes
        // (√det(MMᵀ)/5!, M the edge vectors) sum to 2⁵.
        for (n, off) in &planes {
            let vol: f64 = h
                .facets
                .iter()
                .filter(|f| same_plane(&(f.normal, f.offset), &(*n, *off)))
                .map(|f| {
                    let m = DMatrix::from_fn(5, 6, |r, c| {
                        pts[f.vertices[r + 1]][c] - pts[f.vertices[0]][c]
                    });
                    (&m * m.transpose()).determinant().sqrt() / 120.0
                })
                .sum();
            assert!((vol - 32.0).abs() < 1e-9, "facet volume {vol}");
        }
        assert!((h.min_offset().unwrap().offset - 1.0).abs() < 1e-12);
    }

    #[test]
    fn rank_deficient_input_is_degenerate() {
        let mut rng = StdRng::seed_from_u64(7);
        // 20 points in a random 4-flat of R⁶.
        let basis: Vec<[f64; 6]> = random_points::<6>(&mut rng, 4, false);
        let origin = [0.3, -0.1, 0.2, 0.0, 0.4, 0.1];
        let pts: Vec<[f64; 6]> = (0..20)
            .map(|_| {
                let c: [f64; 4] = std::array::from_fn(|_| rng.random_range(-1.0..1.0));
                std::array::from_fn(|i| origin[i] + (0..4).map(|k| c[k] * basis[k][i]).sum::<f64>())
            })
            .collect();
        assert!(matches!(
            convex_hull(&pts, 1e-10),
            HullResult::Degenerate { rank: 4 }
        ));
        assert!(matches!(
            convex_hull::<6>(&[], 1e-10),
            HullResult::Degenerate { rank: 0 }
        ));
        assert!(matches!(
            convex_hull(&[[1.0; 6]; 5], 1e-10),
            HullResult::Degenerate { rank: 0 }
        ));
        assert!(matches!(
            convex_hull(&[[0.0; 3], [1.0, 0.0, 0.0], [2.0, 0.0, 0.0]], 1e-10),
            HullResult::Degenerate { rank: 1 }
        ));
    }

    #[test]
    fn non_finite_input_fails_without_panic() {
        let pts = [[0.0, 0.0], [1.0, f64::NAN], [0.0, 1.0]];
        assert!(matches!(
            convex_hull(&pts, 1e-10),
            HullResult::Failed { .. }
        ));
        assert!(matches!(
            convex_hull(&[[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]], 0.0),
            HullResult::Failed { .. }
        ));
    }

    #[test]
    fn square_2d_exact() {
        let pts = [
            [0.0, 0.0],
            [1.0, 0.0],
            [1.0, 1.0],
            [0.0, 1.0],
            [0.5, 0.5],
            [0.5, 0.0],
        ];
        let h = full(convex_hull(&pts, 1e-12));
        assert_eq!(h.facets.len(), 4);
        compare_with_brute_force(&pts, 1e-12);
    }
}
