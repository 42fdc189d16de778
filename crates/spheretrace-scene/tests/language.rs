//! Every registered script function, checked against the Rust builder it
//! wraps; integer and float arguments; operators; methods as functions;
//! materials; `eval_points`.

use std::collections::BTreeSet;

use glam::{Affine3A, Vec3};
use spheretrace_core::primitives as p;
use spheretrace_core::{cuboid, difference, intersection, plane, sphere, union, Material, Pattern, Shape};
use spheretrace_scene::{eval_points, load_str, signatures, LoadOptions};

fn load(src: &str) -> spheretrace_render::Scene {
    load_str(src, "test.rhai", &LoadOptions::default()).unwrap_or_else(|e| panic!("{src}\n{e}"))
}

fn shape(src: &str) -> Shape {
    load(src).shape
}

/// Points spread around the unit region, deterministic.
fn points() -> Vec<Vec3> {
    let mut v = Vec::new();
    let mut x = 0.37f32;
    for _ in 0..64 {
        let mut c = [0.0f32; 3];
        for ci in &mut c {
            x = (x * 997.0 + 0.131).fract();
            *ci = x * 6.0 - 3.0;
        }
        v.push(Vec3::from(c));
    }
    v.push(Vec3::ZERO);
    v
}

fn assert_same(src: &str, got: &Shape, want: &Shape) {
    for p in points() {
        let (a, b) = (got.distance(p), want.distance(p));
        assert!((a - b).abs() <= 1e-5 * (1.0 + b.abs()), "{src}: at {p}: script {a}, Rust {b}");
        assert_eq!(got.sample(p).material, want.sample(p).material, "{src}: material at {p}");
    }
}

fn ball() -> Shape {
    sphere(1.0)
}

fn rod() -> Shape {
    cuboid(Vec3::new(0.3, 1.5, 0.3))
}

