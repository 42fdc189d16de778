//! `spheretrace bench`: every engine × march mode side by side in one run,
//! runs interleaved so that machine noise hits them alike; then point
//! evaluation by every evaluator.

use std::io::Write;
use std::time::{Duration, Instant};

use anyhow::{Context, Result};
use spheretrace_core::glam::Vec3;
use spheretrace_core::program::{Backend, Evaluator, Program};
use spheretrace_core::{Aabb, Shape};
use spheretrace_render::march::{Field, PreparedField};
use spheretrace_render::{render, render_geometry, Camera, Engine, MarchMode, Projection, RenderStats, Scene};

use crate::hiargs::BenchJob;
use crate::report;

/// Point evaluations of the evaluation benchmark per evaluator, at most:
/// fewer points for larger programs, so that every table takes about as
/// long.
const EVAL_WORK: usize = 1 << 23;

/// An orthographic camera looking along −z at the middle of `shape`'s
/// box, framing it with a 5% margin; `None` for an unbounded shape.
pub fn front_ortho(shape: &Shape, width: u32, height: u32) -> Option<Camera> {
    let b = shape.bounds();
    if !(b.min.is_finite() && b.max.is_finite()) {
        return None;
    }
    let c = 0.5 * (b.min + b.max);
    let size = b.max - b.min;
    let aspect = width as f32 / height as f32;
    let h = 1.05 * size.y.max(size.x / aspect).max(1e-3);
    Some(Camera {
        eye: Vec3::new(c.x, c.y, b.max.z + 1.0 + size.z),
        target: c,
        up: Vec3::Y,
        projection: Projection::Orthographic { height: h },
    })
}

pub fn run(job: &BenchJob, out: &mut dyn Write) -> Result<()> {
    for (name, scene) in &job.scenes {
        bench_scene(job, name, scene, out)?;
    }
    Ok(())
}

fn bench_scene(job: &BenchJob, name: &str, scene: &Scene, out: &mut dyn Write) -> Result<()> {
    let o = &job.options;
    let threads = match o.threads {
        Some(n) => n.to_string(),
        None => format!("all ({})", std::thread::available_parallelism().map_or(1, |n| n.get())),
    };
    writeln!(
        out,
        "bench: scene '{name}', {}x{}, {}{}, {} camera, threads: {threads}, {} runs per mode",
        o.width,
        o.height,
        if job.geometry { "depth and normals only".to_string() } else { format!("{}x{} spp", o.spp, o.spp) },
        if o.adaptive && !job.geometry { " (adaptive)" } else { "" },
        match scene.camera.projection {
            Projection::Orthographic { .. } => "orthographic",
            Projection::Perspective { .. } => "perspective",
        },
        job.repeat
    )?;
    let modes: Vec<(Engine, MarchMode, bool)> = job
        .pruning
        .iter()
        .flat_map(|&p| job.marches.iter().flat_map(move |&m| job.engines.iter().map(move |&e| (e, m, p))))
        .collect();
    // Rows without pruning are marked, as `reference-np`.
    let label = |e: Engine, pruning: bool| format!("{}{}", e.name(), if pruning { "" } else { "-np" });
    let mut runs: Vec<Vec<(Duration, RenderStats)>> = vec![Vec::new(); modes.len()];
    for k in 1..=job.repeat {
        let mut line = format!("  run {k}/{}:", job.repeat);
        for (i, &(engine, march, pruning)) in modes.iter().enumerate() {
            let mut scene = scene.clone();
            scene.settings.engine = engine;
            scene.settings.march = march;
            scene.settings.pruning = pruning;
            let start = Instant::now();
            let (_, stats) =
                if job.geometry { render_geometry(&scene, o, &|_, _| {}) } else { render(&scene, o, &|_, _| {}) }
                    .with_context(|| format!("rendering scene '{name}' failed"))?;
            let elapsed = start.elapsed();
            line += &format!(" {} {} {}", label(engine, pruning), march.name(), report::duration(elapsed));
            runs[i].push((elapsed, stats));
        }
        writeln!(out, "{line}")?;
    }
    writeln!(
        out,
        "{:<12} {:<8} {:>10} {:>14} {:>16} {:>14} {:>9}",
        "engine", "march", "median", "rays/s", "evaluations/s", "steps per ray", "time/ref"
    )?;
    let mut base = None;
    for (runs, &(engine, march, pruning)) in runs.iter_mut().zip(&modes) {
        runs.sort_by_key(|(d, _)| *d);
        // The upper median for an even count: a real run, not an average.
        let (median, stats) = runs[runs.len() / 2];
        let base = *base.get_or_insert(median);
        writeln!(
            out,
            "{:<12} {:<8} {:>10} {:>14} {:>16} {:>14} {:>9.3}",
            label(engine, pruning),
            march.name(),
            report::duration(median),
            format!("{}rays/s", report::rate(stats.primary_rays, median)),
            format!("{}evals/s", report::rate(stats.evaluations, median)),
            report::mean(stats.primary_steps, stats.primary_rays),
            median.as_secs_f64() / base.as_secs_f64(),
        )?;
    }
    if job.eval {
        eval_bench(&scene.shape, job.repeat, out)?;
    }
    Ok(())
}

