//! Drawing the panels with plotters on any backend (bitmap or SVG): the scene by the
//! painter's algorithm, and the wrist-trajectory plot of the paper's Figure 8.

use plotters::coord::Shift;
use plotters::prelude::*;

use super::geometry::{Facet, Framing, Rgb, SceneDrawing};
use super::view::Camera;
use crate::report::WristSample;

/// Font family every text uses (registered once from the embedded DejaVu Sans).
pub const FONT: &str = "sans-serif";

/// Margin around the drawing inside a panel (px).
const MARGIN: f64 = 16.0;
/// Height of a panel's title line (px).
const TITLE_HEIGHT: f64 = 24.0;
/// Facets are cut into pieces no longer than the framed extent over this.
const PIECES_PER_SPAN: f64 = 14.0;
/// Most pieces one facet is cut into.
const MAX_PIECES_PER_FACET: usize = 2048;
/// Border around the grasp when framing it, as a share of its larger extent.
const GRASP_PAD: f64 = 0.25;
/// Shading: the share of a facet's colour lit whatever its orientation.
const AMBIENT: f64 = 0.35;

type DrawResult = Result<(), String>;

fn err<E: std::fmt::Display>(e: E) -> String {
    e.to_string()
}

fn rgb(c: Rgb) -> RGBColor {
    RGBColor(c[0], c[1], c[2])
}

/// Screen placement of the scene: world → panel pixels.
struct Fit {
    camera: Camera,
    scale: f64,
    origin: [f64; 2],
    /// Larger screen extent of the framed points (m, before padding).
    world_span: f64,
}

impl Fit {
    /// Fits the projection of `drawing`'s points for `framing` into a `w × h` panel below
    /// its title, keeping the aspect ratio (with a [`GRASP_PAD`] border around the grasp).
    fn new(camera: Camera, drawing: &SceneDrawing, framing: Framing, w: f64, h: f64) -> Self {
        let mut lo = [f64::INFINITY; 2];
        let mut hi = [f64::NEG_INFINITY; 2];
        for p in drawing.points(framing) {
            let s = camera.project(p);
            for k in 0..2 {
                lo[k] = lo[k].min(s[k]);
                hi[k] = hi[k].max(s[k]);
            }
        }
        if !lo[0].is_finite() {
            lo = [-1.0, -1.0];
            hi = [1.0, 1.0];
        }
        let world_span = (hi[0] - lo[0]).max(hi[1] - lo[1]).max(1e-6);
        if framing == Framing::Grasp {
            let pad = GRASP_PAD * (hi[0] - lo[0]).max(hi[1] - lo[1]);
            lo = lo.map(|v| v - pad);
            hi = hi.map(|v| v + pad);
        }
        let (aw, ah) = (w - 2.0 * MARGIN, h - 2.0 * MARGIN - TITLE_HEIGHT);
        let span = [(hi[0] - lo[0]).max(1e-9), (hi[1] - lo[1]).max(1e-9)];
        let scale = (aw / span[0]).min(ah / span[1]).max(1e-9);
        // Centre the drawing in the available area.
        let origin = [
            MARGIN + (aw - span[0] * scale) / 2.0 - lo[0] * scale,
            MARGIN + TITLE_HEIGHT + (ah - span[1] * scale) / 2.0 + hi[1] * scale,
        ];
        Self {
            camera,
            scale,
            origin,
            world_span,
        }
    }

