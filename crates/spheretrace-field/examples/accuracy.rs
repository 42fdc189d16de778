//! Offline (baked grid) against online (analytic) fields: renders example
//! scenes both ways at several grid resolutions and measures how far the
//! grid's depth and normals are from the analytic ones, and what each
//! costs. Writes the table section of `docs/offline.md` (between its
//! `<!-- accuracy:begin -->` and `<!-- accuracy:end -->` markers) and the
//! plot `docs/figures/offline-accuracy.svg`.
//!
//! `cargo run --release -p spheretrace-field --example accuracy -- docs/`
//!
//! Per scene, the bounded members of the top-level union (the objects)
//! are baked together into one grid with the default padded bounds; the
//! unbounded ones (the floor) stay analytic in both renders, and are left
//! out of the statistics, which cover the pixels where both renders hit an
//! object. Normals are compared by angle; depths are distances along the
//! ray, in scene units (the objects are 1–3 units across).

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

use spheretrace_core::{union, Node, Shape};
use spheretrace_field::{bake, no_progress, BakeOptions};
use spheretrace_render::{render, Frame, RenderOptions, Scene};

const SCENES: [&str; 4] = ["figure1", "smooth_blends", "csg", "twist_bend"];
const RESOLUTIONS: [usize; 4] = [32, 64, 128, 256];
const WIDTH: u32 = 320;
const HEIGHT: u32 = 240;
/// A hit counts as on an object when the objects' field there is below
/// this (the floor's hits are farther from the objects).
const ON_OBJECT: f32 = 2e-2;

struct Row {
    scene: &'static str,
    resolution: usize,
    dims: [usize; 3],
    bake_s: f64,
    render_s: f64,
    online_s: f64,
    depth_median: f32,
    depth_p99: f32,
    normal_median: f32,
    normal_p99: f32,
    mismatch: f64,
    pixels: usize,
}

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// The top-level union's bounded members (the objects) and the rest.
fn split(shape: &Shape) -> (Shape, Vec<Shape>) {
    let members: Vec<Shape> = match shape.node() {
        Node::Union(v) => v.clone(),
        _ => vec![shape.clone()],
    };
    let (objects, rest): (Vec<Shape>, Vec<Shape>) = members.into_iter().partition(|m| m.bounds().is_finite());
    (union(objects), rest)
}

fn time_render(scene: &Scene) -> (Frame, f64) {
    let opts = RenderOptions { width: WIDTH, height: HEIGHT, spp: 1, ..RenderOptions::default() };
    let t = Instant::now();
    let (frame, _) = render(scene, &opts, &|_, _| {}).expect("render");
    (frame, t.elapsed().as_secs_f64())
}

fn percentile(v: &mut [f32], q: f64) -> f32 {
    if v.is_empty() {
        return f32::NAN;
    }
    v.sort_by(f32::total_cmp);
    v[((v.len() - 1) as f64 * q).round() as usize]
}

/// Which pixels hit an object (not the floor, not the sky).
fn object_mask(frame: &Frame, objects: &Shape) -> Vec<bool> {
    frame
        .depth
        .iter()
        .zip(&frame.position)
        .map(|(d, p)| d.is_finite() && objects.distance(*p).abs() < ON_OBJECT)
        .collect()
}

fn main() {
    let out = PathBuf::from(std::env::args().nth(1).unwrap_or_else(|| "docs/".into()));
    let mut rows = Vec::new();
    let start = Instant::now();
    for name in SCENES {
        let path = root().join(format!("examples/{name}.rhai"));
        let scene = spheretrace_scene::load_file(&path, &Default::default()).unwrap_or_else(|e| panic!("{e}"));
        let (objects, rest) = split(&scene.shape);
        let (online, online_s) = time_render(&scene);
        let online_mask = object_mask(&online, &objects);
        for resolution in RESOLUTIONS {
            let t = Instant::now();
            let grid = bake(&objects, &BakeOptions::new(resolution), &no_progress).expect("bake");
            let bake_s = t.elapsed().as_secs_f64();
            let dims = grid.dims();
            let baked = Shape::grid(grid);
            let mut members = vec![baked.clone()];
            members.extend(rest.iter().cloned());
            let offline_scene = Scene { shape: union(members), ..scene.clone() };
            let (offline, render_s) = time_render(&offline_scene);
            let offline_mask = object_mask(&offline, &baked);
            let (mut depth, mut normal) = (Vec::new(), Vec::new());
            let (mut either, mut differ) = (0usize, 0usize);
            for i in 0..online.depth.len() {
                let (a, b) = (online_mask[i], offline_mask[i]);
                either += usize::from(a || b);
                differ += usize::from(a != b);
                if a && b {
                    depth.push((online.depth[i] - offline.depth[i]).abs());
                    let c = online.normal[i].dot(offline.normal[i]).clamp(-1.0, 1.0);
                    normal.push(c.acos().to_degrees());
                }
            }
            let row = Row {
                scene: name,
                resolution,
                dims,
                bake_s,
                render_s,
                online_s,
                depth_median: percentile(&mut depth, 0.5),
                depth_p99: percentile(&mut depth, 0.99),
                normal_median: percentile(&mut normal, 0.5),
                normal_p99: percentile(&mut normal, 0.99),
                mismatch: differ as f64 / either.max(1) as f64,
                pixels: depth.len(),
            };
            eprintln!(
                "{name} {resolution}: depth {:.2e}/{:.2e}, normal {:.2}°/{:.2}°, mask {:.2}%, bake {:.2}s render {:.2}s (online {:.2}s)",
                row.depth_median,
                row.depth_p99,
                row.normal_median,
                row.normal_p99,
                100.0 * row.mismatch,
                bake_s,
                render_s,
                online_s
            );
            rows.push(row);
        }
    }
    let total = start.elapsed().as_secs_f64();
    write_doc(&out.join("offline.md"), &table(&rows, total));
    std::fs::create_dir_all(out.join("figures")).unwrap();
    std::fs::write(out.join("figures/offline-accuracy.svg"), plot(&rows)).unwrap();
    eprintln!("done in {total:.1} s");
}

