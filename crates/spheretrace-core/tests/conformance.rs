//! One conformance suite for every evaluator: the reference interpreter
//! (the oracle), the compiled program one point at a time, and its batch
//! evaluator on every SIMD backend the CPU has. Each must agree with the
//! reference within `1e-5·max(1, |d|)` on every primitive and on random
//! trees of every node kind.

mod common;

use std::collections::BTreeSet;
use std::sync::Arc;

use common::*;
use glam::Vec3;
use spheretrace_core::program::{Backend, Evaluator, Instr, Program, LANES};
use spheretrace_core::{
    box_frame, capped_cone, capped_torus, capsule, cone, cuboid, cylinder, ellipsoid, hex_prism, infinite_cylinder,
    intersection, link, octahedron, plane, pyramid, round_box, round_cone, sphere, torus, tri_prism, union, Aabb, Grid,
    Material, Node, Pattern, Shape, CATALOG,
};

/// An evaluator under test: distances of `shape` at `points`.
type EvalFn = Box<dyn Fn(&Shape, &[Vec3]) -> Vec<f32>>;

/// Every evaluator, by name. The suite below runs each against the
/// reference; a new backend joins by adding a line here.
fn evaluators() -> Vec<(String, EvalFn)> {
    let mut v: Vec<(String, EvalFn)> = vec![
        ("reference".into(), Box::new(|s: &Shape, pts: &[Vec3]| pts.iter().map(|&p| s.distance(p)).collect())),
        (
            "program scalar".into(),
            Box::new(|s: &Shape, pts: &[Vec3]| {
                let prog = Program::compile(s);
                let mut e = Evaluator::new();
                pts.iter().map(|&p| e.eval_point(&prog, p)).collect()
            }),
        ),
    ];
    v.push((
        "program chunks".into(),
        Box::new(|s: &Shape, pts: &[Vec3]| {
            let prog = Program::compile(s);
            let mut e = Evaluator::new();
            let mut out = Vec::with_capacity(pts.len());
            for chunk in pts.chunks(LANES) {
                let mut p = [[0.0; LANES]; 3];
                for l in 0..LANES {
                    let q = chunk[l.min(chunk.len() - 1)];
                    (p[0][l], p[1][l], p[2][l]) = (q.x, q.y, q.z);
                }
                out.extend_from_slice(&e.eval_chunk(&prog, p)[..chunk.len()]);
            }
            out
        }),
    ));
    for backend in Backend::available() {
        v.push((
            format!("program batch {}", backend.name()),
            Box::new(move |s: &Shape, pts: &[Vec3]| {
                let prog = Program::compile(s);
                let mut e = Evaluator::with_backend(backend).unwrap();
                let x: Vec<f32> = pts.iter().map(|p| p.x).collect();
                let y: Vec<f32> = pts.iter().map(|p| p.y).collect();
                let z: Vec<f32> = pts.iter().map(|p| p.z).collect();
                let mut out = vec![f32::NAN; pts.len()];
                e.eval_batch(&prog, &x, &y, &z, &mut out);
                out
            }),
        ));
    }
    v
}

/// Asserts that every evaluator agrees with the reference on `points`.
fn conforms(label: &str, shape: &Shape, points: &[Vec3]) {
    let want: Vec<f32> = points.iter().map(|&p| shape.distance(p)).collect();
    for (name, eval) in evaluators() {
        let got = eval(shape, points);
        assert_eq!(got.len(), want.len());
        for (i, (&g, &w)) in got.iter().zip(&want).enumerate() {
            let ok = if w.is_finite() { (g - w).abs() <= 1e-5 * w.abs().max(1.0) } else { g == w || w.is_nan() };
            assert!(ok, "{label}: {name} gives {g}, reference {w} at {}\n{shape:?}", points[i]);
        }
    }
}

fn points(rng: &mut Rng, n: usize, r: f32) -> Vec<Vec3> {
    (0..n).map(|_| rng.vec3(-r, r)).collect()
}