/// Shape functions: signature, script, the Rust equivalent.
fn shape_cases() -> Vec<(&'static str, &'static str, Shape)> {
    let off = sphere(0.5).translate(1.5, 0.0, 0.0);
    vec![
        ("sphere(radius)", "sphere(1)", ball()),
        ("box(hx, hy, hz)", "box(0.3, 1.5, 0.3)", rod()),
        ("box(half)", "box([0.3, 1.5, 0.3])", rod()),
        ("plane(normal, h)", "plane([0, 2, 0], -1)", plane(Vec3::Y, -1.0)),
        ("round_box(hx, hy, hz, r)", "round_box(1, 0.5, 0.75, 0.1)", p::round_box(Vec3::new(1.0, 0.5, 0.75), 0.1)),
        ("round_box(half, r)", "round_box([1, 0.5, 0.75], 0.1)", p::round_box(Vec3::new(1.0, 0.5, 0.75), 0.1)),
        ("box_frame(hx, hy, hz, t)", "box_frame(1, 0.5, 0.75, 0.1)", p::box_frame(Vec3::new(1.0, 0.5, 0.75), 0.1)),
        ("box_frame(half, t)", "box_frame([1, 0.5, 0.75], 0.1)", p::box_frame(Vec3::new(1.0, 0.5, 0.75), 0.1)),
        ("torus(major, minor)", "torus(1, 0.25)", p::torus(1.0, 0.25)),
        ("capped_torus(angle, major, minor)", "capped_torus(120, 1, 0.25)", p::capped_torus(120.0, 1.0, 0.25)),
        ("link(l, major, minor)", "link(0.5, 0.6, 0.2)", p::link(0.5, 0.6, 0.2)),
        ("infinite_cylinder(radius)", "infinite_cylinder(0.5)", p::infinite_cylinder(0.5)),
        ("cylinder(radius, h)", "cylinder(0.5, 1)", p::cylinder(0.5, 1.0)),
        (
            "capsule(a, b, radius)",
            "capsule([0, 0, 0], [1, 1, 0], 0.3)",
            p::capsule(Vec3::ZERO, Vec3::new(1.0, 1.0, 0.0), 0.3),
        ),
        ("cone(radius, height)", "cone(0.5, 1.5)", p::cone(0.5, 1.5)),
        ("capped_cone(h, r1, r2)", "capped_cone(1, 0.8, 0.3)", p::capped_cone(1.0, 0.8, 0.3)),
        ("round_cone(r1, r2, h)", "round_cone(0.5, 0.2, 1.2)", p::round_cone(0.5, 0.2, 1.2)),
        ("ellipsoid(rx, ry, rz)", "ellipsoid(1, 0.5, 0.75)", p::ellipsoid(Vec3::new(1.0, 0.5, 0.75))),
        ("ellipsoid(radii)", "ellipsoid([1, 0.5, 0.75])", p::ellipsoid(Vec3::new(1.0, 0.5, 0.75))),
        ("octahedron(s)", "octahedron(1)", p::octahedron(1.0)),
        ("pyramid(b, h)", "pyramid(0.5, 1)", p::pyramid(0.5, 1.0)),
        ("hex_prism(r, l)", "hex_prism(0.5, 1)", p::hex_prism(0.5, 1.0)),
        ("tri_prism(r, l)", "tri_prism(0.5, 1)", p::tri_prism(0.5, 1.0)),
        ("union(shapes...)", "union(sphere(1), box(0.3, 1.5, 0.3), sphere(0.5).translate(1.5, 0, 0))", union([ball(), rod(), off.clone()])),
        ("intersection(shapes...)", "intersection([sphere(1), box(0.3, 1.5, 0.3)])", intersection([ball(), rod()])),
        ("difference(a, b)", "difference(sphere(1), box(0.3, 1.5, 0.3))", difference(&ball(), &rod())),
        ("smooth_union(a, b, k)", "smooth_union(sphere(1), box(0.3, 1.5, 0.3), 0.25)", ball().smooth_union(&rod(), 0.25)),
        ("smooth_intersection(a, b, k)", "sphere(1).smooth_intersection(box(0.3, 1.5, 0.3), 0.2)", ball().smooth_intersection(&rod(), 0.2)),
        ("smooth_difference(a, b, k)", "smooth_difference(sphere(1), box(0.3, 1.5, 0.3), 0.1)", ball().smooth_difference(&rod(), 0.1)),
        ("chamfer_union(a, b, k)", "chamfer_union(sphere(1), box(0.3, 1.5, 0.3), 0.2)", ball().chamfer_union(&rod(), 0.2)),
        ("chamfer_intersection(a, b, k)", "chamfer_intersection(sphere(1), box(0.3, 1.5, 0.3), 0.2)", ball().chamfer_intersection(&rod(), 0.2)),
        ("chamfer_difference(a, b, k)", "chamfer_difference(sphere(1), box(0.3, 1.5, 0.3), 0.2)", ball().chamfer_difference(&rod(), 0.2)),
        ("a | b", "sphere(1) | box(0.3, 1.5, 0.3)", ball() | rod()),
        ("a & b", "sphere(1) & box(0.3, 1.5, 0.3)", ball() & rod()),
        ("a - b", "sphere(1) - box(0.3, 1.5, 0.3)", ball() - rod()),
        ("shape.translate(x, y, z)", "sphere(0.5).translate(1.5, 0, 0)", off.clone()),
        ("shape.translate(offset)", "sphere(0.5).translate([1.5, 0, 0])", off.clone()),
        ("shape.rotate_x(degrees)", "box(0.3, 1.5, 0.3).rotate_x(30)", rod().rotate_x(30.0)),
        ("shape.rotate_y(degrees)", "box(0.3, 1.5, 0.3).rotate_y(30.5)", rod().rotate_y(30.5)),
        ("shape.rotate_z(degrees)", "box(0.3, 1.5, 0.3).rotate_z(-45)", rod().rotate_z(-45.0)),
        ("shape.rotate(axis, degrees)", "box(0.3, 1.5, 0.3).rotate([1, 1, 0], 40)", rod().rotate(Vec3::new(1.0, 1.0, 0.0), 40.0)),
        ("shape.scale(s)", "sphere(1).scale(2)", ball().scale(2.0)),
        ("shape.scale(factors)", "sphere(1).scale([1, 2, 3])", ball().scale_xyz(Vec3::new(1.0, 2.0, 3.0))),
        ("shape.scale_xyz(s)", "sphere(1).scale_xyz([1, 0.5, 2])", ball().scale_xyz(Vec3::new(1.0, 0.5, 2.0))),
        ("shape.scale_xyz(sx, sy, sz)", "sphere(1).scale_xyz(1, 0.5, 2)", ball().scale_xyz(Vec3::new(1.0, 0.5, 2.0))),
        (
            "shape.transform(m)",
            "box(0.3, 1.5, 0.3).transform([[0, -1, 0, 1], [1, 0, 0, 0], [0, 0, 1, 0.5]])",
            rod().transform(Affine3A::from_mat3_translation(
                glam::Mat3::from_cols(Vec3::Y, -Vec3::X, Vec3::Z),
                Vec3::new(1.0, 0.0, 0.5),
            )),
        ),
        ("shape.twist(k)", "box(0.3, 1.5, 0.3).twist(1)", rod().twist(1.0)),
        ("shape.bend(k)", "box(1.5, 0.3, 0.3).bend(0.5)", cuboid(Vec3::new(1.5, 0.3, 0.3)).bend(0.5)),
        ("shape.repeat(period)", "sphere(0.4).repeat([2, 0, 2])", sphere(0.4).repeat(Vec3::new(2.0, 0.0, 2.0))),
        ("shape.repeat(px, py, pz)", "sphere(0.4).repeat(2, 0, 2)", sphere(0.4).repeat(Vec3::new(2.0, 0.0, 2.0))),
        (
            "shape.repeat_limited(period, count)",
            "sphere(0.4).repeat_limited([1, 1, 0], [2, 1, 0])",
            sphere(0.4).repeat_limited(Vec3::new(1.0, 1.0, 0.0), Vec3::new(2.0, 1.0, 0.0)),
        ),
        ("shape.mirror(x, y, z)", "sphere(0.5).translate(1.5, 0, 0).mirror(true, false, false)", off.mirror(true, false, false)),
        ("shape.mirror(axes)", "sphere(0.5).translate(1.5, 0, 0).mirror(\"xz\")", off.mirror(true, false, true)),
        ("shape.polar(count)", "sphere(0.5).translate(1.5, 0, 0).polar(6)", off.polar(6)),
        ("shape.elongate(h)", "sphere(0.5).elongate([1, 0, 0.5])", sphere(0.5).elongate(Vec3::new(1.0, 0.0, 0.5))),
        ("shape.elongate(hx, hy, hz)", "sphere(0.5).elongate(1, 0, 0.5)", sphere(0.5).elongate(Vec3::new(1.0, 0.0, 0.5))),
        ("shape.round(r)", "box(0.3, 1.5, 0.3).round(0.1)", rod().round(0.1)),
        ("shape.onion(t)", "sphere(1).onion(0.1)", ball().onion(0.1)),
        (
            "shape.displace(pattern, amplitude, frequency)",
            "sphere(1).displace(\"waves\", 0.1, 4)",
            ball().displace(Pattern::Waves, 0.1, 4.0),
        ),
        ("shape.color(r, g, b)", "sphere(1).color(1, 0.5, 0)", ball().color(1.0, 0.5, 0.0)),
        ("shape.color(rgb)", "sphere(1).color([1, 0.5, 0])", ball().color(1.0, 0.5, 0.0)),
        (
            "shape.material(options)",
            "sphere(1).material(#{ color: [0.2, 0.4, 0.6], specular: 0.9, shininess: 64, reflectivity: 0.5, diffuse: 0.7, ambient: 0.5 })",
            ball().material(Material {
                color: Vec3::new(0.2, 0.4, 0.6),
                ambient: 0.5,
                diffuse: 0.7,
                specular: 0.9,
                shininess: 64.0,
                reflectivity: 0.5,
            }),
        ),
        ("empty()", "empty() | sphere(1)", ball()),
    ]
}