fn table(rows: &[Row], total: f64) -> String {
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
    let mut s = String::new();
    let _ = writeln!(
        s,
        "Generated by `cargo run --release -p spheretrace-field --example accuracy -- docs/` \
         ({WIDTH}×{HEIGHT}, one sample per pixel, {threads} threads, {total:.0} s in all). Depth errors in scene units, \
         normal errors in degrees, over the pixels where both renders hit an object; \"mask\" is the share of \
         object pixels (in either render) that hit an object in only one of them.\n"
    );
    s.push_str("| scene | resolution | grid | depth median | depth p99 | normal median | normal p99 | mask | bake s | render s (grid) | render s (analytic) |\n");
    s.push_str("|---|---|---|---|---|---|---|---|---|---|---|\n");
    for r in rows {
        let _ = writeln!(
            s,
            "| {} | {} | {}×{}×{} | {:.1e} | {:.1e} | {:.2}° | {:.1}° | {:.2}% | {:.2} | {:.2} | {:.2} |",
            r.scene,
            r.resolution,
            r.dims[0],
            r.dims[1],
            r.dims[2],
            r.depth_median,
            r.depth_p99,
            r.normal_median,
            r.normal_p99,
            100.0 * r.mismatch,
            r.bake_s,
            r.render_s,
            r.online_s
        );
    }
    let _ = writeln!(s, "\n{} pixels compared per row at most.", rows.iter().map(|r| r.pixels).max().unwrap_or(0));
    s
}

/// Replaces the text between the markers (or writes a page with them).
fn write_doc(path: &Path, section: &str) {
    const BEGIN: &str = "<!-- accuracy:begin -->";
    const END: &str = "<!-- accuracy:end -->";
    let text = std::fs::read_to_string(path).unwrap_or_else(|_| format!("# Offline fields\n\n{BEGIN}\n{END}\n"));
    let (Some(a), Some(b)) = (text.find(BEGIN), text.find(END)) else {
        panic!("{} lacks the {BEGIN} / {END} markers", path.display());
    };
    let new = format!("{}{BEGIN}\n{section}{}", &text[..a], &text[b..]);
    std::fs::write(path, new).unwrap();
}

// --- the plot -------------------------------------------------------------------

/// (median, p99) of one error measure of a row.
type Metric = fn(&Row) -> (f32, f32);

const COLORS: [&str; 4] = ["#1f77b4", "#d62728", "#2ca02c", "#9467bd"];

