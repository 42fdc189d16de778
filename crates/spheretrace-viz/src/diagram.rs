//! Composing a figure: the field's colour map, contours, axes, colour bar
//! and traced rays, from a shape and a plane.
//!
//! Every picture of spheretrace-viz is a [`diagram`]: `spheretrace slice`
//! is a diagram without rays and with a colour bar.
//!
//! What is drawn, back to front (with the SVG class of each item):
//! - `field`: the signed colour map of `D` on the plane (red outside, blue
//!   inside, white on the surface; [`signed_color`]), an embedded raster
//!   sampled at one sample a pixel;
//! - `iso`: the iso-distance contours `D = k·s` (dashed inside), where the
//!   spacing `s` is the round number nearest `max |D| / N` for `N =
//!   contours`;
//! - `surface`: the zero contour;
//! - for each ray: `ray` (the line, dashed past the last step of a miss),
//!   `step-circle` (radius `|D/L|` around each step point, with
//!   `data-radius` in world units, `data-t` and `data-step`),
//!   `step-point`, and the end marker `hit` (a green dot), `miss` (a red
//!   cross) or `step-limit` (an orange square), labelled `label` with the
//!   outcome and the number of steps;
//! - `axis`, `tick` and `colorbar` around the plot.

use glam::{Vec2, Vec3};
use spheretrace_core::{Node, Shape};
use spheretrace_render::march::{Field, Outcome};

use crate::error::VizError;
use crate::figure::{Anchor, Color, Figure, Pen, Raster, Shape2};
use crate::plane::Plane;
use crate::slice::{Slice, View};
use crate::trace::{trace, RaySpec, Trace, TraceParams};

/// What to draw.
#[derive(Clone, Debug, PartialEq)]
pub struct DiagramOptions {
    pub plane: Plane,
    /// Rays to trace; each must lie in the plane.
    pub rays: Vec<RaySpec>,
    /// Figure size in pixels.
    pub width: u32,
    pub height: u32,
    /// Iso-distance contours on each side of the surface (0: the surface only).
    pub contours: u32,
    /// The part of the plane to show; `None` frames the objects that the
    /// plane cuts and the rays.
    pub view: Option<View>,
    /// Draw a colour bar of the field's scale on the right.
    pub colorbar: bool,
    pub trace: TraceParams,
    /// The SVG `<title>`.
    pub title: Option<String>,
}

/// The field's colour at `d / scale` in -1..=1: a diverging map (after
/// ColorBrewer's RdBu, without its darkest ends so that black strokes stay
/// readable) from blue inside through white on the surface to red outside.
pub fn signed_color(t: f32) -> [u8; 3] {
    const OUT: [[u8; 3]; 5] = [[247, 247, 247], [253, 219, 199], [244, 165, 130], [214, 96, 77], [178, 24, 43]];
    const IN: [[u8; 3]; 5] = [[247, 247, 247], [209, 229, 240], [146, 197, 222], [67, 147, 195], [33, 102, 172]];
    let t = if t.is_nan() { 0.0 } else { t.clamp(-1.0, 1.0) };
    let stops = if t < 0.0 { &IN } else { &OUT };
    let x = t.abs() * 4.0;
    let i = (x.floor() as usize).min(3);
    let f = x - i as f32;
    std::array::from_fn(|c| (stops[i][c] as f32 + (stops[i + 1][c] as f32 - stops[i][c] as f32) * f).round() as u8)
}

/// The smallest of 1, 2 or 5 times a power of ten that is at least `x`.
pub fn nice_step(x: f32) -> f32 {
    let p = 10f32.powf(x.max(1e-12).log10().floor());
    [1.0, 2.0, 5.0, 10.0].into_iter().map(|m| m * p).find(|s| *s >= x * 0.9999).unwrap_or(10.0 * p)
}