/// Functions that do not return the shape to render, and scene functions:
/// signature and a script whose final shape must be `sphere(1)`.
fn other_cases() -> Vec<(&'static str, &'static str)> {
    vec![
        ("camera(options)", "camera(#{ eye: [1, 2, 3] }); sphere(1)"),
        ("light(options)", "light(#{ position: [1, 2, 3] }); sphere(1)"),
        ("sun(options)", "sun(#{ direction: [0, -1, 0] }); sphere(1)"),
        ("settings(options)", "settings(#{ max_steps: 64 }); sphere(1)"),
        ("param(name, default)", "sphere(param(\"r\", 1))"),
        ("hsv(h, s, v)", "let c = hsv(0, 1, 1); if c == [1.0, 0.0, 0.0] { sphere(1) } else { box(1, 1, 1) }"),
        ("shape.distance(p)", "let d = sphere(2).distance([3, 0, 0]); sphere(d)"),
        ("shape.bounds()", "let b = sphere(1).translate(1, 0, 0).bounds(); sphere(b.min[0] + 1)"),
        ("shape.node_count()", "sphere((sphere(1) | box(1, 1, 1)).node_count() - 2)"),
    ]
}

/// Functions that read files, exercised with files in `tests/assets.rs`.
const FILE_FUNCTIONS: &[&str] = &["grid(path)", "grid(path, min, max)", "mesh(path)", "mesh(path, resolution)"];

