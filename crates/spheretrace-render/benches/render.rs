//! Render stages per engine: depth-and-normal renders of the built-in
//! "many" scene and full shaded renders of "default".
//!
//! `cargo bench -p spheretrace-render --bench render` (add `-- --quick` for
//! a short run).

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use spheretrace_render::{builtin, render, render_geometry, Engine, RenderOptions, Scene};

fn scene(name: &str, engine: Engine) -> Scene {
    let mut scene = builtin(name).expect("built-in scene");
    scene.settings.engine = engine;
    scene
}

fn stages(c: &mut Criterion) {
    let opts = RenderOptions { width: 128, height: 128, ..RenderOptions::default() };
    let mut g = c.benchmark_group("render_geometry_many_128x128");
    g.sample_size(10);
    g.throughput(Throughput::Elements(u64::from(opts.width * opts.height)));
    for engine in Engine::ALL {
        let s = scene("many", engine);
        g.bench_function(engine.name(), |b| b.iter(|| render_geometry(&s, &opts, &|_, _| {}).expect("render")));
    }
    g.finish();

    let opts = RenderOptions { width: 160, height: 90, ..RenderOptions::default() };
    let mut g = c.benchmark_group("render_default_160x90");
    g.sample_size(10);
    g.throughput(Throughput::Elements(u64::from(opts.width * opts.height)));
    for engine in Engine::ALL {
        let s = scene("default", engine);
        g.bench_function(engine.name(), |b| b.iter(|| render(&s, &opts, &|_, _| {}).expect("render")));
    }
    g.finish();
}

criterion_group!(benches, stages);
criterion_main!(benches);