/// Two log-log panels, error against resolution: depth and normal, p99
/// solid and median dashed, one colour per scene.
fn plot(rows: &[Row]) -> String {
    let (w, h) = (860.0, 400.0);
    let mut s = String::new();
    let _ = writeln!(
        s,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="{h}" viewBox="0 0 {w} {h}" font-family="sans-serif" font-size="12">"#
    );
    let _ = writeln!(s, r#"<rect width="{w}" height="{h}" fill="white"/>"#);
    let _ = writeln!(s, r#"<!-- Generated by crates/spheretrace-field/examples/accuracy.rs; do not edit. -->"#);
    let panels: [(&str, Metric); 2] = [
        ("depth error (scene units)", |r| (r.depth_median, r.depth_p99)),
        ("normal error (degrees)", |r| (r.normal_median, r.normal_p99)),
    ];
    for (k, (title, value)) in panels.iter().enumerate() {
        let (x0, y0, pw, ph) = (70.0 + k as f64 * 420.0, 40.0, 330.0, 280.0);
        let vals: Vec<f64> = rows
            .iter()
            .flat_map(|r| {
                let (a, b) = value(r);
                [a as f64, b as f64]
            })
            .filter(|v| v.is_finite() && *v > 0.0)
            .collect();
        let lo = vals.iter().cloned().fold(f64::INFINITY, f64::min).log10().floor();
        let hi = vals.iter().cloned().fold(f64::NEG_INFINITY, f64::max).log10().ceil().max(lo + 1.0);
        let (rlo, rhi) = ((RESOLUTIONS[0] as f64).log2(), (RESOLUTIONS[RESOLUTIONS.len() - 1] as f64).log2());
        let px = |res: f64| x0 + (res.log2() - rlo) / (rhi - rlo) * pw;
        let py = |v: f64| y0 + ph - (v.log10() - lo) / (hi - lo) * ph;
        let _ = writeln!(
            s,
            r#"<text x="{}" y="{}" text-anchor="middle" font-size="14">{title}</text>"#,
            x0 + pw / 2.0,
            y0 - 15.0
        );
        let _ = writeln!(s, r##"<rect x="{x0}" y="{y0}" width="{pw}" height="{ph}" fill="none" stroke="#444"/>"##);
        let mut e = lo;
        while e <= hi + 1e-9 {
            let y = py(10f64.powf(e));
            let _ = writeln!(s, r##"<line x1="{x0}" x2="{}" y1="{y}" y2="{y}" stroke="#ddd"/>"##, x0 + pw);
            let _ = writeln!(s, r#"<text x="{}" y="{}" text-anchor="end">1e{e}</text>"#, x0 - 5.0, y + 4.0);
            e += 1.0;
        }
        for res in RESOLUTIONS {
            let x = px(res as f64);
            let _ = writeln!(s, r##"<line x1="{x}" x2="{x}" y1="{y0}" y2="{}" stroke="#ddd"/>"##, y0 + ph);
            let _ = writeln!(s, r#"<text x="{x}" y="{}" text-anchor="middle">{res}</text>"#, y0 + ph + 16.0);
        }
        let _ = writeln!(
            s,
            r#"<text x="{}" y="{}" text-anchor="middle">grid resolution (samples along the longest axis)</text>"#,
            x0 + pw / 2.0,
            y0 + ph + 34.0
        );
        for (c, name) in SCENES.iter().enumerate() {
            let pts: Vec<(f64, (f32, f32))> =
                rows.iter().filter(|r| r.scene == *name).map(|r| (r.resolution as f64, value(r))).collect();
            for (which, dash) in [(1, ""), (0, r#" stroke-dasharray="5,4""#)] {
                let path: Vec<String> = pts
                    .iter()
                    .filter(|(_, v)| (if which == 1 { v.1 } else { v.0 }) > 0.0)
                    .map(|(r, v)| format!("{:.1},{:.1}", px(*r), py(f64::from(if which == 1 { v.1 } else { v.0 }))))
                    .collect();
                let _ = writeln!(
                    s,
                    r#"<polyline points="{}" fill="none" stroke="{}" stroke-width="2"{dash}/>"#,
                    path.join(" "),
                    COLORS[c]
                );
                for p in &path {
                    let (x, y) = p.split_once(',').unwrap();
                    let _ = writeln!(s, r#"<circle cx="{x}" cy="{y}" r="3" fill="{}"/>"#, COLORS[c]);
                }
            }
        }
        // A second-order reference slope (error ∝ h²) from the top left.
        let (ya, yb) = (10f64.powf(hi - 0.3), 10f64.powf(hi - 0.3) / 64.0);
        let _ = writeln!(
            s,
            r##"<line x1="{}" y1="{}" x2="{}" y2="{}" stroke="#888" stroke-dasharray="2,3"/>"##,
            px(32.0),
            py(ya),
            px(256.0),
            py(yb)
        );
        let _ = writeln!(s, r##"<text x="{}" y="{}" fill="#888">∝ 1/N²</text>"##, px(256.0) - 40.0, py(yb) - 6.0);
    }
    // Legend.
    for (c, name) in SCENES.iter().enumerate() {
        let x = 70.0 + c as f64 * 150.0;
        let _ = writeln!(
            s,
            r#"<line x1="{x}" x2="{}" y1="385" y2="385" stroke="{}" stroke-width="2"/>"#,
            x + 20.0,
            COLORS[c]
        );
        let _ = writeln!(s, r#"<text x="{}" y="389">{name}</text>"#, x + 25.0);
    }
    let _ = writeln!(s, r#"<text x="680" y="389">solid: p99, dashed: median</text>"#);
    s.push_str("</svg>\n");
    s
}