/// Formats a tick value without float noise (`0.30000001` → `0.3`).
fn tick_label(v: f32, step: f32) -> String {
    let decimals = (-step.log10().floor()).max(0.0) as usize;
    let s = format!("{v:.decimals$}");
    if s.starts_with('-') && s[1..].chars().all(|c| c == '0' || c == '.') {
        s[1..].to_string()
    } else {
        s
    }
}

const INK: Color = Color::rgb(25, 25, 30);
const HIT: Color = Color::rgb(26, 150, 65);
const MISS: Color = Color::rgb(215, 25, 28);
const LIMIT: Color = Color::rgb(240, 140, 0);
const CIRCLE: Color = Color([60, 30, 130, 220]);
const HALO: Color = Color([255, 255, 255, 200]);

/// The world-to-pixel mapping of the plot.
struct Mapping {
    view: View,
    plot: [f32; 4],
    /// Pixels per world unit (the same on both axes).
    scale: f32,
}

impl Mapping {
    fn px(&self, uv: Vec2) -> Vec2 {
        Vec2::new(
            self.plot[0] + (uv.x - self.view.min.x) * self.scale,
            self.plot[1] + (self.view.max.y - uv.y) * self.scale,
        )
    }
}

/// Builds the figure (see the module docs).
pub fn diagram(shape: &Shape, opts: &DiagramOptions) -> Result<Figure, VizError> {
    for r in &opts.rays {
        r.check_in_plane(&opts.plane)?;
    }
    let mut field = Field::new(shape);
    let traces: Vec<Trace> = opts.rays.iter().map(|r| trace(&mut field, &r.ray(), &opts.trace)).collect();

    // Layout: tick labels left and below, the colour bar right.
    let (w, h) = (opts.width as f32, opts.height as f32);
    // Text is drawn in a 5x7 bitmap font in PNGs: 7 or 14 pixels tall.
    let font = if w.min(h) >= 400.0 { 14.0 } else { 7.0 };
    let (left, bottom, top) = (4.5 * font, 2.6 * font, 2.8 * font);
    let right = if opts.colorbar { 8.5 * font } else { 1.5 * font };
    let plot_area = [left, top, (w - left - right).max(8.0), (h - top - bottom).max(8.0)];
    let view =
        opts.view.unwrap_or_else(|| auto_view(shape, &opts.plane, &traces)).with_aspect(plot_area[2] / plot_area[3]);
    let scale = plot_area[2] / view.size().x;
    let map = Mapping { view, plot: plot_area, scale };
    let mut fig = Figure::new(opts.width, opts.height, plot_area);
    fig.title.clone_from(&opts.title);

    // The field, one sample a pixel.
    let (sw, sh) = (plot_area[2].round().max(2.0) as usize, plot_area[3].round().max(2.0) as usize);
    let slice = Slice::sample(shape, &opts.plane, &view, sw, sh);
    let (lo, hi) = slice.range();
    // A plane that lies in a surface (y = 0 on a ground plane) has D = 0,
    // to rounding, all over: the colour scale keeps a span of a twentieth
    // of the view, so that the map shows the surface's colour and the bar
    // readable ticks, and a note says why the map is plain.
    let size = view.size().max_element();
    let largest = lo.abs().max(hi.abs());
    let range = largest.max(0.05 * size);
    let rgb = slice.values.iter().flat_map(|&d| signed_color(d / range)).collect();
    fig.plot_item(
        "field",
        Shape2::Image { rect: plot_area, raster: Raster { width: sw as u32, height: sh as u32, rgb } },
    );

    // Contours.
    let to_px = |line: &Vec<Vec2>| line.iter().map(|&p| map.px(p)).collect::<Vec<_>>();
    if opts.contours > 0 {
        let spacing = nice_step(range / opts.contours as f32);
        let n = (range / spacing).floor() as i32;
        for k in (-n..=n).filter(|&k| k != 0) {
            let level = k as f32 * spacing;
            if level < lo || level > hi {
                continue;
            }
            let pen = Pen { color: INK.with_alpha(90), width: 0.7, dash: (k < 0).then_some((3.0, 2.5)) };
            for line in slice.contour(level) {
                fig.plot_item("iso", Shape2::Polyline { points: to_px(&line), pen })
                    .data
                    .push(("level", level.to_string()));
            }
        }
    }
    for line in slice.contour(0.0) {
        fig.plot_item("surface", Shape2::Polyline { points: to_px(&line), pen: Pen::solid(INK, 2.2) });
    }
    if largest <= 1e-4 * size {
        let [x0, y0, pw, ph] = plot_area;
        let at = Vec2::new(x0 + 0.5 * pw, y0 + 0.5 * ph);
        let text = "D = 0 all over: the plane lies in a surface".to_string();
        fig.plot_item(
            "note",
            Shape2::Text { at, text, size: font, color: INK, anchor: Anchor::Middle, halo: Some(HALO) },
        );
    }

    for tr in &traces {
        draw_trace(&mut fig, &map, &opts.plane, tr, font);
    }
    draw_axes(&mut fig, &map, &opts.plane, font);
    if opts.colorbar {
        draw_colorbar(&mut fig, &map, lo, hi, range, font);
    }
    Ok(fig)
}

