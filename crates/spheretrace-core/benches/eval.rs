//! Point evaluation of a 64-sphere union, per evaluator, and the compile
//! time of its program.
//!
//! `cargo bench -p spheretrace-core --bench eval` (add `-- --quick` for a
//! short run).

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use spheretrace_core::glam::Vec3;
use spheretrace_core::program::{Backend, Evaluator, Program};
use spheretrace_core::{sphere, union, Shape};

/// Points per iteration.
const POINTS: usize = 4096;

/// 64 spheres of radius 0.15 at {−1, −⅓, ⅓, 1}³, one flat union (the
/// renderer's benchmark model (b)).
fn many_spheres() -> Shape {
    let c = [-1.0, -1.0 / 3.0, 1.0 / 3.0, 1.0];
    let mut v = Vec::with_capacity(64);
    for &z in &c {
        for &y in &c {
            for &x in &c {
                v.push(sphere(0.15).translate(x, y, z));
            }
        }
    }
    union(v)
}

/// Deterministic pseudo-random points in [−1.2, 1.2]³.
fn points() -> Vec<Vec3> {
    let mut s = 0x9e37_79b9_7f4a_7c15u64;
    let mut next = move || {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        (s >> 40) as f32 / (1u64 << 24) as f32 * 2.4 - 1.2
    };
    (0..POINTS).map(|_| Vec3::new(next(), next(), next())).collect()
}

fn eval(c: &mut Criterion) {
    let shape = many_spheres();
    let prog = Program::compile(&shape);
    let pts = points();
    let (x, y, z): (Vec<f32>, Vec<f32>, Vec<f32>) =
        (pts.iter().map(|p| p.x).collect(), pts.iter().map(|p| p.y).collect(), pts.iter().map(|p| p.z).collect());

    let mut g = c.benchmark_group("eval_64_spheres");
    g.throughput(Throughput::Elements(POINTS as u64));
    g.bench_function("reference", |b| {
        b.iter(|| {
            let mut acc = 0.0;
            for &p in &pts {
                acc += shape.distance(black_box(p));
            }
            acc
        })
    });
    g.bench_function("program_scalar", |b| {
        let mut ev = Evaluator::new();
        b.iter(|| {
            let mut acc = 0.0;
            for &p in &pts {
                acc += ev.eval_point(&prog, black_box(p));
            }
            acc
        })
    });
    for backend in Backend::available() {
        g.bench_function(format!("program_batch_{}", backend.name()), |b| {
            let mut ev = Evaluator::with_backend(backend).expect("available backend");
            let mut out = vec![0.0; POINTS];
            b.iter(|| {
                ev.eval_batch(&prog, black_box(&x), black_box(&y), black_box(&z), &mut out);
                out[POINTS - 1]
            })
        });
    }
    g.finish();

    let mut g = c.benchmark_group("compile");
    g.bench_function("program_64_spheres", |b| b.iter(|| Program::compile(black_box(&shape))));
    g.finish();
}

criterion_group!(benches, eval);
criterion_main!(benches);