fn primitives() -> Vec<Shape> {
    vec![
        sphere(0.8),
        cuboid(Vec3::new(0.6, 0.9, 0.4)),
        plane(Vec3::new(0.3, 1.0, -0.5), 0.2),
        round_box(Vec3::new(0.7, 0.5, 0.4), 0.15),
        box_frame(Vec3::new(0.8, 0.6, 0.5), 0.12),
        torus(0.7, 0.25),
        capped_torus(110.0, 0.8, 0.2),
        link(0.4, 0.5, 0.15),
        infinite_cylinder(0.6),
        cylinder(0.5, 0.8),
        capsule(Vec3::new(-0.4, -0.3, 0.2), Vec3::new(0.5, 0.6, -0.1), 0.3),
        cone(0.6, 1.1),
        capped_cone(0.7, 0.6, 0.25),
        round_cone(0.5, 0.2, 0.9),
        ellipsoid(Vec3::new(0.9, 0.5, 0.3)),
        octahedron(0.9),
        pyramid(0.5, 0.8),
        hex_prism(0.5, 0.6),
        tri_prism(0.7, 0.5),
    ]
}

#[test]
fn every_primitive_conforms() {
    let prims = primitives();
    let names: BTreeSet<&str> = prims
        .iter()
        .map(|s| match s.node() {
            Node::Primitive(p) => p.info().name,
            _ => unreachable!(),
        })
        .collect();
    let catalog: BTreeSet<&str> = CATALOG.iter().map(|i| i.name).collect();
    assert_eq!(names, catalog, "the suite must cover every primitive");
    let mut rng = Rng::new(1);
    for s in &prims {
        // 203 points: batches end with a partial chunk.
        let pts = points(&mut rng, 203, 2.0);
        conforms(&format!("{s:?}"), s, &pts);
    }
}

fn leaf(rng: &mut Rng) -> Shape {
    let prims = primitives();
    let s = match rng.below(4) {
        0 => sphere(rng.range(0.2, 1.0)),
        1 => cuboid(rng.vec3(0.1, 0.8)),
        2 => cuboid(rng.vec3(0.1, 0.5)).round(0.1),
        _ => prims[rng.below(prims.len() as u32) as usize].scale(0.7),
    };
    let c = rng.vec3(-1.0, 1.0);
    s.translate(c.x, c.y, c.z)
}

/// A random tree of every node kind, `depth` levels deep.
fn tree(rng: &mut Rng, depth: u32) -> Shape {
    if depth == 0 {
        return leaf(rng);
    }
    let a = tree(rng, depth - 1);
    match rng.below(26) {
        0 => &a | &tree(rng, depth - 1),
        1 => &a & &tree(rng, depth - 1).round(0.5),
        2 => &a - &tree(rng, depth - 1),
        3 => a.smooth_union(&tree(rng, depth - 1), rng.range(0.05, 0.5)),
        4 => a.smooth_intersection(&tree(rng, depth - 1), rng.range(0.05, 0.5)),
        5 => a.smooth_difference(&tree(rng, depth - 1), rng.range(0.05, 0.5)),
        6 => a.chamfer_union(&tree(rng, depth - 1), rng.range(0.05, 0.3)),
        7 => a.chamfer_intersection(&tree(rng, depth - 1), rng.range(0.05, 0.3)),
        8 => a.chamfer_difference(&tree(rng, depth - 1), rng.range(0.05, 0.3)),
        9 => a.rotate(rng.unit(), rng.range(-180.0, 180.0)),
        10 => a.scale(rng.range(0.5, 2.0)),
        11 => a.scale_xyz(rng.vec3(0.5, 2.0)).translate(0.3, -0.2, 0.1).rotate_y(30.0),
        12 => a.twist(rng.range(-1.5, 1.5)),
        13 => a.bend(rng.range(-0.5, 0.5)),
        14 => a.repeat(Vec3::new(3.0, 0.0, 0.0)),
        15 => a.repeat_limited(Vec3::new(2.5, 0.0, 2.5), Vec3::new(1.0, 0.0, 2.0)),
        16 => a.mirror(true, false, true),
        17 => a.displace(if rng.below(2) == 0 { Pattern::Sines } else { Pattern::Waves }, 0.1, rng.range(1.0, 6.0)),
        18 => a.onion(0.1),
        19 => a.polar(5).elongate(Vec3::new(0.2, 0.0, 0.1)),
        20 => a.color(0.2, 0.5, 0.8).translate(0.1, 0.0, 0.0),
        21 => union([a.clone(), tree(rng, depth - 1), leaf(rng)]),
        22 => intersection([a.clone(), tree(rng, depth - 1).round(0.8), leaf(rng).round(0.8)]),
        // The same node twice: the program evaluates it once.
        23 => &a.rotate_x(20.0) | &a.translate(0.5, 0.0, 0.0).smooth_union(&a, 0.2),
        24 => a.elongate(rng.vec3(0.0, 0.3)),
        _ => a.material(Material::default()).round(0.05),
    }
}