    /// The part of a convex polygon that projects into the `w × h` panel (plus a few
    /// pixels): the polygon clipped by the four world planes bounding the view
    /// (Sutherland–Hodgman; the projection is linear, so clipping in the world is exact).
    fn clip_to_panel(
        &self,
        points: &[nalgebra::Point3<f64>],
        w: f64,
        h: f64,
    ) -> Vec<nalgebra::Point3<f64>> {
        let slack = 4.0 / self.scale;
        let (x0, x1) = (
            -self.origin[0] / self.scale,
            (w - self.origin[0]) / self.scale,
        );
        let (y0, y1) = (
            (self.origin[1] - h) / self.scale,
            self.origin[1] / self.scale,
        );
        let c = &self.camera;
        // Keep dir·p ≤ bound for each side.
        let sides = [
            (c.right, x1 + slack),
            (-c.right, -(x0 - slack)),
            (c.up, y1 + slack),
            (-c.up, -(y0 - slack)),
        ];
        let mut poly = points.to_vec();
        for (dir, bound) in sides {
            if poly.is_empty() {
                break;
            }
            let inside = |p: &nalgebra::Point3<f64>| dir.dot(&p.coords) - bound;
            let mut out = Vec::with_capacity(poly.len() + 1);
            for k in 0..poly.len() {
                let (a, b) = (poly[k], poly[(k + 1) % poly.len()]);
                let (fa, fb) = (inside(&a), inside(&b));
                if fa <= 0.0 {
                    out.push(a);
                }
                if (fa <= 0.0) != (fb <= 0.0) {
                    out.push(a + (b - a) * (fa / (fa - fb)));
                }
            }
            poly = out;
        }
        poly
    }

    fn pixel(&self, p: &nalgebra::Point3<f64>) -> (i32, i32) {
        let s = self.camera.project(p);
        (
            (self.origin[0] + s[0] * self.scale).round() as i32,
            (self.origin[1] - s[1] * self.scale).round() as i32,
        )
    }
}

/// A facet, or a piece of one, ready to draw.
struct Piece {
    points: Vec<nalgebra::Point3<f64>>,
    color: RGBColor,
    /// Outline it (whole facets only: the cuts inside a facet stay invisible).
    outline: bool,
    /// Centroid depth (larger is nearer).
    depth: f64,
}

impl Piece {
    fn new(
        points: Vec<nalgebra::Point3<f64>>,
        color: RGBColor,
        outline: bool,
        camera: &Camera,
    ) -> Self {
        let depth = points.iter().map(|p| camera.depth(p)).sum::<f64>() / points.len() as f64;
        Self {
            points,
            color,
            outline,
            depth,
        }
    }
}

/// Splits a triangle at the middle of its longest edge until no edge is over `longest`.
fn split_triangle(
    t: [nalgebra::Point3<f64>; 3],
    longest: f64,
    out: &mut Vec<[nalgebra::Point3<f64>; 3]>,
) {
    let lengths = [
        (t[1] - t[0]).norm(),
        (t[2] - t[1]).norm(),
        (t[0] - t[2]).norm(),
    ];
    let (k, max) =
        lengths.iter().copied().enumerate().fold(
            (0, 0.0),
            |best, (i, l)| if l > best.1 { (i, l) } else { best },
        );
    // The cap bounds the depth of recursion whatever `longest` is.
    if max <= longest || out.len() >= MAX_PIECES_PER_FACET {
        out.push(t);
        return;
    }
    let (a, b, c) = (t[k], t[(k + 1) % 3], t[(k + 2) % 3]);
    let m = nalgebra::center(&a, &b);
    split_triangle([a, m, c], longest, out);
    split_triangle([m, b, c], longest, out);
}

/// Lambert shading toward a light above and to the left of the camera.
fn shade(facet: &Facet, camera: &Camera) -> RGBColor {
    let light = (camera.toward_camera + camera.up * 0.6 - camera.right * 0.4).normalize();
    let lit = AMBIENT + (1.0 - AMBIENT) * facet.normal.dot(&light).max(0.0);
    let c = facet
        .color
        .map(|v| (f64::from(v) * lit).round().clamp(0.0, 255.0) as u8);
    rgb(c)
}