/// The objects that the plane cuts (their boxes, projected) and the rays'
/// origins and end points, padded; `[-2, 2]²` when there is nothing finite.
fn auto_view(shape: &Shape, plane: &Plane, traces: &[Trace]) -> View {
    let mut lo = Vec2::splat(f32::INFINITY);
    let mut hi = Vec2::splat(f32::NEG_INFINITY);
    let mut add = |p: Vec2| {
        lo = lo.min(p);
        hi = hi.max(p);
    };
    let mut root = shape;
    while let Node::Material { shape, .. } = root.node() {
        root = shape;
    }
    let children: Vec<&Shape> = match root.node() {
        Node::Union(v) => v.iter().collect(),
        _ => vec![root],
    };
    let boxes: Vec<[Vec3; 8]> = children
        .iter()
        .map(|c| c.bounds())
        .filter(|b| b.is_finite() && !b.is_empty())
        .map(|b| {
            std::array::from_fn(|k| Vec3::select(glam::BVec3::new(k & 1 != 0, k & 2 != 0, k & 4 != 0), b.max, b.min))
        })
        .collect();
    let cut: Vec<&[Vec3; 8]> = boxes
        .iter()
        .filter(|c| {
            let (a, b) = c.iter().fold((f32::INFINITY, f32::NEG_INFINITY), |(a, b), p| {
                let o = plane.offset(*p);
                (a.min(o), b.max(o))
            });
            a <= 0.0 && b >= 0.0
        })
        .collect();
    for corners in if cut.is_empty() { boxes.iter().collect() } else { cut } {
        for p in corners {
            add(plane.to_plane(*p));
        }
    }
    for tr in traces {
        add(plane.to_plane(tr.ray.origin));
        if let Some(s) = tr.steps.last().filter(|_| tr.outcome != Outcome::Miss) {
            add(plane.to_plane(s.point));
        }
    }
    if !(lo.is_finite() && hi.is_finite()) {
        return View::new(Vec2::splat(-2.0), Vec2::splat(2.0));
    }
    // A degenerate extent (one point) still gets a unit window.
    let c = 0.5 * (lo + hi);
    let half = (0.5 * (hi - lo)).max(Vec2::splat(0.5));
    View::new(c - half, c + half).padded(0.08)
}