#[test]
fn random_trees_conform() {
    let mut rng = Rng::new(600);
    for t in 0..400 {
        let s = tree(&mut rng, 1 + t % 4);
        let pts = points(&mut rng, 67, 4.0);
        conforms(&format!("tree {t}"), &s, &pts);
    }
}

#[test]
fn empty_and_degenerate_trees_conform() {
    let mut rng = Rng::new(7);
    let pts = points(&mut rng, 20, 3.0);
    conforms("empty union", &union(Vec::<Shape>::new()), &pts);
    conforms("empty intersection", &intersection(Vec::<Shape>::new()), &pts);
    conforms("one-child union", &union([sphere(1.0)]), &pts);
    let g = Grid::from_fn([8, 8, 8], Aabb::symmetric(Vec3::splat(1.5)), |p| p.length() - 1.0).unwrap();
    conforms("grid", &Shape::grid(Arc::new(g)).translate(0.2, 0.0, 0.0), &pts);
}

#[test]
fn transforms_fold_and_shared_subtrees_are_evaluated_once() {
    let s = sphere(1.0).translate(1.0, 0.0, 0.0).rotate_z(30.0).scale(2.0).translate(0.0, 1.0, 0.0);
    let prog = Program::compile(&s);
    // One matrix, one primitive, one factor.
    assert_eq!(prog.instructions().len(), 3, "{:?}", prog.instructions());
    let shared = cuboid(Vec3::ONE).round(0.1);
    let s = union([shared.clone(), shared.clone(), shared.translate(1.0, 0.0, 0.0)]);
    let prog = Program::compile(&s);
    let prims = prog.instructions().iter().filter(|i| matches!(i, spheretrace_core::program::Instr::Prim { .. }));
    assert_eq!(prims.count(), 2, "{:?}", prog.instructions());
}

/// Unions of translated primitives compile to one fused instruction per
/// member (`PrimAt`, then `MinPrimAt`), and still conform, across batch
/// blocks (more than 256 points).
#[test]
fn unions_of_translated_primitives_fuse_and_conform() {
    let mut rng = Rng::new(77);
    let members: Vec<Shape> = (0..40)
        .map(|i| {
            let c = rng.vec3(-2.0, 2.0);
            let s = if i % 3 == 0 { cuboid(Vec3::new(0.2, 0.3, 0.1)) } else { sphere(0.1 + 0.01 * i as f32) };
            s.translate(c.x, c.y, c.z)
        })
        .collect();
    let s = union(members);
    let prog = Program::compile(&s);
    assert_eq!(prog.instructions().len(), 40, "{:?}", prog.instructions());
    assert!(prog.instructions()[1..].iter().all(|i| matches!(i, Instr::MinPrimAt { .. })));
    conforms("fused union", &s, &points(&mut rng, 700, 2.5));
}

#[test]
fn registers_are_reused_on_wide_unions() {
    let s = union((0..1000).map(|i| sphere(0.1).translate(i as f32, 0.0, 0.0)));
    let prog = Program::compile(&s);
    assert!(prog.value_registers() <= 3, "{} value registers", prog.value_registers());
    assert!(prog.point_registers() <= 2, "{} point registers", prog.point_registers());
    conforms("wide union", &s, &[Vec3::new(3.0, 0.2, 0.0), Vec3::new(-1.0, 0.0, 0.0), Vec3::new(999.5, 0.0, 0.0)]);
}

/// A lone translated sphere is recognised, and `sphere_lanes` gives what
/// the evaluator gives for its program bit for bit; other programs are
/// not taken for one.
#[test]
fn lone_spheres_evaluate_as_the_program_does() {
    use spheretrace_core::program::sphere_lanes;
    let mut rng = Rng::new(11);
    let mut ev = Evaluator::new();
    for _ in 0..50 {
        let (r, c) = (rng.range(0.01, 2.0), rng.vec3(-3.0, 3.0));
        let prog = Program::compile(&sphere(r).translate(c.x, c.y, c.z));
        let (offset, radius) = prog.single_sphere().expect("a lone sphere");
        let pts = points(&mut rng, LANES, 4.0);
        let p = [0, 1, 2].map(|a| std::array::from_fn(|l| pts[l][a]));
        let (got, want) = (sphere_lanes(offset, radius, &p), ev.eval_chunk(&prog, p));
        assert_eq!(got.map(f32::to_bits), want.map(f32::to_bits));
        assert_eq!(got[0], sphere(r).translate(c.x, c.y, c.z).distance(pts[0]));
    }
    for s in [cuboid(Vec3::ONE).translate(1.0, 0.0, 0.0), sphere(1.0).scale(2.0), sphere(1.0) | sphere(0.5)] {
        assert!(Program::compile(&s).single_sphere().is_none(), "{s:?}");
    }
}

