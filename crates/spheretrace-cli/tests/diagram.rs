//! `spheretrace diagram` and `spheretrace slice` end to end: the SVG read
//! back and checked against an independent computation of the sphere-
//! tracing steps, PNG sizes, clean failures on bad specifications, and the
//! colour bar of the `steps` heatmap.

use std::fs;
use std::io::Cursor;
use std::path::Path;
use std::process::{Command, Output};

fn spheretrace(args: &[&str], dir: &Path) -> Output {
    Command::new(env!("CARGO_BIN_EXE_spheretrace")).args(args).current_dir(dir).output().expect("run spheretrace")
}

fn stderr(out: &Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

fn assert_success(out: &Output) {
    assert!(out.status.success(), "exit {:?}, stderr: {}", out.status, stderr(out));
}

fn png_size(path: &Path) -> (u32, u32) {
    let reader = png::Decoder::new(Cursor::new(fs::read(path).unwrap())).read_info().unwrap();
    (reader.info().width, reader.info().height)
}

/// A unit sphere at the origin above a ground plane at y = -3; its box is
/// infinite, so the march starts at the ray's origin.
const SCENE: &str = "sphere(1) | plane([0, 1, 0], -3)\n";

/// The steps of a ray from (x0, y0) along +x, computed independently in
/// f64 from the analytic field D = min(|p| - 1, y + 3) (exact, L = 1):
/// t += D until D < eps.
fn expected_radii(x0: f64, y0: f64, eps: f64) -> Vec<f64> {
    let mut radii = Vec::new();
    let mut x = x0;
    loop {
        let d = ((x * x + y0 * y0).sqrt() - 1.0).min(y0 + 3.0);
        radii.push(d);
        if d < eps || radii.len() > 500 {
            return radii;
        }
        x += d;
    }
}

#[test]
fn svg_step_circles_match_an_independent_trace() {
    let dir = tempfile::tempdir().unwrap();
    fs::write(dir.path().join("scene.rhai"), SCENE).unwrap();
    for (y0, min_steps) in [(0.0, 3), (0.6, 5)] {
        let ray = format!("--ray=-6,{y0},0:1,0,0");
        let args = ["diagram", "scene.rhai", "-o", "fig.svg", "--plane", "z=0", &ray, "--epsilon", "0.001"];
        let out = spheretrace(&args, dir.path());
        assert_success(&out);
        let stdout = String::from_utf8_lossy(&out.stdout).into_owned();
        let want = expected_radii(-6.0, y0, 0.001);
        assert!(want.len() >= min_steps);
        assert!(stdout.contains(&format!("hit, {} steps", want.len())), "{stdout}");

        let text = fs::read_to_string(dir.path().join("fig.svg")).unwrap();
        let doc = roxmltree::Document::parse(&text).expect("well-formed SVG");
        let circles: Vec<_> = doc.descendants().filter(|n| n.attribute("class") == Some("step-circle")).collect();
        assert_eq!(circles.len(), want.len(), "one circle a step (y0 = {y0})");
        // Pixels per world unit, from two circles' pixel and world radii.
        let num = |n: &roxmltree::Node, a: &str| n.attribute(a).unwrap().parse::<f64>().unwrap();
        let scale = num(&circles[0], "r") / num(&circles[0], "data-radius");
        for (k, (c, w)) in circles.iter().zip(&want).enumerate() {
            assert!((num(c, "data-radius") - w).abs() < 1e-4, "step {k}: {} vs {w}", num(c, "data-radius"));
            assert!((num(c, "r") - w.abs() * scale).abs() < 0.02, "step {k}: pixel radius");
            assert_eq!(num(c, "data-step") as usize, k + 1);
        }
        // The head-on ray: steps of 3 (the ground) and 2 (the sphere), then on the surface.
        if y0 == 0.0 {
            assert_eq!(want.len(), 3);
            assert!((want[0] - 3.0).abs() < 1e-12 && (want[1] - 2.0).abs() < 1e-12 && want[2].abs() < 1e-12);
        }
        let hits = doc.descendants().filter(|n| n.attribute("class") == Some("hit")).count();
        assert_eq!(hits, 1);
        assert!(doc.descendants().any(|n| n.attribute("class") == Some("surface")));
        assert!(doc.descendants().any(|n| n.tag_name().name() == "image"
            && n.attribute("href").is_some_and(|h| h.starts_with("data:image/png;base64,"))));
    }
}

#[test]
fn png_diagram_and_slice_have_the_requested_size() {
    let dir = tempfile::tempdir().unwrap();
    fs::write(dir.path().join("scene.rhai"), SCENE).unwrap();
    let args = [
        "diagram",
        "scene.rhai",
        "-o",
        "fig.png",
        "--plane",
        "z=0",
        "--ray=-6,0.6,0:1,0,0",
        "--size",
        "320x240",
        "--contours",
        "3",
    ];
    assert_success(&spheretrace(&args, dir.path()));
    assert_eq!(png_size(&dir.path().join("fig.png")), (320, 240));
    let args = ["slice", "scene.rhai", "-o", "slice.png", "--plane", "y=0.5", "--size", "300x200"];
    assert_success(&spheretrace(&args, dir.path()));
    assert_eq!(png_size(&dir.path().join("slice.png")), (300, 200));
    let args = ["slice", "default", "-o", "slice.svg", "--plane", "0,0,0;1,0,0;0,1,1"];
    assert_success(&spheretrace(&args, dir.path()));
    let text = fs::read_to_string(dir.path().join("slice.svg")).unwrap();
    let doc = roxmltree::Document::parse(&text).unwrap();
    assert!(doc.descendants().any(|n| n.attribute("class") == Some("colorbar")));
    assert!(doc.descendants().filter(|n| n.attribute("class") == Some("iso")).count() > 0);
}

#[test]
fn bad_specifications_fail_cleanly() {
    let dir = tempfile::tempdir().unwrap();
    fs::write(dir.path().join("scene.rhai"), SCENE).unwrap();
    let cases: &[(&[&str], &str)] = &[
        (&["--plane", "w=1"], "invalid plane 'w=1': unknown axis 'w'"),
        (&["--plane", "0,0,0;1,1,1;2,2,2"], "collinear"),
        (&["--plane", "z=zero"], "'zero' is not a number"),
        (&["--plane", "z=0", "--ray=1,2:1,0,0"], "invalid ray '1,2:1,0,0': origin: '1,2' has 2 coordinates"),
        (&["--plane", "z=0", "--ray=0,0,0:0,0,0"], "the direction is zero"),
        (&["--plane", "z=0", "--ray=0,0,1:1,0,0"], "does not lie in the plane z=0: its origin is 1 off the plane"),
        (&["--plane", "z=0", "--ray=0,0,0:1,0,1"], "its direction leaves the plane at 45.000 degrees"),
        (&["--plane", "z=0", "--size", "10x10"], "invalid size '10x10'"),
        (&["--plane", "z=0", "--view", "0,0:0,1"], "the view is empty"),
        (&["--plane", "z=0", "--epsilon", "0"], "invalid --epsilon 0"),
    ];
    for (extra, want) in cases {
        let mut args = vec!["diagram", "scene.rhai", "-o", "fig.svg"];
        args.extend_from_slice(extra);
        let out = spheretrace(&args, dir.path());
        let err = stderr(&out);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
        assert_eq!(err.lines().count(), 1, "{args:?}: one line: {err}");
        assert!(err.starts_with("spheretrace: error: ") && err.contains(want), "{args:?}: {err}");
        assert!(!dir.path().join("fig.svg").exists(), "{args:?}: no output file");
    }
    let out = spheretrace(&["slice", "scene.rhai", "-o", "slice.jpg", "--plane", "y=0"], dir.path());
    assert!(stderr(&out).contains("unsupported file extension '.jpg'"), "{}", stderr(&out));
    let names: Vec<_> = fs::read_dir(dir.path()).unwrap().map(|e| e.unwrap().file_name()).collect();
    assert_eq!(names, ["scene.rhai"]);
}

#[test]
fn steps_heatmap_has_a_colour_bar() {
    let dir = tempfile::tempdir().unwrap();
    let args = ["render", "-o", "b.png", "--width", "128", "--height", "64", "--quiet", "--aov", "steps=steps.png"];
    assert_success(&spheretrace(&args, dir.path()));
    assert_eq!(png_size(&dir.path().join("b.png")), (128, 64));
    let path = dir.path().join("steps.png");
    let bar = spheretrace_render::output::steps_bar_height(128);
    assert!(bar > 0);
    assert_eq!(png_size(&path), (128, 64 + bar));
    // The bar's left end is viridis(0) and its right end viridis(1).
    let mut reader = png::Decoder::new(Cursor::new(fs::read(&path).unwrap())).read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size().unwrap()];
    reader.next_frame(&mut buf).unwrap();
    let px = |x: u32, y: u32| buf[((y * 128 + x) * 3) as usize..((y * 128 + x) * 3 + 3) as usize].to_vec();
    let y = 64 + 8;
    assert_eq!(px(8, y), spheretrace_render::output::viridis(0.0));
    assert_eq!(px(128 - 9, y), spheretrace_render::output::viridis(1.0));
}
