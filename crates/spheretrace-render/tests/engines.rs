//! Every engine gives the image of plain sphere tracing with the reference
//! evaluator: the same hit mask, and depth within the refinement
//! tolerance, on every built-in scene; so does over-relaxed marching,
//! in fewer steps on the default scene.

use spheretrace_core::glam::Vec3;
use spheretrace_core::Shape;
use spheretrace_render::march::REFINE_TOLERANCE;
use spheretrace_render::{builtin, builtin_names, render, Engine, Frame, MarchMode, RenderOptions, Scene};

fn go(scene: &Scene, engine: Engine) -> Frame {
    go_with(scene, engine, MarchMode::Hart)
}

fn go_with(scene: &Scene, engine: Engine, march: MarchMode) -> Frame {
    let mut scene = scene.clone();
    scene.settings.engine = engine;
    scene.settings.march = march;
    let opts = RenderOptions { width: 96, height: 54, threads: Some(2), ..RenderOptions::default() };
    render(&scene, &opts, &|_, _| {}).unwrap().0
}

/// Same hit mask; depths within the refinement tolerance wherever the
/// ray reaches the surface. Near misses at silhouettes (the ε test
/// accepting a ray that passes within ε of a surface without crossing it)
/// have no defined depth: any two sample sequences stop at different
/// points of the closest approach. There the pixel must stay a hit, within
/// a few pixel footprints. Returns the number of such pixels that differ.
fn assert_same_image(label: &str, shape: &Shape, reference: &Frame, other: &Frame) -> usize {
    let mut near_misses = 0;
    for (i, (&a, &b)) in reference.depth.iter().zip(&other.depth).enumerate() {
        let (x, y) = (i as u32 % reference.width, i as u32 / reference.width);
        assert_eq!(a.is_finite(), b.is_finite(), "{label}: hit mask differs at pixel ({x}, {y}): {a} vs {b}");
        if !a.is_finite() {
            continue;
        }
        let tol = 4.0 * REFINE_TOLERANCE * a.abs().max(1.0);
        let on_surface = |p: Vec3| shape.distance(p).abs() <= tol;
        if on_surface(reference.position[i]) && on_surface(other.position[i]) {
            assert!((a - b).abs() <= tol, "{label}: depth {a} vs {b} at pixel ({x}, {y})");
        } else if a != b {
            // A pixel at depth t is about t/50 wide in these 96-pixel views.
            assert!((a - b).abs() <= 0.1 * a, "{label}: near-miss depth {a} vs {b} at pixel ({x}, {y})");
            near_misses += 1;
        }
    }
    near_misses
}

#[test]
fn compiled_engines_match_the_reference_on_builtin_scenes() {
    for name in builtin_names() {
        let scene = builtin(name).unwrap();
        let reference = go(&scene, Engine::Reference);
        for engine in [Engine::Program, Engine::Packet] {
            let other = go(&scene, engine);
            let n = assert_same_image(&format!("{name}: {}", engine.name()), &scene.shape, &reference, &other);
            assert_eq!(n, 0, "{name}: the {} engine follows the same steps", engine.name());
            let steps = |f: &Frame| f.steps.iter().map(|&s| s as u64).sum::<u64>();
            assert_eq!(steps(&reference), steps(&other), "{name}: {} steps", engine.name());
        }
    }
}

/// The packet marcher drives the same state machine with the same values
/// as the single-ray marcher over the same programs, and hands the hits to
/// the same shading code: the images are identical, bit for bit, with and
/// without supersampling.
#[test]
fn packet_engine_gives_the_program_engines_image_exactly() {
    for name in builtin_names() {
        for spp in [1, 2] {
            let mut scene = builtin(name).unwrap();
            let opts = RenderOptions { width: 72, height: 40, spp, threads: Some(2), ..RenderOptions::default() };
            scene.settings.engine = Engine::Program;
            let (a, sa) = render(&scene, &opts, &|_, _| {}).unwrap();
            scene.settings.engine = Engine::Packet;
            let (b, sb) = render(&scene, &opts, &|_, _| {}).unwrap();
            let bits = |f: &Frame| {
                let v3 = |v: &[Vec3]| v.iter().flat_map(|c| c.to_array().map(f32::to_bits)).collect::<Vec<_>>();
                (v3(&f.color), f.depth.iter().map(|d| d.to_bits()).collect::<Vec<_>>(), v3(&f.normal), f.steps.clone())
            };
            assert!(bits(&a) == bits(&b), "{name}, spp {spp}: the packet engine's image differs");
            assert_eq!((sa.primary_rays, sa.primary_steps), (sb.primary_rays, sb.primary_steps), "{name}");
        }
    }
}

#[test]
fn relaxed_marching_matches_hart_on_builtin_scenes() {
    for name in builtin_names() {
        let scene = builtin(name).unwrap();
        for engine in Engine::ALL {
            let hart = go_with(&scene, engine, MarchMode::Hart);
            let relaxed = go_with(&scene, engine, MarchMode::Relaxed);
            let near = assert_same_image(&format!("{name}: relaxed, {}", engine.name()), &scene.shape, &hart, &relaxed);
            let total = |f: &Frame| f.steps.iter().map(|&s| s as u64).sum::<u64>();
            let (h, r) = (total(&hart), total(&relaxed));
            // Only the default scene, with its grazing views of the ground,
            // is guaranteed a saving; see `march::RELAXATION`.
            if *name == "default" {
                assert!(r < h, "{name}: relaxed took {r} steps, Hart {h}");
            }
            println!(
                "{name}, {}: relaxed/Hart steps {:.3}, {near} near-miss depths differ",
                engine.name(),
                r as f64 / h as f64
            );
        }
    }
}