/// The scene panel: facets facing the camera, far to near (painter's algorithm), then the
/// translucent grasp plane, strokes and dots on top, and the title.
pub fn scene_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    drawing: &SceneDrawing,
    camera: Camera,
    framing: Framing,
    title: &str,
) -> DrawResult {
    let (w, h) = area.dim_in_pixel();
    let fit = Fit::new(camera, drawing, framing, f64::from(w), f64::from(h));
    // Large facets (table tops, arm links) are cut into pieces no longer than a fraction
    // of the framed extent, so that sorting by centroid depth orders them right.
    let longest = fit.world_span / PIECES_PER_SPAN;
    let (pw, ph) = (f64::from(w), f64::from(h));
    let mut pieces: Vec<Piece> = Vec::new();
    for (k, facet) in drawing.facets.iter().enumerate() {
        if facet.normal.dot(&camera.toward_camera) <= 1e-9 {
            continue; // facing away
        }
        let color = shade(facet, &camera);
        if k < drawing.object_facets || facet.points.len() < 3 {
            pieces.push(Piece::new(facet.points.clone(), color, true, &camera));
            continue;
        }
        // Only the part inside the panel is cut up (and drawn).
        let visible = fit.clip_to_panel(&facet.points, pw, ph);
        if visible.len() < 3 {
            continue;
        }
        let mut triangles = Vec::new();
        for j in 1..visible.len() - 1 {
            split_triangle(
                [visible[0], visible[j], visible[j + 1]],
                longest,
                &mut triangles,
            );
        }
        if triangles.len() == visible.len() - 2 {
            let outline = visible.len() == facet.points.len();
            pieces.push(Piece::new(visible, color, outline, &camera));
        } else {
            pieces.extend(
                triangles
                    .into_iter()
                    .map(|t| Piece::new(t.to_vec(), color, false, &camera)),
            );
        }
    }
    pieces.sort_by(|a, b| a.depth.total_cmp(&b.depth));
    for piece in pieces {
        let px: Vec<(i32, i32)> = piece.points.iter().map(|p| fit.pixel(p)).collect();
        area.draw(&Polygon::new(px.clone(), piece.color.filled()))
            .map_err(err)?;
        // Whole facets get a thin darker outline, which keeps the edges of same-coloured
        // facets readable; pieces one in their own colour, which closes the seams between
        // them.
        let edge = if piece.outline {
            piece.color.mix(0.9)
        } else {
            piece.color.to_rgba()
        };
        let mut outline = px;
        outline.push(outline[0]);
        area.draw(&PathElement::new(outline, edge.stroke_width(1)))
            .map_err(err)?;
    }
    if let Some(plane) = &drawing.plane {
        let px: Vec<(i32, i32)> = plane.iter().map(|p| fit.pixel(p)).collect();
        let color = rgb(super::geometry::PLANE_COLOR);
        area.draw(&Polygon::new(px.clone(), color.mix(0.3).filled()))
            .map_err(err)?;
        let mut outline = px;
        outline.push(outline[0]);
        area.draw(&PathElement::new(outline, color.stroke_width(2)))
            .map_err(err)?;
    }
    for stroke in &drawing.strokes {
        let px: Vec<(i32, i32)> = stroke.points.iter().map(|p| fit.pixel(p)).collect();
        let style = rgb(stroke.color).stroke_width(stroke.width);
        area.draw(&PathElement::new(px.clone(), style))
            .map_err(err)?;
        if stroke.arrow && px.len() >= 2 {
            arrow_head(area, px[px.len() - 2], px[px.len() - 1], rgb(stroke.color))?;
        }
    }
    for dot in &drawing.dots {
        let at = fit.pixel(&dot.at);
        area.draw(&Circle::new(at, dot.radius, rgb(dot.color).filled()))
            .map_err(err)?;
        area.draw(&Circle::new(at, dot.radius, BLACK.stroke_width(1)))
            .map_err(err)?;
    }
    title_text(area, title)
}

