//! Far and degenerate values get messages that say what is wrong (issue
//! 20's list of misleading messages): no overflowed "inf", no NaN in a
//! figure, no error text printed twice.

use std::process::Output;

mod common;

use common::spheretrace_in_time as spheretrace;

fn text(out: &Output) -> String {
    format!("{}{}", String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr))
}

#[test]
fn a_far_scene_or_eye_is_reported_at_its_distance() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::write(d.join("far.rhai"), "sphere(1).translate(1e30, 0, 0)").unwrap();
    std::fs::write(d.join("eye.rhai"), "camera(#{eye: [1e30, 0, 0]}); sphere(1)").unwrap();
    for f in ["far.rhai", "eye.rhai"] {
        let out = spheretrace(&["check", f], d);
        let t = text(&out);
        assert!(out.status.success(), "{f}: {t}");
        assert!(t.contains("the scene is 1000000015047466219876688855040 away"), "{f}: {t}");
        assert!(!t.contains("inf") && !t.contains("parallel"), "{f}: {t}");
    }
}

#[test]
fn far_rays_and_planes_draw_finite_figures() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let out = spheretrace(&["diagram", "default", "-o", "d.svg", "--plane", "z=0", "--ray=1e30,1e30,0:1,0,0"], d);
    assert!(out.status.success(), "{}", text(&out));
    let svg = std::fs::read_to_string(d.join("d.svg")).unwrap();
    let ray = svg.lines().find(|l| l.contains("class=\"ray\"")).unwrap_or("");
    assert!(!svg.contains("NaN,") && !svg.contains(",NaN"), "{ray}");
    // Three far points that span a plane (not "collinear"), drawn in time.
    let out = spheretrace(&["slice", "default", "-o", "s.svg", "--plane", "1e20,0,0;0,1e20,0;0,0,1e20"], d);
    assert!(out.status.success(), "{}", text(&out));
}

#[test]
fn baking_an_empty_scene_or_huge_bounds_says_so_once() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::write(d.join("empty.rhai"), "sphere(1) & sphere(1).translate(10, 0, 0)").unwrap();
    let out = spheretrace(&["bake", "empty.rhai", "-o", "e.npy", "--resolution", "8"], d);
    let t = text(&out);
    // An empty scene is the user's to fix: exit 2, as every user error.
    assert_eq!(out.status.code(), Some(2), "{t}");
    assert!(t.contains("cannot bake an empty shape") && !t.contains("unbounded"), "{t}");
    for bounds in ["-1e38,-1e38,-1e38,3e38,1e38,1e38", "-3e38,-3e38,-3e38,3e38,3e38,3e38"] {
        let out =
            spheretrace(&["bake", "default", "-o", "e.npy", "--resolution", "8", &format!("--bounds={bounds}")], d);
        let t = text(&out);
        assert_eq!(out.status.code(), Some(2), "{t}");
        assert!(t.contains("too large, its extent overflows f32"), "{t}");
        assert_eq!(t.matches("too large").count(), 1, "{t}");
    }
    assert!(!d.join("e.npy").exists());
}