#[test]
fn every_registered_function_is_exercised() {
    let covered: BTreeSet<&str> = shape_cases()
        .iter()
        .map(|c| c.0)
        .chain(other_cases().iter().map(|c| c.0))
        .chain(FILE_FUNCTIONS.iter().copied())
        .collect();
    let registered: BTreeSet<String> = signatures().into_iter().collect();
    let registered: BTreeSet<&str> = registered.iter().map(String::as_str).collect();
    let missing: Vec<_> = registered.difference(&covered).collect();
    let stale: Vec<_> = covered.difference(&registered).collect();
    assert!(missing.is_empty(), "registered functions without a test case: {missing:?}");
    assert!(stale.is_empty(), "test cases for functions that are not registered: {stale:?}");
}

#[test]
fn shape_functions_match_the_rust_builders() {
    for (sig, src, want) in shape_cases() {
        let got = shape(src);
        assert_same(&format!("{sig}: {src}"), &got, &want);
    }
}

#[test]
fn other_functions_run() {
    for (sig, src) in other_cases() {
        assert_same(&format!("{sig}: {src}"), &shape(src), &ball());
    }
}

#[test]
fn integers_and_floats_are_interchangeable() {
    let a = shape("sphere(1).translate(1, 2, 3).rotate_y(90).scale(2)");
    let b = shape("sphere(1.0).translate(1.0, 2.0, 3.0).rotate_y(90.0).scale(2.0)");
    assert_same("int vs float", &a, &b);
    assert_same("vec", &shape("box([1, 2.5, 3])"), &cuboid(Vec3::new(1.0, 2.5, 3.0)));
    assert_same(
        "polar float count",
        &shape("sphere(0.2).translate(1, 0, 0).polar(4.0)"),
        &sphere(0.2).translate(1.0, 0.0, 0.0).polar(4),
    );
}

#[test]
fn methods_are_also_functions() {
    assert_same("translate()", &shape("translate(sphere(0.5), 1.5, 0, 0)"), &sphere(0.5).translate(1.5, 0.0, 0.0));
    assert_same("color()", &shape("color(sphere(1), 1, 0, 0)"), &ball().color(1.0, 0.0, 0.0));
    assert_same("a.union(b)", &shape("sphere(1).union(box(0.3, 1.5, 0.3))"), &(ball() | rod()));
}

#[test]
fn operators_compose_and_assign() {
    let got = shape("let s = sphere(1); s |= box(0.3, 1.5, 0.3); s -= sphere(0.2); s &= box(2, 2, 2); s");
    let want = ((ball() | rod()) - sphere(0.2)) & cuboid(Vec3::splat(2.0));
    assert_same("op-assign", &got, &want);
}

#[test]
fn variadic_union_takes_up_to_sixteen_and_arrays_of_any_length() {
    let args: Vec<String> = (0..16).map(|i| format!("sphere(0.1).translate({i}, 0, 0)")).collect();
    let got = shape(&format!("union({})", args.join(", ")));
    let want = union((0..16).map(|i| sphere(0.1).translate(i as f32, 0.0, 0.0)));
    assert_same("16 args", &got, &want);
    let got = shape("let a = []; for i in 0..40 { a.push(sphere(0.1).translate(i, 0, 0)); } union(a)");
    let want = union((0..40).map(|i| sphere(0.1).translate(i as f32, 0.0, 0.0)));
    assert_same("array of 40", &got, &want);
    assert_eq!(got.node_count(), want.node_count());
}

