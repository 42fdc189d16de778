//! Every scene in `examples/` loads, covers its feature group, and renders.
//!
//! `GALLERY_DIR=/tmp/gallery cargo test -p spheretrace-scene --test examples -- --ignored`
//! renders each example to a PNG there, for looking at them.

use std::path::{Path, PathBuf};

use spheretrace_core::Node;
use spheretrace_render::{render, RenderOptions};
use spheretrace_scene::{check, load_file, load_file_detailed, LoadOptions};

fn examples_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples")
}

fn examples() -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(examples_dir())
        .expect("examples/")
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "rhai"))
        .collect();
    v.sort();
    v
}

fn example(name: &str) -> spheretrace_render::Scene {
    let p = examples_dir().join(format!("{name}.rhai"));
    load_file(&p, &LoadOptions::default()).unwrap_or_else(|e| panic!("{e}"))
}

/// The primitives in a tree, by name.
fn kinds(shape: &spheretrace_core::Shape) -> Vec<String> {
    let mut out = Vec::new();
    if let Node::Primitive(p) = shape.node() {
        out.push(p.info().name.to_string());
    }
    for c in shape.children() {
        out.extend(kinds(c));
    }
    out
}

type NodeTest = dyn Fn(&Node) -> bool;

fn has_node(shape: &spheretrace_core::Shape, f: &NodeTest) -> bool {
    f(shape.node()) || shape.children().iter().any(|c| has_node(c, f))
}

#[test]
fn there_are_at_least_twelve_examples_and_all_load() {
    let all = examples();
    assert!(all.len() >= 12, "only {} examples", all.len());
    for p in &all {
        let l = load_file_detailed(p, &LoadOptions::default()).unwrap_or_else(|e| panic!("{e}"));
        assert!(l.camera_set, "{}: examples set their camera", p.display());
        assert!(l.lights_set, "{}: examples set their lights", p.display());
        // Every example reports cleanly.
        let r = check(&l.scene);
        assert!(r.nodes > 1, "{}", p.display());
    }
}

#[test]
fn figure1_is_a_sphere_and_a_plane() {
    let s = example("figure1");
    let k = kinds(&s.shape);
    assert!(k.contains(&"sphere".to_string()) && k.contains(&"plane".to_string()), "{k:?}");
}

#[test]
fn csg_is_sphere_and_box_minus_three_cylinders() {
    let s = example("csg");
    let k = kinds(&s.shape);
    assert_eq!(k.iter().filter(|n| *n == "cylinder").count(), 3, "{k:?}");
    assert!(k.contains(&"box".to_string()) && k.contains(&"sphere".to_string()));
    assert!(has_node(&s.shape, &|n| matches!(n, Node::Difference(..))));
    assert!(has_node(&s.shape, &|n| matches!(n, Node::Intersection(..))));
}

#[test]
fn feature_examples_use_their_features() {
    let cases: [(&str, &NodeTest); 7] = [
        ("offline", &|n| matches!(n, Node::Grid(_))),
        ("smooth_blends", &|n| matches!(n, Node::Smooth { .. })),
        ("twist_bend", &|n| matches!(n, Node::Twist { .. })),
        ("repetition", &|n| matches!(n, Node::Repeat { .. })),
        ("displacement", &|n| matches!(n, Node::Displace { .. })),
        ("materials", &|n| matches!(n, Node::Material { material, .. } if material.reflectivity > 0.5)),
        ("twist_bend", &|n| matches!(n, Node::Bend { .. })),
    ];
    for (name, f) in cases {
        assert!(has_node(&example(name).shape, f), "{name}");
    }
    assert!(example("soft_shadows").lights.len() >= 3);
    assert!(example("lights").lights.len() >= 5);
    assert!(example("sky_and_fog").settings.fog.is_some());
}

#[test]
fn the_parameters_example_takes_set_values() {
    let p = examples_dir().join("parameters.rhai");
    let mut opts = LoadOptions::default();
    opts.set("count=12").unwrap().set("hollow=true").unwrap().set("tint=0.2,0.6,0.9").unwrap();
    let l = load_file_detailed(&p, &opts).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(l.params.len(), 4);
    assert!(has_node(&l.scene.shape, &|n| matches!(n, Node::Polar { count: 12, .. })));
}

#[test]
fn every_example_renders_a_tiny_image() {
    let opts = RenderOptions { width: 24, height: 16, spp: 1, threads: Some(1), ..RenderOptions::default() };
    for p in examples() {
        let scene = load_file(&p, &LoadOptions::default()).unwrap();
        let (frame, _) = render(&scene, &opts, &|_, _| {}).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
        // Something is visible: not every pixel is the background colour.
        let first = frame.color[0];
        assert!(frame.color.iter().any(|c| (*c - first).length() > 0.02), "{}: a flat image", p.display());
    }
}

#[test]
#[ignore = "writes PNGs for looking at; set GALLERY_DIR"]
fn render_gallery() {
    let dir = PathBuf::from(std::env::var("GALLERY_DIR").unwrap_or_else(|_| "target/gallery".into()));
    std::fs::create_dir_all(&dir).unwrap();
    let size: u32 = std::env::var("GALLERY_WIDTH").ok().and_then(|w| w.parse().ok()).unwrap_or(320);
    let opts = RenderOptions { width: size, height: size * 2 / 3, spp: 2, ..RenderOptions::default() };
    for p in examples() {
        let scene = load_file(&p, &LoadOptions::default()).unwrap();
        let t = std::time::Instant::now();
        let (frame, stats) = render(&scene, &opts, &|_, _| {}).unwrap();
        let out = dir.join(p.with_extension("png").file_name().unwrap());
        spheretrace_render::output::write_png(&out, &frame).unwrap();
        println!("{} {:.2}s, {:.1} steps/ray", out.display(), t.elapsed().as_secs_f64(), stats.mean_steps());
    }
}

/// A name means one scene: no built-in scene shares its name with an
/// example, which would be a different scene under the same name.
#[test]
fn built_in_scene_names_are_not_example_names() {
    for name in spheretrace_render::scenes::builtin_names() {
        assert!(!examples_dir().join(format!("{name}.rhai")).exists(), "built-in `{name}` and examples/{name}.rhai");
    }
}

/// The transforms example at the gallery's 3:2 aspect: no shape but the
/// ground reaches the left or right edge of the frame.
#[test]
fn the_transforms_example_is_in_frame_at_the_gallery_aspect() {
    let mut scene = example("transforms");
    let Node::Union(children) = scene.shape.node() else { panic!("transforms is a union") };
    let shapes: Vec<_> = children.iter().filter(|c| c.bounds().is_finite()).cloned().collect();
    assert_eq!(shapes.len(), 6);
    scene.shape = spheretrace_core::union(shapes);
    let opts = RenderOptions {
        width: 96,
        height: 64,
        channels: spheretrace_render::Channels::DEPTH,
        ..RenderOptions::default()
    };
    let (frame, _) = render(&scene, &opts, &|_, _| {}).expect("render");
    for y in 0..64 {
        for x in [0, 1, 94, 95] {
            assert!(frame.depth[y * 96 + x].is_infinite(), "a shape at the frame's edge ({x}, {y})");
        }
    }
}