/// The chunk evaluator's formula for each primitive repeats the scalar one
/// operation for operation, so the packet marcher's values are those of the
/// one-ray marchers bit for bit (which the render engines tests rely on).
#[test]
fn chunk_primitives_are_the_scalar_formulas_bit_for_bit() {
    let mut rng = Rng::new(7);
    for s in &primitives() {
        let prog = Program::compile(s);
        let mut e = Evaluator::new();
        let pts = points(&mut rng, 400, 2.0);
        for chunk in pts.chunks(LANES) {
            let mut p = [[0.0; LANES]; 3];
            for l in 0..LANES {
                (p[0][l], p[1][l], p[2][l]) = (chunk[l].x, chunk[l].y, chunk[l].z);
            }
            let got = e.eval_chunk(&prog, p);
            for (l, q) in chunk.iter().enumerate() {
                assert_eq!(got[l].to_bits(), s.distance(*q).to_bits(), "{s:?} at {q}");
            }
        }
    }
}

/// The tree gradient of a primitive (its central differences, the seven
/// values in one chunk) is `Shape::gradient_central` bit for bit, and its
/// value is the primitive's distance; a union takes the gradient of the
/// child with the smaller value.
#[test]
fn primitive_gradients_are_the_scalar_central_differences_bit_for_bit() {
    let mut rng = Rng::new(11);
    let prims = primitives();
    for (i, s) in prims.iter().enumerate() {
        let other = &prims[(i + 1) % prims.len()].translate(0.3, -0.2, 0.1);
        let both = union([s.clone(), other.clone()]);
        for q in points(&mut rng, 300, 2.0) {
            for delta in [1e-3, 2.5e-4] {
                let bits = |v: Vec3| v.to_array().map(f32::to_bits);
                let want = s.gradient_central(q, delta);
                let (d, g) = s.distance_and_gradient(q, delta);
                assert_eq!(bits(g), bits(want), "{s:?} at {q}");
                assert_eq!(d.to_bits(), s.distance(q).to_bits(), "{s:?} at {q}");
                let near = if other.distance(q) < s.distance(q) { other.gradient(q, delta) } else { want };
                assert_eq!(bits(both.gradient(q, delta)), bits(near), "{s:?} in a union at {q}");
            }
        }
    }
}

/// `box(1,1,1)` at (NaN, 0, 0) gave -1.0, "inside": the primitives' `max`
/// dropped the NaN. A NaN coordinate gives NaN in every evaluator, on
/// primitives and on trees, in any lane of a chunk or batch; infinite
/// coordinates still give numbers.
#[test]
fn nan_points_give_nan_in_every_evaluator() {
    let mut rng = Rng::new(19);
    let mut shapes = primitives();
    shapes.extend((0..40).map(|t| tree(&mut rng, 1 + t % 3)));
    let nan = f32::NAN;
    let mut pts = points(&mut rng, 21, 2.0);
    for (i, p) in [Vec3::new(nan, 0.0, 0.0), Vec3::new(0.0, nan, 0.0), Vec3::new(0.3, 0.1, nan), Vec3::NAN]
        .into_iter()
        .enumerate()
    {
        pts.insert(3 + 5 * i, p);
    }
    for s in &shapes {
        for (name, eval) in evaluators() {
            for (p, d) in pts.iter().zip(eval(s, &pts)) {
                assert_eq!(p.is_nan(), d.is_nan(), "{name} gives {d} at {p}\n{s:?}");
            }
        }
        assert!(s.distance_and_gradient(Vec3::new(nan, 0.0, 0.0), 1e-3).0.is_nan());
        assert!(s.sample(Vec3::new(0.0, 0.0, nan)).distance.is_nan());
    }
    assert!(cuboid(Vec3::ONE).distance(Vec3::new(nan, 0.0, 0.0)).is_nan());
    assert!(!cuboid(Vec3::ONE).distance(Vec3::new(f32::INFINITY, 0.0, 0.0)).is_nan());
}