#[test]
fn a_final_array_of_shapes_is_their_union() {
    assert_same("array", &shape("[sphere(1), box(0.3, 1.5, 0.3)]"), &(ball() | rod()));
}

#[test]
fn script_functions_loops_and_closures_build_shapes() {
    let src = r#"
        fn pillar(x, h) { box(0.2, h, 0.2).translate(x, h, 0) }
        let row = [];
        for i in 0..5 { row.push(pillar(i * 1.0, 0.5 + i * 0.25)); }
        let rounded = row.map(|p| p.round(0.05));
        union(rounded)
    "#;
    let want = union((0..5).map(|i| {
        let h = 0.5 + i as f32 * 0.25;
        cuboid(Vec3::new(0.2, h, 0.2)).translate(i as f32, h, 0.0).round(0.05)
    }));
    assert_same("loops", &shape(src), &want);
}

#[test]
fn materials_tag_subtrees_and_inner_tags_win() {
    let s = shape("(sphere(1).color(1, 0, 0) | box(0.3, 1.5, 0.3).translate(3, 0, 0)).color(0, 0, 1)");
    let red = s.material_at(Vec3::new(0.0, 1.0, 0.0));
    let blue = s.material_at(Vec3::new(3.0, 1.5, 0.0));
    assert_eq!(red.color, Vec3::new(1.0, 0.0, 0.0));
    assert_eq!(blue.color, Vec3::new(0.0, 0.0, 1.0));
    // Unnamed keys keep the defaults.
    let m = shape("sphere(1).material(#{ reflectivity: 0.25 })").material_at(Vec3::X);
    assert_eq!(m, Material { reflectivity: 0.25, ..Material::DEFAULT });
}

#[test]
fn blends_with_empty_space_are_the_other_shape() {
    // The smooth minimum of +inf and d is NaN; `empty()` accumulators must
    // not poison the field.
    let s = shape("let acc = empty(); for r in [0.5, 0.3] { acc = acc.smooth_union(sphere(r), 0.2); } acc");
    let want = sphere(0.5).smooth_union(&sphere(0.3), 0.2);
    assert_same("smooth with empty", &s, &want);
    assert!(shape("empty().smooth_intersection(sphere(1), 0.3)").distance(Vec3::ZERO).is_infinite());
    assert_same("difference", &shape("sphere(1).smooth_difference(empty(), 0.3)"), &ball());
}

#[test]
fn mirror_flags_are_per_axis() {
    let s = shape("sphere(0.5).translate(1, 1, 1).mirror(false, true, false)");
    assert_same("mirror y", &s, &sphere(0.5).translate(1.0, 1.0, 1.0).mirror(false, true, false));
}

#[test]
fn print_goes_to_the_print_hook() {
    use std::sync::{Arc, Mutex};
    let lines = Arc::new(Mutex::new(Vec::<String>::new()));
    let sink = lines.clone();
    let opts = LoadOptions {
        print: Some(Arc::new(move |l: &str| sink.lock().unwrap().push(l.to_string()))),
        ..LoadOptions::default()
    };
    load_str("let s = sphere(1);\nprint(`nodes: ${s.node_count()}`);\ndebug(s);\ns", "p.rhai", &opts).unwrap();
    let lines = lines.lock().unwrap();
    assert_eq!(lines[0], "p.rhai: nodes: 1");
    assert_eq!(lines[1], "p.rhai:3: shape(sphere, 1 node)");
}

#[test]
fn eval_points_matches_the_library_for_random_points() {
    let s = shape("(sphere(1) - box(0.3, 1.5, 0.3)).twist(0.5).translate(0.2, 0, 0)");
    let mut x = 0.123f64;
    let pts: Vec<[f64; 3]> = (0..5000)
        .map(|_| {
            let mut c = [0.0; 3];
            for ci in &mut c {
                x = (x * 7919.0 + 0.377).fract();
                *ci = x * 8.0 - 4.0;
            }
            c
        })
        .collect();
    let d = eval_points(&s, &pts);
    assert_eq!(d.len(), pts.len());
    for (p, v) in pts.iter().zip(&d) {
        let want = s.distance(Vec3::new(p[0] as f32, p[1] as f32, p[2] as f32));
        assert_eq!(*v, want);
    }
}