fn draw_trace(fig: &mut Figure, map: &Mapping, plane: &Plane, tr: &Trace, font: f32) {
    let px = |p: Vec3| map.px(plane.to_plane(p));
    let origin = px(tr.ray.origin);
    let last = tr.steps.last().map(|s| s.point);
    let end = last.unwrap_or(tr.ray.origin);
    fig.plot_item("ray", Shape2::Polyline { points: vec![origin, px(end)], pen: Pen::solid(INK, 1.4) });
    if tr.outcome == Outcome::Miss {
        // On past the last step, beyond the edge of the plot. Drawn in
        // pixels along the ray's direction in the plane, so that a ray far
        // out (1e30) does not overflow to an infinite, NaN end point.
        let d = Vec2::new(tr.ray.dir.dot(plane.u), -tr.ray.dir.dot(plane.v));
        let reach = 2.0 * (map.plot[2] + map.plot[3]);
        let from = px(end);
        if let Some(d) = d.try_normalize().filter(|_| from.is_finite()) {
            let pen = Pen { color: INK, width: 1.2, dash: Some((5.0, 4.0)) };
            fig.plot_item("ray", Shape2::Polyline { points: vec![from, from + reach * d], pen });
        }
    }
    let circle_pen = Pen::solid(CIRCLE, 1.3);
    for (k, s) in tr.steps.iter().enumerate() {
        let item = fig.plot_item(
            "step-circle",
            Shape2::Circle {
                center: px(s.point),
                radius: s.radius.abs() * map.scale,
                fill: Some(Color([60, 30, 130, 22])),
                pen: Some(circle_pen),
            },
        );
        item.data.push(("step", (k + 1).to_string()));
        item.data.push(("t", s.t.to_string()));
        item.data.push(("radius", s.radius.to_string()));
    }
    for s in &tr.steps {
        fig.plot_item("step-point", Shape2::Circle { center: px(s.point), radius: 2.2, fill: Some(INK), pen: None });
    }
    fig.plot_item(
        "ray-origin",
        Shape2::Circle { center: origin, radius: 3.5, fill: Some(Color::WHITE), pen: Some(Pen::solid(INK, 1.4)) },
    );
    let n = tr.steps.len();
    let steps = format!("{n} step{}", if n == 1 { "" } else { "s" });
    let at = px(end);
    let (class, text) = match tr.outcome {
        Outcome::Hit => {
            fig.plot_item(
                "hit",
                Shape2::Circle { center: at, radius: 4.5, fill: Some(HIT), pen: Some(Pen::solid(INK, 1.0)) },
            );
            ("hit", format!("hit, {steps}"))
        }
        Outcome::Miss => {
            let d = 4.5;
            for (a, b) in [(Vec2::new(-d, -d), Vec2::new(d, d)), (Vec2::new(-d, d), Vec2::new(d, -d))] {
                fig.plot_item("miss", Shape2::Polyline { points: vec![at + a, at + b], pen: Pen::solid(MISS, 2.2) });
            }
            ("miss", format!("miss, {steps}"))
        }
        Outcome::Exhausted => {
            let r = [at.x - 4.0, at.y - 4.0, 8.0, 8.0];
            fig.plot_item("step-limit", Shape2::Rect { rect: r, fill: Some(LIMIT), pen: Some(Pen::solid(INK, 1.0)) });
            ("step-limit", format!("step limit, {steps}"))
        }
    };
    // The label sits beside the end point, inside the plot.
    let [x0, y0, pw, _] = map.plot;
    let anchor = if at.x > x0 + 0.7 * pw { Anchor::End } else { Anchor::Start };
    let dx = if anchor == Anchor::End { -8.0 } else { 8.0 };
    let y = if at.y - 8.0 < y0 + font * 1.5 { at.y + font + 8.0 } else { at.y - 8.0 };
    let item = fig.plot_item(
        "label",
        Shape2::Text { at: Vec2::new(at.x + dx, y), text, size: font, color: INK, anchor, halo: Some(HALO) },
    );
    item.data.push(("outcome", class.to_string()));
    item.data.push(("steps", n.to_string()));
}

/// The multiples of `step` in `lo..=hi`, at most a hundred; none when
/// f32 cannot tell neighbouring ticks apart (a view 1e20 away, a few units
/// wide) or the numbers are not finite.
fn ticks(lo: f32, hi: f32, step: f32) -> Vec<f32> {
    const MAX_TICKS: usize = 100;
    let first = (f64::from(lo) / f64::from(step)).ceil();
    let count = (f64::from(hi) / f64::from(step)).floor() - first + 1.0;
    let distinct = first.abs() < f64::from(1u32 << 24);
    if !(step > 0.0 && first.is_finite() && count.is_finite() && distinct) || count > MAX_TICKS as f64 {
        return Vec::new();
    }
    (0..count.max(0.0) as usize).map(|i| ((first + i as f64) * f64::from(step)) as f32).collect()
}

