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
    warns("sphere(0.5).repeat([2, 0, 2]) | plane([0, 1, 0], -1)", "the scene is unbounded by an infinite repetition");
    warns("sphere(10)", "the camera is inside the solid");
    warns("light(#{ position: [0, 0, 0] }); sphere(1)", "light 1 is inside the solid");
    warns("camera(#{ eye: [0, 0, 500] }); sphere(1)", "beyond max_distance = 100");
    warns("sphere(1).translate(2, 0, 0).mirror(\"x\") | sphere(0.5).mirror(\"x\")", "mirror across x = 0 replaces");
}

#[test]
fn a_ground_plane_is_not_warned_about_as_unbounded() {
    let r = report("camera(#{ eye: [0, 1, 6] }); sphere(1) | plane([0, 1, 0], -1)");
    assert!(r.warnings.is_empty(), "{r}");
    let r = report("camera(#{ eye: [0, 1, 6] }); infinite_cylinder(0.2) | plane([0, 1, 0], -1)");
    assert!(r.warnings.is_empty(), "{r}");
    // Bounded by an intersection: no warning either.
    let r = report("camera(#{ eye: [0, 1, 9] }); sphere(0.5).repeat([2, 0, 2]) & box(3, 1, 3)");
    assert!(r.warnings.is_empty(), "{r}");
}

#[test]
fn the_displacement_warning_names_both_terms_of_its_sum() {
    let r =
        warns("sphere(1).displace(\"sines\", 0.2, 5)", "L = 2 (the child's L = 1, plus |amplitude·frequency|·G = 1)");
    assert!(!r.warnings[0].message.contains("1 + "), "{r}");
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

/// The load warnings of a script.
fn load_warnings(src: &str) -> Vec<String> {
    let opts = LoadOptions { print: Some(std::sync::Arc::new(|_: &str| {})), ..LoadOptions::default() };
    spheretrace_scene::load_str_detailed(src, "w.rhai", &opts).unwrap_or_else(|e| panic!("{e}")).warnings
}

#[test]
fn integer_division_passed_as_a_size_warns() {
    let w = load_warnings("sphere(1/2)");
    assert_eq!(w.len(), 1, "{w:?}");
    assert!(
        w[0].starts_with("w.rhai:1: warning: sphere(radius): `radius` is 0, the result of the integer division 1 / 2"),
        "{w:?}"
    );
    assert!(w[0].contains("write 1.0 / 2 for 0.5"), "{w:?}");
    // Through a variable, in a vector, and once for a loop.
    let w = load_warnings("let r = 3/2;\nlet s = [];\nfor i in 0..4 { s.push(sphere(r).translate(i * 3, 0, 0)); }\nunion(s) | box([1, 7/2, 1])");
    assert_eq!(w.len(), 2, "{w:?}");
    assert!(
        w[0].starts_with(
            "w.rhai:3: warning: sphere(radius): `radius` is 1, the result of the integer division 3 / 2 at line 1"
        ),
        "{w:?}"
    );
    assert!(w[1].contains("box(half): `half`") && w[1].contains("7 / 2"), "{w:?}");
}

#[test]
fn exact_and_unused_integer_divisions_do_not_warn() {
    assert!(load_warnings("sphere(4/2)").is_empty());
    assert!(load_warnings(
        "let n = 7/2; let s = []; for i in 0..n { s.push(sphere(0.5).translate(i, 0, 0)); } union(s)"
    )
    .is_empty());
    assert!(load_warnings("sphere(1.0/2)").is_empty());
    // Integers still divide as Rhai does.
    let scene = load_str("sphere(7/2 + (-7)/2 + 1)", "w.rhai", &LoadOptions::default()).unwrap();
    assert_eq!(scene.shape.distance(Vec3::ZERO), -1.0);
    let e = load_str("sphere(1/0)", "w.rhai", &LoadOptions::default()).unwrap_err().to_string();
    assert!(e.contains("division by zero"), "{e}");
}

#[test]
fn zero_size_primitives_warn() {
    for (src, what) in [
        ("sphere(0)", "sphere(radius): `radius` is 0, so the shape has no volume"),
        ("box(1, 0, 1)", "box(hx, hy, hz): `hy` is 0"),
        ("box([1, 1, 0])", "box(half): `half` has a 0 component"),
        ("cylinder(0.5, 0)", "`h` is 0"),
        ("torus(1, 0)", "`minor` is 0"),
    ] {
        let w = load_warnings(src);
        assert!(w.len() == 1 && w[0].contains(what), "{src}: {w:?}");
    }
    assert!(load_warnings("round_box(1, 1, 1, 0) | capped_cone(1, 0.5, 0)").is_empty());
}

#[test]
fn a_division_after_a_comment_is_still_seen() {
    let w = load_warnings("// a ball\n/* of radius 1/2 */\nlet r = 1 / 2; // half\nsphere(r)");
    assert_eq!(w.len(), 1, "{w:?}");
    assert!(w[0].contains("integer division 1 / 2 at line 3"), "{w:?}");
}

#[test]
fn check_reports_primitives_without_volume() {
    let r = warns(
        "camera(#{ eye: [0, 0, 6] }); sphere(1/2) | box(1, 0, 1).translate(0, -2, 0)",
        "sphere with a size of 0 has no volume",
    );
    assert!(r.warnings.iter().any(|w| w.message.starts_with("box with a size of 0")), "{r}");
    assert_eq!(r.warnings.len(), 2, "{r}");
}