/// Distances at up to 2^18 points of the shape's box (clipped to
/// ±10) by every evaluator, one thread, best of `repeat`.
fn eval_bench(shape: &Shape, repeat: u32, out: &mut dyn Write) -> Result<()> {
    let b = shape.bounds().intersection(&Aabb::symmetric(Vec3::splat(10.0)));
    let b = if b.is_empty() { Aabb::symmetric(Vec3::ONE) } else { b };
    // A fixed low-discrepancy sequence: the same points every run.
    let frac = |x: f64| (x - x.floor()) as f32;
    let program = Program::compile(shape);
    let n = (EVAL_WORK / program.instructions().len().max(1)).clamp(1 << 10, 1 << 18);
    let pts: Vec<Vec3> = (0..n)
        .map(|i| {
            let i = i as f64 + 0.5;
            let u = Vec3::new(frac(i * 0.819_172_513), frac(i * 0.671_043_607), frac(i * 0.549_700_477));
            b.min + (b.max - b.min) * u
        })
        .collect();
    let (x, y, z): (Vec<f32>, Vec<f32>, Vec<f32>) =
        (pts.iter().map(|p| p.x).collect(), pts.iter().map(|p| p.y).collect(), pts.iter().map(|p| p.z).collect());
    let best = |f: &mut dyn FnMut(&mut [f32])| {
        let mut buf = vec![0.0f32; n];
        let mut best = Duration::MAX;
        for _ in 0..repeat {
            let start = Instant::now();
            f(&mut buf);
            best = best.min(start.elapsed());
        }
        best
    };
    let mut rows: Vec<(String, Duration)> = Vec::new();
    rows.push((
        "reference".into(),
        best(&mut |o| {
            for (o, p) in o.iter_mut().zip(&pts) {
                *o = shape.distance(*p);
            }
        }),
    ));
    let mut e = Evaluator::new();
    rows.push((
        "program scalar".into(),
        best(&mut |o| {
            for (o, p) in o.iter_mut().zip(&pts) {
                *o = e.eval_point(&program, *p);
            }
        }),
    ));
    for backend in Backend::available() {
        let mut e = Evaluator::with_backend(backend).expect("listed as available");
        rows.push((format!("program batch {}", backend.name()), best(&mut |o| e.eval_batch(&program, &x, &y, &z, o))));
    }
    // Pruned: the marcher's field, which evaluates only the objects of the
    // root union whose boxes are nearer than the best value so far (through
    // the hierarchy for large unions).
    let prepared = PreparedField::new(shape, true);
    let mut field = Field::prepared(&prepared);
    rows.push((
        "program pruned (D/L)".into(),
        best(&mut |o| {
            for (o, p) in o.iter_mut().zip(&pts) {
                *o = field.distance(*p);
            }
        }),
    ));
    writeln!(
        out,
        "point evaluation, {n} points, 1 thread, {} instructions ({} fallback):",
        program.instructions().len(),
        program.fallback_count()
    )?;
    let base = rows[0].1;
    for (name, d) in &rows {
        writeln!(
            out,
            "  {name:<24} {:>10} {:>16} {:>7.2}x",
            report::duration(*d),
            format!("{}points/s", report::rate(n as u64, *d)),
            base.as_secs_f64() / d.as_secs_f64()
        )?;
    }
    Ok(())
}
