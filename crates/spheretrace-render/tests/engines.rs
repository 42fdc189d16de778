//! Every engine gives the image of plain sphere tracing with the reference
//! evaluator: the same hit mask, and depth within the refinement
//! tolerance, on every built-in scene; so does over-relaxed marching,
//! in fewer steps on the default scene.

use spheretrace_core::glam::Vec3;
use spheretrace_core::Shape;
use spheretrace_render::march::REFINE_TOLERANCE;
use spheretrace_render::{
    builtin, builtin_names, render, render_geometry, Engine, Frame, MarchMode, Projection, RenderOptions, Scene,
    ShadowMode,
};

/// Renders `scene` with the program engine, then the packet engine (which
/// it leaves set), checks that the two frames are the same bit for bit
/// and took the same primary rays and steps, and returns the packet
/// engine's frame.
fn assert_packet_matches(scene: &mut Scene, opts: &RenderOptions, label: &str) -> Frame {
    scene.settings.engine = Engine::Program;
    let (a, sa) = render(scene, opts, &|_, _| {}).unwrap();
    scene.settings.engine = Engine::Packet;
    let (b, sb) = render(scene, opts, &|_, _| {}).unwrap();
    assert!(frame_bits(&a) == frame_bits(&b), "{label}: the packet engine's image differs");
    assert_eq!((sa.primary_rays, sa.primary_steps), (sb.primary_rays, sb.primary_steps), "{label}");
    b
}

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
/// a few pixel footprints. So must a ray that meets a surface almost
/// tangentially: two points of it within the tolerance of the surface
/// may lie `2·tol / |n·d|` apart along it. Returns the number of such
/// pixels that differ.
fn assert_same_image(label: &str, scene: &Scene, reference: &Frame, other: &Frame) -> usize {
    let shape = &scene.shape;
    let cam = &scene.camera;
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
            let dir = match cam.projection {
                Projection::Perspective { .. } => (reference.position[i] - cam.eye).normalize(),
                Projection::Orthographic { .. } => (cam.target - cam.eye).normalize(),
            };
            let slope = reference.normal[i].dot(dir).abs();
            let grazing = (a - b).abs() * slope <= 2.0 * tol && (a - b).abs() <= 0.1 * a;
            assert!((a - b).abs() <= tol || grazing, "{label}: depth {a} vs {b} at pixel ({x}, {y}), |n·d| {slope}");
            if a != b && (a - b).abs() > tol {
                near_misses += 1;
            }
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
            let n = assert_same_image(&format!("{name}: {}", engine.name()), &scene, &reference, &other);
            assert_eq!(n, 0, "{name}: the {} engine follows the same steps", engine.name());
            let steps = |f: &Frame| f.steps.iter().map(|&s| s as u64).sum::<u64>();
            assert_eq!(steps(&reference), steps(&other), "{name}: {} steps", engine.name());
        }
    }
}

/// Every AOV of a frame, as bits.
fn frame_bits(f: &Frame) -> Vec<u32> {
    let v3 = |v: &[Vec3]| v.iter().flat_map(|c| c.to_array().map(f32::to_bits)).collect::<Vec<_>>();
    let mut bits = v3(&f.color);
    bits.extend(f.depth.iter().map(|d| d.to_bits()));
    bits.extend(v3(&f.normal));
    bits.extend(v3(&f.position));
    bits.extend(v3(&f.material));
    bits.extend(&f.steps);
    bits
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
            assert_packet_matches(&mut scene, &opts, &format!("{name}, spp {spp}"));
            // Depth and normals only, likewise.
            let (ga, _) = render_geometry(&scene, &opts, &|_, _| {}).unwrap();
            scene.settings.engine = Engine::Program;
            let (gb, _) = render_geometry(&scene, &opts, &|_, _| {}).unwrap();
            assert!(frame_bits(&ga) == frame_bits(&gb), "{name}: geometry renders differ");
            assert!(ga.color.iter().chain(&ga.material).all(|c| *c == Vec3::ZERO), "{name}: geometry is unshaded");
        }
    }
    // Relaxed marching, whose steps the packet marcher also takes in SIMD.
    for name in builtin_names() {
        let mut scene = builtin(name).unwrap();
        scene.settings.march = MarchMode::Relaxed;
        let opts = RenderOptions { width: 72, height: 40, threads: Some(2), ..RenderOptions::default() };
        assert_packet_matches(&mut scene, &opts, &format!("{name}, relaxed"));
    }
    // The other shadow modes on the default scene (the built-ins use the
    // improved soft shadows).
    for mode in [ShadowMode::SoftClassic, ShadowMode::Hard, ShadowMode::None] {
        let mut scene = builtin("default").unwrap();
        scene.settings.shadows = mode;
        let opts = RenderOptions { width: 72, height: 40, threads: Some(2), ..RenderOptions::default() };
        assert_packet_matches(&mut scene, &opts, &format!("default, {mode:?}"));
    }
}