fn draw_axes(fig: &mut Figure, map: &Mapping, plane: &Plane, font: f32) {
    let [x0, y0, pw, ph] = map.plot;
    fig.item("axis", Shape2::Rect { rect: map.plot, fill: None, pen: Some(Pen::solid(INK, 1.0)) });
    let target = (pw.min(ph) / (7.0 * font)).max(2.0);
    let step = nice_step(map.view.size().min_element() / target);
    let tick = |fig: &mut Figure, a: Vec2, b: Vec2| {
        fig.item("tick", Shape2::Polyline { points: vec![a, b], pen: Pen::solid(INK, 1.0) });
    };
    let (u_name, v_name) = plane.axis_names();
    for u in ticks(map.view.min.x, map.view.max.x, step) {
        let x = map.px(Vec2::new(u, 0.0)).x;
        tick(fig, Vec2::new(x, y0 + ph), Vec2::new(x, y0 + ph + 4.0));
        let at = Vec2::new(x, y0 + ph + 7.0 + font);
        fig.item(
            "tick",
            Shape2::Text { at, text: tick_label(u, step), size: font, color: INK, anchor: Anchor::Middle, halo: None },
        );
    }
    for v in ticks(map.view.min.y, map.view.max.y, step) {
        let y = map.px(Vec2::new(0.0, v)).y;
        tick(fig, Vec2::new(x0 - 4.0, y), Vec2::new(x0, y));
        let at = Vec2::new(x0 - 7.0, y + 0.5 * font);
        fig.item(
            "tick",
            Shape2::Text { at, text: tick_label(v, step), size: font, color: INK, anchor: Anchor::End, halo: None },
        );
    }
    let at = Vec2::new(x0 + pw, y0 + ph + 2.2 * font + 4.0);
    fig.item(
        "axis",
        Shape2::Text { at, text: u_name.to_string(), size: font, color: INK, anchor: Anchor::End, halo: None },
    );
    // Above the plot, with a font height of room above it.
    let at = Vec2::new(x0 - 7.0, y0 - 0.6 * font);
    fig.item(
        "axis",
        Shape2::Text { at, text: v_name.to_string(), size: font, color: INK, anchor: Anchor::End, halo: None },
    );
}