fn arrow_head<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    from: (i32, i32),
    to: (i32, i32),
    color: RGBColor,
) -> DrawResult {
    let (dx, dy) = (f64::from(to.0 - from.0), f64::from(to.1 - from.1));
    let len = dx.hypot(dy);
    if len < 1.0 {
        return Ok(());
    }
    let (ux, uy) = (dx / len, dy / len);
    let size = 10.0_f64.min(len);
    let back = (f64::from(to.0) - ux * size, f64::from(to.1) - uy * size);
    let side = (-uy * size * 0.45, ux * size * 0.45);
    let corner = |s: f64| {
        (
            (back.0 + s * side.0).round() as i32,
            (back.1 + s * side.1).round() as i32,
        )
    };
    area.draw(&Polygon::new(
        vec![to, corner(1.0), corner(-1.0)],
        color.filled(),
    ))
    .map_err(err)
}

fn title_text<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, title: &str) -> DrawResult {
    let (w, _) = area.dim_in_pixel();
    area.draw(&Rectangle::new(
        [(0, 0), (w as i32, TITLE_HEIGHT as i32)],
        WHITE.filled(),
    ))
    .map_err(err)?;
    area.draw(&Text::new(
        title.to_string(),
        (MARGIN as i32, 6),
        (FONT, 15).into_font().color(&BLACK),
    ))
    .map_err(err)
}

/// The wrist-trajectory panel (the paper's Figure 8): the wrist's x, y and z displacement
/// from its first sample (mm) against the iteration, all rounds in sequence, with a dashed
/// line where each grasp adjustment (§4.3) starts a new round.
pub fn wrist_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    samples: &[WristSample],
) -> DrawResult {
    if samples.is_empty() {
        return title_text(area, "Wrist trajectory: none (no candidate ran)");
    }
    let start = samples[0].position;
    let series: Vec<Vec<(f64, f64)>> = (0..3)
        .map(|axis| {
            samples
                .iter()
                .enumerate()
                .map(|(i, s)| (i as f64, (s.position[axis] - start[axis]) * 1000.0))
                .collect()
        })
        .collect();
    let (mut lo, mut hi) = (0.0_f64, 0.0_f64);
    for (_, v) in series.iter().flatten() {
        lo = lo.min(*v);
        hi = hi.max(*v);
    }
    let pad = ((hi - lo) * 0.08).max(0.5);
    let last = (samples.len() - 1).max(1) as f64;
    let mut chart = ChartBuilder::on(area)
        .caption(
            "Wrist position − start (mm) vs iteration (Fig. 8)",
            (FONT, 15),
        )
        .margin(12)
        .x_label_area_size(32)
        .y_label_area_size(48)
        .build_cartesian_2d(0.0..last, (lo - pad)..(hi + pad))
        .map_err(err)?;
    chart
        .configure_mesh()
        .x_label_formatter(&|v| format!("{v:.0}"))
        .x_desc("iteration (all rounds)")
        .y_desc("mm")
        .label_style((FONT, 12))
        .axis_desc_style((FONT, 12))
        .light_line_style(RGBColor(235, 235, 235))
        .draw()
        .map_err(err)?;
    for (i, pair) in samples.windows(2).enumerate() {
        if pair[1].round != pair[0].round {
            let x = (i + 1) as f64;
            chart
                .draw_series(DashedLineSeries::new(
                    vec![(x, lo - pad), (x, hi + pad)],
                    5,
                    4,
                    RGBColor(120, 120, 120).stroke_width(1),
                ))
                .map_err(err)?;
        }
    }
    let colors = [
        RGBColor(210, 40, 40),
        RGBColor(30, 150, 50),
        RGBColor(40, 70, 210),
    ];
    for (axis, name) in ["x", "y", "z"].iter().enumerate() {
        let color = colors[axis];
        chart
            .draw_series(LineSeries::new(series[axis].clone(), color.stroke_width(2)))
            .map_err(err)?
            .label(*name)
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 18, y)], color.stroke_width(2))
            });
    }
    chart
        .configure_series_labels()
        .label_font((FONT, 12))
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .position(SeriesLabelPosition::UpperLeft)
        .draw()
        .map_err(err)
}