#[test]
fn relaxed_marching_matches_hart_on_builtin_scenes() {
    for name in builtin_names() {
        let scene = builtin(name).unwrap();
        for engine in Engine::ALL {
            let hart = go_with(&scene, engine, MarchMode::Hart);
            let relaxed = go_with(&scene, engine, MarchMode::Relaxed);
            let near = assert_same_image(&format!("{name}: relaxed, {}", engine.name()), &scene, &hart, &relaxed);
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

/// A small deterministic generator (SplitMix64), for the random scenes.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }

    fn f(&mut self, lo: f32, hi: f32) -> f32 {
        lo + (hi - lo) * (self.next() >> 40) as f32 / (1u64 << 24) as f32
    }
}

/// Random unions (some large enough for the hierarchy, some with a ground
/// plane), random perspective and orthographic cameras, 1 and 3×3 samples:
/// the packet engine's per-tile pruning must never drop an object a ray
/// needs, so its images equal the program engine's bit for bit.
#[test]
fn packet_engine_matches_on_random_scenes() {
    use spheretrace_core::{cuboid, plane, sphere, torus, union};
    use spheretrace_render::{Camera, Projection};
    let mut rng = Rng(2026);
    for case in 0..32 {
        let n = [3, 12, 60, 200][case % 4];
        let mut members: Vec<Shape> = (0..n)
            .map(|i| {
                let (x, y, z) = (rng.f(-2.0, 2.0), rng.f(-1.0, 1.5), rng.f(-2.0, 2.0));
                let r = rng.f(0.05, 0.4);
                let s = match i % 4 {
                    0 => sphere(r),
                    1 => cuboid(Vec3::new(r, 0.7 * r, 1.2 * r)).rotate_y(rng.f(0.0, 90.0)),
                    2 => torus(r, 0.3 * r).rotate_x(rng.f(0.0, 90.0)),
                    _ => sphere(r).smooth_union(&sphere(0.8 * r).translate(r, 0.0, 0.0), 0.1),
                };
                s.translate(x, y, z).color(rng.f(0.0, 1.0), 0.5, 0.5)
            })
            .collect();
        if case % 3 == 0 {
            members.push(plane(Vec3::Y, -1.2));
        }
        let mut scene = builtin("spheres").unwrap();
        scene.shape = union(members);
        let eye = Vec3::new(rng.f(-6.0, 6.0), rng.f(0.5, 4.0), rng.f(3.0, 7.0));
        let projection = if case % 2 == 0 {
            Projection::Perspective { fov_degrees: rng.f(20.0, 90.0) }
        } else {
            Projection::Orthographic { height: rng.f(2.0, 6.0) }
        };
        scene.camera = Camera { eye, target: Vec3::new(rng.f(-0.5, 0.5), 0.0, 0.0), up: Vec3::Y, projection };
        let spp = if case % 4 == 1 { 3 } else { 1 };
        let opts = RenderOptions { width: 53, height: 37, spp, threads: Some(2), ..RenderOptions::default() };
        let b = assert_packet_matches(&mut scene, &opts, &format!("case {case} ({n} objects)"));
        assert!(b.depth.iter().any(|d| d.is_finite()), "case {case}: the view should see something");
    }
}

/// Rays that meet no object's box cost no evaluation in any engine, and a
/// tile that sees only part of a large union evaluates only the objects
/// near its rays.
#[test]
fn missing_rays_cost_nothing() {
    let mut scene = builtin("many").unwrap();
    // Looking away from the spheres.
    scene.camera.target = scene.camera.eye + (scene.camera.eye - scene.camera.target);
    let opts = RenderOptions { width: 40, height: 30, threads: Some(1), ..RenderOptions::default() };
    for engine in Engine::ALL {
        scene.settings.engine = engine;
        let (frame, stats) = render(&scene, &opts, &|_, _| {}).unwrap();
        assert!(frame.depth.iter().all(|d| d.is_infinite()), "{}", engine.name());
        assert_eq!((stats.primary_steps, stats.evaluations), (0, 0), "{}", engine.name());
    }
}

/// Materials: the marcher takes a surface's material from the child of the
/// root union that decides the distance there (its own tag, else the tags
/// above the union), evaluating only that child. Outside the union, where
/// one child is strictly nearest, this equals the reference `Shape::sample`,
/// for the reference and the compiled fields alike, through the hierarchy
/// (many children) or the plain list (few).
#[test]
fn materials_agree_with_the_reference() {
    use spheretrace_core::{sphere, union, Material};
    use spheretrace_render::march::{Field, PreparedField};
    let mut rng = Rng(7);
    for n in [3usize, 40] {
        let members: Vec<Shape> = (0..n)
            .map(|i| {
                let s = sphere(rng.f(0.1, 0.5)).translate(rng.f(-2.0, 2.0), rng.f(-2.0, 2.0), rng.f(-2.0, 2.0));
                let mut color = || Vec3::new(rng.f(0.0, 1.0), rng.f(0.0, 1.0), rng.f(0.0, 1.0));
                match i % 4 {
                    // Untagged: it takes the tag above the union.
                    0 => s,
                    // One tag over the whole member: the same material everywhere.
                    1 | 2 => s.material(Material::from_color(color())),
                    // Tags inside the member (the inner tags win): the material
                    // depends on the point.
                    _ => {
                        let (a, b, c) = (color(), color(), color());
                        let t = sphere(0.2).translate(rng.f(-2.0, 2.0), rng.f(-2.0, 2.0), rng.f(-2.0, 2.0));
                        let parts = s.material(Material::from_color(a)) | t.material(Material::from_color(b));
                        parts.material(Material::from_color(c))
                    }
                }
            })
            .collect();
        let shape = union(members.clone()).material(Material::from_color(Vec3::new(0.1, 0.9, 0.1)));
        for compile in [false, true] {
            let prepared = PreparedField::new(&shape, compile);
            let mut field = Field::prepared(&prepared);
            let mut checked = 0;
            for _ in 0..500 {
                let p = Vec3::new(rng.f(-2.5, 2.5), rng.f(-2.5, 2.5), rng.f(-2.5, 2.5));
                // Materials are asked at surface points, never inside the
                // union (where any value at most 0 is a safe bound, so the
                // culled field may stop at the first member containing the
                // point); skip those, and near-ties of the two nearest.
                let mut d: Vec<f32> = members.iter().map(|m| m.distance(p)).collect();
                d.sort_by(f32::total_cmp);
                if d[0] <= 0.0 || d[1] - d[0] < 1e-4 {
                    continue;
                }
                let want = shape.sample(p).material.unwrap_or_default();
                assert_eq!(field.material(p), want, "{n} members, compiled {compile}, at {p}");
                checked += 1;
            }
            assert!(checked > 250, "{checked}");
        }
    }
}

/// Cameras inside solids (a big sphere around the eye, a box the eye sits
/// in, in unions with objects outside): the packet engine, which takes
/// plain steps from a ray's first value on, hands the rays that start
/// inside back to the single-ray march, and its images equal the program
/// engine's bit for bit.
#[test]
fn packet_engine_matches_with_the_camera_inside_a_solid() {
    use spheretrace_core::{cuboid, sphere, union};
    use spheretrace_render::{Camera, Projection};
    let shells = [
        union([sphere(1.5), cuboid(Vec3::splat(0.4)).translate(3.0, 0.0, 0.0), sphere(0.5).translate(0.0, 0.0, -3.0)]),
        union([cuboid(Vec3::new(0.6, 0.5, 0.6)).translate(0.2, 0.0, 0.3), sphere(0.7).translate(2.5, 0.3, -1.0)]),
    ];
    for (n, shape) in shells.iter().enumerate() {
        for projection in [Projection::Perspective { fov_degrees: 70.0 }, Projection::Orthographic { height: 2.0 }] {
            let mut scene = builtin("spheres").unwrap();
            scene.shape = shape.clone();
            scene.camera =
                Camera { eye: Vec3::new(0.1, 0.1, 0.2), target: Vec3::new(3.0, 0.0, -2.0), up: Vec3::Y, projection };
            let opts = RenderOptions { width: 48, height: 32, threads: Some(2), ..RenderOptions::default() };
            let b = assert_packet_matches(&mut scene, &opts, &format!("shape {n}, {projection:?}"));
            assert!(b.depth.iter().any(|d| d.is_finite()), "shape {n}: something is seen");
        }
    }
}

/// Pruning (the hierarchy, per-ray and per-tile culling, interval bounds)
/// against the whole tree evaluated at every step, on every built-in
/// scene but the 10,000-object lattice: the same hit masks, depths within
/// the refinement tolerance, and, where the depths agree, colours within a
/// few percent (soft shadows sample a different, still safe field along
/// their rays).
#[test]
fn pruning_changes_no_image() {
    for &name in builtin_names().iter().filter(|&&n| n != "lattice") {
        let scene = builtin(name).unwrap();
        for engine in [Engine::Reference, Engine::Packet] {
            let opts = RenderOptions { width: 64, height: 40, threads: Some(2), ..RenderOptions::default() };
            let mut scene = scene.clone();
            scene.settings.engine = engine;
            let (pruned, sp) = render(&scene, &opts, &|_, _| {}).unwrap();
            scene.settings.pruning = false;
            let (whole, sw) = render(&scene, &opts, &|_, _| {}).unwrap();
            let label = format!("{name}, {}: pruned vs whole tree", engine.name());
            assert_same_image(&label, &scene, &whole, &pruned);
            // Colours where the depths agree (near misses at silhouettes
            // have no one hit point, so no one colour).
            let mut worst = 0.0f32;
            for i in 0..whole.depth.len() {
                let (a, b) = (whole.depth[i], pruned.depth[i]);
                if !a.is_finite() || (a - b).abs() <= 4.0 * REFINE_TOLERANCE * a.max(1.0) {
                    worst = worst.max((whole.color[i] - pruned.color[i]).abs().max_element());
                }
            }
            assert!(worst < 0.02, "{label}: colour differs by {worst}");
            println!("{label}: colours within {worst}; {} vs {} field evaluations", sp.evaluations, sw.evaluations);
        }
    }
}