fn draw_colorbar(fig: &mut Figure, map: &Mapping, lo: f32, hi: f32, range: f32, font: f32) {
    let [x0, y0, pw, ph] = map.plot;
    let bar = [x0 + pw + 1.0 * font, y0, 1.4 * font, ph];
    // One raster row a pixel, from +range at the top to -range at the bottom,
    // limited to the values that occur.
    let rows = ph.round().max(2.0) as u32;
    let rgb = (0..rows)
        .flat_map(|j| {
            let d = range - 2.0 * range * (j as f32 + 0.5) / rows as f32;
            signed_color(if d < lo || d > hi { f32::NAN } else { d / range })
        })
        .collect();
    let item = fig.item("colorbar", Shape2::Image { rect: bar, raster: Raster { width: 1, height: rows, rgb } });
    item.data.push(("min", lo.to_string()));
    item.data.push(("max", hi.to_string()));
    fig.item("colorbar", Shape2::Rect { rect: bar, fill: None, pen: Some(Pen::solid(INK, 1.0)) });
    let y_of = |d: f32| y0 + (range - d) / (2.0 * range) * ph;
    let step = nice_step(2.0 * range / (ph / (3.5 * font)).max(2.0));
    let n = (range / step).floor() as i32;
    for k in -n..=n {
        let d = k as f32 * step;
        let y = y_of(d);
        let x = bar[0] + bar[2];
        fig.item(
            "colorbar",
            Shape2::Polyline { points: vec![Vec2::new(x, y), Vec2::new(x + 4.0, y)], pen: Pen::solid(INK, 1.0) },
        );
        let at = Vec2::new(x + 8.0, y + 0.5 * font);
        let text = tick_label(d, step);
        fig.item("colorbar", Shape2::Text { at, text, size: font, color: INK, anchor: Anchor::Start, halo: None });
    }
    let at = Vec2::new(bar[0] + 0.5 * bar[2], y0 - 0.4 * font);
    fig.item(
        "colorbar",
        Shape2::Text { at, text: "D".to_string(), size: font, color: INK, anchor: Anchor::Middle, halo: None },
    );
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn colours_and_ticks() {
        assert_eq!(signed_color(0.0), [247, 247, 247]);
        assert_eq!(signed_color(1.0), [178, 24, 43]);
        assert_eq!(signed_color(-1.0), [33, 102, 172]);
        assert_eq!(signed_color(f32::NAN), [247, 247, 247]);
        assert_eq!(nice_step(0.3), 0.5);
        assert_eq!(nice_step(1.0), 1.0);
        assert_eq!(nice_step(0.11), 0.2);
        assert_eq!(tick_label(0.1 + 0.2, 0.1), "0.3");
        assert_eq!(tick_label(-0.0, 0.5), "0.0");
        assert_eq!(tick_label(2.0, 1.0), "2");
    }

    fn slice_options(plane: &str) -> DiagramOptions {
        DiagramOptions {
            plane: plane.parse().unwrap(),
            rays: Vec::new(),
            width: 800,
            height: 600,
            contours: 6,
            view: Some("-2,-2:2,2".parse().unwrap()),
            colorbar: true,
            trace: TraceParams { max_steps: 64, max_distance: 100.0, epsilon: 1e-3 },
            title: None,
        }
    }

    fn texts(fig: &Figure, class: &str) -> Vec<String> {
        fig.items
            .iter()
            .filter(|i| i.class == class)
            .filter_map(|i| match &i.shape {
                Shape2::Text { text, .. } => Some(text.clone()),
                _ => None,
            })
            .collect()
    }

    #[test]
    fn a_slice_in_a_surface_keeps_a_colour_scale_and_says_why_it_is_plain() {
        let ground = spheretrace_core::plane(glam::Vec3::Y, 0.0);
        let fig = diagram(&ground, &slice_options("y=0")).unwrap();
        assert_eq!(texts(&fig, "note"), ["D = 0 all over: the plane lies in a surface"]);
        // The bar's ticks are a readable scale, not ±0.000.
        let ticks = texts(&fig, "colorbar");
        assert!(ticks.contains(&"D".to_string()), "{ticks:?}");
        assert!(ticks.iter().all(|t| t.len() <= 5), "{ticks:?}");
        assert!(ticks.iter().any(|t| t == "0.10"), "{ticks:?}");
        // An ordinary slice has no note.
        let fig = diagram(&ground, &slice_options("z=0")).unwrap();
        assert!(texts(&fig, "note").is_empty());
    }

    #[test]
    fn figure_labels_fit_inside_the_figure() {
        let ground = spheretrace_core::plane(glam::Vec3::Y, 0.0);
        for plane in ["y=0", "z=0"] {
            let fig = diagram(&ground, &slice_options(plane)).unwrap();
            for item in &fig.items {
                if let Shape2::Text { at, text, size, anchor, .. } = &item.shape {
                    let w = text.chars().count() as f32 * size * 6.0 / 7.0;
                    let x0 = match anchor {
                        Anchor::Start => at.x,
                        Anchor::Middle => at.x - 0.5 * w,
                        Anchor::End => at.x - w,
                    };
                    assert!(at.y - size >= 0.5 * size && at.y <= fig.height as f32, "{text:?} at {at}: clipped");
                    assert!(x0 >= 0.0 && x0 + w <= fig.width as f32, "{text:?} at {at}: clipped");
                }
            }
        }
    }
}
