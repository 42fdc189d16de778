//! `check`: tree size, bounds, Lipschitz bound, exactness and warnings.

use glam::Vec3;
use spheretrace_core::Exactness;
use spheretrace_scene::{check, load_str, CheckReport, LoadOptions};

fn report(src: &str) -> CheckReport {
    let scene = load_str(src, "check.rhai", &LoadOptions::default()).unwrap_or_else(|e| panic!("{e}"));
    check(&scene)
}

#[track_caller]
fn warns(src: &str, text: &str) -> CheckReport {
    let r = report(src);
    assert!(r.warnings.iter().any(|w| w.message.contains(text)), "no warning {text:?} in:\n{r}");
    r
}

#[test]
fn an_exact_bounded_scene_has_no_warnings() {
    let r = report("camera(#{ eye: [0, 0, 6] }); (sphere(1) | box(0.5, 2, 0.5)).translate(1, 0, 0).rotate_y(30)");
    assert!(r.warnings.is_empty(), "{r}");
    assert_eq!(r.nodes, 4);
    assert_eq!(r.distinct_nodes, 4);
    assert_eq!(r.depth, 3);
    assert_eq!(r.lipschitz, 1.0);
    assert_eq!(r.exactness, Exactness::Exact);
    assert!(r.bounds.is_finite());
    assert!(r.bounds.contains(Vec3::new(1.0, 0.0, 0.0)));
    assert_eq!(r.lights, 2);
}

#[test]
fn non_uniform_scale_makes_a_bound() {
    let r = warns("sphere(1).scale_xyz(1, 2, 1)", "non-uniform scale makes this a bound");
    assert_eq!(r.warnings[0].path, "transform");
    assert!(r.warnings[0].message.contains("σmin = 1"), "{r}");
}

#[test]
fn displacement_reports_its_lipschitz_factor() {
    let r = warns(
        "sphere(1).displace(\"sines\", 0.2, 5)",
        "displacement amplitude breaks the distance bound: stepping is slowed by L = 2",
    );
    assert_eq!(r.lipschitz, 2.0);
    assert_eq!(r.exactness, Exactness::Lipschitz);
}

#[test]
fn twist_and_bend_report_their_stretch() {
    warns("box(0.5, 1, 0.5).twist(1)", "twist by 1 rad per unit is not a distance bound");
    warns("box(1, 0.2, 0.2).bend(0.5)", "bend by 0.5 rad per unit");
    warns("plane([1, 0, 0], 0.5).twist(0.2)", "twist of a child that is unbounded across the y axis");
}

/// `twist(0)` and `bend(0)` are the identity: no stretch to warn about,
/// and the child's own Lipschitz bound and exactness.
#[test]
fn twist_and_bend_by_zero_do_not_warn() {
    let r = report("camera(#{ eye: [0, 0, 9] }); box(0.5, 1, 0.5).twist(0).bend(0)");
    assert!(r.warnings.is_empty(), "{r}");
    assert_eq!(r.lipschitz, 1.0);
    assert_eq!(r.exactness, Exactness::Exact);
}

#[test]
fn repetition_of_a_child_larger_than_its_cell() {
    let r = warns("sphere(1.5).repeat([2, 0, 0])", "larger than its cell (period 2)");
    assert!(r.warnings[0].message.contains("extent 3 along x"), "{r}");
    warns("plane([1, 0, 0], 0).repeat([2, 0, 0])", "repetition of a child unbounded along x");
    let r = report("camera(#{ eye: [0, 0, 9] }); sphere(0.5).repeat_limited([2, 0, 0], [2, 0, 0])");
    assert!(r.warnings.is_empty(), "{r}");
}

#[test]
fn chamfers_and_scene_wide_warnings() {
    warns("chamfer_union(sphere(1), box(1, 0.2, 0.2), 0.2)", "chamfer multiplies the Lipschitz bound by √2");
    warns("sphere(1) | plane([0, 1, 0], -1)", "the scene is unbounded");
    warns("sphere(10)", "the camera is inside the solid");
    warns("light(#{ position: [0, 0, 0] }); sphere(1)", "light 1 is inside the solid");
    warns("camera(#{ eye: [0, 0, 500] }); sphere(1)", "beyond max_distance = 100");
    warns("sphere(1).translate(2, 0, 0).mirror(\"x\") | sphere(0.5).mirror(\"x\")", "mirror across x = 0 replaces");
}

#[test]
fn identical_warnings_are_merged_and_shared_subtrees_walked_once() {
    let r = report("let t = box(0.5, 1, 0.5).twist(1); union(t, t.translate(2, 0, 0), t.translate(-2, 0, 0))");
    // `t` is shared: one twist node in the tree three times.
    assert_eq!(r.warnings.len(), 1, "{r}");
    assert_eq!(r.warnings[0].count, 1);
    assert_eq!(r.nodes, 1 + 2 + 2 * 3);
    let r = report("union(box(0.5, 1, 0.5).twist(1).translate(2, 0, 0), box(0.5, 1, 0.5).twist(1))");
    assert_eq!(r.warnings[0].count, 2, "{r}");
}

#[test]
fn the_report_prints_for_the_cli() {
    let r =
        report("camera(#{ eye: [0, 1, 6] }); sphere(1).scale_xyz(1, 0.5, 1) | box(0.5, 0.5, 0.5).translate(2, 0, 0)");
    let text = r.to_string();
    assert!(text.starts_with("nodes:      5 (5 distinct), depth 3\n"), "{text}");
    assert!(text.contains("bounds:     [-1, -0.5, -1] .. [2.5, 0.5, 1]"), "{text}");
    assert!(text.contains("lipschitz:  1 (rays step by D / L)"), "{text}");
    assert!(text.contains("distance:   bound"), "{text}");
    assert!(text.contains("camera:     eye [0, 1, 6] → target [0, 0, 0], perspective 45°"), "{text}");
    assert!(text.contains("warnings:   1\n  - union > transform: non-uniform scale makes this a bound"), "{text}");
}
