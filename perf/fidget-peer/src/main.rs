//! Side-by-side benchmark of spheretrace against Fidget 0.5.1 (JIT backend).
//!
//! 1. Depth-and-normal images at 1024 × 1024 (orthographic, looking along
//!    −z) of the same models: Fidget's voxel renderer (`fidget::raster::voxel`,
//!    1024³ voxels) against `spheretrace_render::render_geometry` with every
//!    `Engine`, on 1 and 2 threads; hit masks, depths and normals compared.
//! 2. Bulk evaluation of 1,000,000 points of model (b) on 1 thread:
//!    Fidget's JIT float-slice evaluator (plain and with interval pruning)
//!    against `spheretrace_core::program::Evaluator::eval_batch`.
//!
//! Run with `bash perf/fidget-peer/run.sh [options]`; `--help` lists them.

use std::time::{Duration, Instant};

use fidget::context::{Context, Node};
use fidget::eval::{BulkEvaluator, Function, Tape};
use fidget::jit::{JitFloatSliceEval, JitShape};
use fidget::raster::voxel::{self, EvalConfig, GeometryPixel, RenderConfig};
use fidget::render::{CancelToken, ThreadPool, VoxelSize};
use fidget::shape::EzShape;
use fidget::types::Interval;
use fidget::var::Var;
use nalgebra::{Matrix4, Vector3};
use spheretrace_core::glam::Vec3;
use spheretrace_core::program::{Backend, Evaluator, Program};
use spheretrace_core::Shape;
use spheretrace_render::{
    render_geometry, Camera, Channels, Engine, Epsilon, Frame, Projection, RenderOptions, Scene, Settings,
};

// ---------------------------------------------------------------------------
// Options

struct Options {
    reps: usize,
    size: u32,
    threads: Vec<usize>,
    models: Vec<String>,
    fidget_lattice: bool,
    points: usize,
    chunk: usize,
    prune_grids: Vec<usize>,
    render: bool,
    bulk: bool,
}

const HELP: &str = "fidget-peer: spheretrace vs Fidget (JIT) benchmark

options:
  --reps N            timed repetitions per case, after one warm-up (default 5)
  --size N            image side in pixels; Fidget renders N^3 voxels (default 1024)
  --threads LIST      thread counts, comma separated (default 1,2)
  --models LIST       spheres,many,lattice (default all three)
  --no-fidget-lattice render the lattice on our side only
  --points N          bulk-evaluation points (default 1000000)
  --chunk N           chunk size of the chunked bulk rows (default 4096)
  --prune LIST        grid sides G of the pruned Fidget rows, G^3 cells (default 4,8)
  --render-only       skip the bulk evaluation
  --bulk-only         skip the renders";

fn parse_list<T: std::str::FromStr>(s: &str, what: &str) -> Vec<T> {
    s.split(',').map(|v| v.trim().parse().unwrap_or_else(|_| die(&format!("bad {what}: {v:?}")))).collect()
}

fn die(msg: &str) -> ! {
    eprintln!("fidget-peer: {msg}\n\n{HELP}");
    std::process::exit(2)
}

fn parse_options() -> Options {
    let mut o = Options {
        reps: 5,
        size: 1024,
        threads: vec![1, 2],
        models: vec!["spheres".into(), "many".into(), "lattice".into()],
        fidget_lattice: true,
        points: 1_000_000,
        chunk: 4096,
        prune_grids: vec![4, 8],
        render: true,
        bulk: true,
    };
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        let mut value = || args.next().unwrap_or_else(|| die(&format!("{a} needs a value")));
        match a.as_str() {
            "--reps" => o.reps = parse_list(&value(), "--reps")[0],
            "--size" => o.size = parse_list(&value(), "--size")[0],
            "--threads" => o.threads = parse_list(&value(), "--threads"),
            "--models" => o.models = parse_list(&value(), "--models"),
            "--no-fidget-lattice" => o.fidget_lattice = false,
            "--points" => o.points = parse_list(&value(), "--points")[0],
            "--chunk" => o.chunk = parse_list(&value(), "--chunk")[0],
            "--prune" => o.prune_grids = parse_list(&value(), "--prune"),
            "--render-only" => o.bulk = false,
            "--bulk-only" => o.render = false,
            "-h" | "--help" => {
                println!("{HELP}");
                std::process::exit(0)
            }
            _ => die(&format!("unknown argument {a:?}")),
        }
    }
    if o.reps == 0 || o.size < 64 || o.points == 0 || o.chunk == 0 || o.threads.contains(&0) {
        die("reps, points, chunk and threads must be positive and size at least 64");
    }
    o
}

// ---------------------------------------------------------------------------
// Models, described once and built on both sides

#[derive(Clone, Copy)]
enum Prim {
    Sphere { c: [f32; 3], r: f32 },
    Cuboid { c: [f32; 3], h: [f32; 3] },
}

struct Model {
    name: &'static str,
    label: &'static str,
    /// Our shape, from spheretrace-render itself.
    shape: Shape,
    /// The same primitives, for building the Fidget expression (checked
    /// against `shape` by evaluating both).
    prims: Vec<Prim>,
    /// Centre and half size of the cube that both renders cover.
    center: [f32; 3],
    half: f32,
}

fn model(name: &str) -> Model {
    match name {
        "spheres" => Model {
            name: "spheres",
            label: "(a) spheres: sphere + box",
            shape: spheretrace_render::builtin("spheres").expect("builtin spheres").shape,
            prims: vec![Prim::Sphere { c: [0.0; 3], r: 1.0 }, Prim::Cuboid { c: [2.2, 0.0, 0.0], h: [0.7; 3] }],
            // x in [-1, 2.9], y and z in [-1, 1], with a 2% margin.
            center: [0.95, 0.0, 0.0],
            half: 1.95 * 1.02,
        },
        "many" => {
            let c = [-1.0, -1.0 / 3.0, 1.0 / 3.0, 1.0];
            let mut prims = Vec::new();
            for &z in &c {
                for &y in &c {
                    for &x in &c {
                        prims.push(Prim::Sphere { c: [x, y, z], r: 0.15 });
                    }
                }
            }
            Model {
                name: "many",
                label: "(b) many: 64 spheres",
                shape: spheretrace_render::many_shape(),
                prims,
                center: [0.0; 3],
                half: 1.15 * 1.02,
            }
        }
        "lattice" => {
            // Mirrors spheretrace_render::lattice_shape().
            let mut prims = Vec::new();
            for layer in 0..2 {
                let (shift, z) = if layer == 0 { (0.0, 0.03) } else { (0.02, -0.03) };
                for j in 0..50 {
                    for i in 0..100 {
                        let x = -1.98 + 0.04 * i as f32 + shift;
                        let y = -0.98 + 0.04 * j as f32 + shift;
                        prims.push(if (i + j + layer) % 2 == 0 {
                            Prim::Sphere { c: [x, y, z], r: 0.022 }
                        } else {
                            Prim::Cuboid { c: [x, y, z], h: [0.016; 3] }
                        });
                    }
                }
            }
            Model {
                name: "lattice",
                label: "(c) lattice: 10,000 primitives",
                shape: spheretrace_render::lattice_shape(),
                prims,
                center: [0.0; 3],
                half: 2.02 * 1.02,
            }
        }
        _ => die(&format!("unknown model {name:?}")),
    }
}

fn fidget_prim(ctx: &mut Context, p: &Prim) -> Node {
    let axes = ctx.axes();
    let shifted = |ctx: &mut Context, c: &[f32; 3]| -> [Node; 3] {
        std::array::from_fn(|i| if c[i] == 0.0 { axes[i] } else { ctx.sub(axes[i], c[i]).unwrap() })
    };
    match p {
        Prim::Sphere { c, r } => {
            let [dx, dy, dz] = shifted(ctx, c);
            let (x2, y2, z2) = (ctx.square(dx).unwrap(), ctx.square(dy).unwrap(), ctx.square(dz).unwrap());
            let s = ctx.add(x2, y2).unwrap();
            let s = ctx.add(s, z2).unwrap();
            let len = ctx.sqrt(s).unwrap();
            ctx.sub(len, *r).unwrap()
        }
        Prim::Cuboid { c, h } => {
            // q = |p - c| - h; length(max(q, 0)) + min(max(qx, qy, qz), 0)
            let d = shifted(ctx, c);
            let q: [Node; 3] = std::array::from_fn(|i| {
                let a = ctx.abs(d[i]).unwrap();
                ctx.sub(a, h[i]).unwrap()
            });
            let o: [Node; 3] = std::array::from_fn(|i| {
                let m = ctx.max(q[i], 0.0).unwrap();
                ctx.square(m).unwrap()
            });
            let s = ctx.add(o[0], o[1]).unwrap();
            let s = ctx.add(s, o[2]).unwrap();
            let outside = ctx.sqrt(s).unwrap();
            let m = ctx.max(q[1], q[2]).unwrap();
            let m = ctx.max(q[0], m).unwrap();
            let inside = ctx.min(m, 0.0).unwrap();
            ctx.add(outside, inside).unwrap()
        }
    }
}

/// The Fidget expression of the model: a balanced tree of `min`s.
fn fidget_shape(m: &Model) -> JitShape {
    let mut ctx = Context::new();
    let mut level: Vec<Node> = m.prims.iter().map(|p| fidget_prim(&mut ctx, p)).collect();
    while level.len() > 1 {
        level = level.chunks(2).map(|c| if c.len() == 2 { ctx.min(c[0], c[1]).unwrap() } else { c[0] }).collect();
    }
    JitShape::new(&ctx, level[0]).expect("a valid Fidget shape")
}

// ---------------------------------------------------------------------------
// Helpers

struct Rng(u64);

impl Rng {
    fn next_f32(&mut self) -> f32 {
        // xorshift64*; the top 24 bits give a uniform float in [0, 1).
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        (self.0.wrapping_mul(0x2545_f491_4f6c_dd1d) >> 40) as f32 / (1u64 << 24) as f32
    }
}

/// `n` deterministic pseudo-random points, uniform in `[lo, hi]` per axis.
fn random_points(n: usize, lo: [f32; 3], hi: [f32; 3], seed: u64) -> [Vec<f32>; 3] {
    let mut rng = Rng(seed | 1);
    let mut v: [Vec<f32>; 3] = Default::default();
    for _ in 0..n {
        for a in 0..3 {
            v[a].push(lo[a] + (hi[a] - lo[a]) * rng.next_f32());
        }
    }
    v
}

fn median(v: &[Duration]) -> Duration {
    let mut s = v.to_vec();
    s.sort();
    s[s.len() / 2]
}

fn minimum(v: &[Duration]) -> Duration {
    v.iter().copied().min().expect("at least one repetition")
}

fn ms(d: Duration) -> f64 {
    d.as_secs_f64() * 1e3
}

/// Wall and CPU time (all threads of the process) of one run.
#[derive(Clone, Copy)]
struct Timing {
    wall: Duration,
    cpu: Duration,
}

struct Timer(Instant, Duration);

impl Timer {
    fn start() -> Timer {
        let cpu = process_cpu();
        Timer(Instant::now(), cpu)
    }

    fn stop(self) -> Timing {
        let wall = self.0.elapsed();
        Timing { wall, cpu: process_cpu().saturating_sub(self.1) }
    }
}

/// User + system CPU time of this process from /proc/self/stat (clock
/// ticks of 10 ms; zero where /proc is missing).
fn process_cpu() -> Duration {
    let Ok(stat) = std::fs::read_to_string("/proc/self/stat") else { return Duration::ZERO };
    let Some((_, rest)) = stat.rsplit_once(')') else { return Duration::ZERO };
    let f: Vec<u64> = rest.split_whitespace().skip(11).take(2).filter_map(|v| v.parse().ok()).collect();
    Duration::from_millis(10 * f.iter().sum::<u64>())
}

/// The 1-minute load average, to tell whether other work shared the CPUs.
fn load() -> String {
    std::fs::read_to_string("/proc/loadavg").map_or("?".into(), |s| s.split(' ').next().unwrap_or("?").to_string())
}

fn fidget_pool(threads: usize) -> Option<ThreadPool> {
    // Fidget's own single-threaded mode is `threads: None` (one worker on the
    // calling thread); more threads get a rayon pool of that size.
    (threads > 1).then(|| ThreadPool::Custom(rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap()))
}

// ---------------------------------------------------------------------------
// Renders

fn fidget_render(shape: &JitShape, m: &Model, size: u32, pool: Option<&ThreadPool>) -> (Vec<GeometryPixel>, Timing) {
    let [cx, cy, cz] = m.center;
    let cfg = RenderConfig {
        image_size: VoxelSize::from(size),
        // Fidget's screen-to-world map covers [-1, 1]^3; this maps world to
        // model coordinates: model = center + half * world.
        world_to_model: Matrix4::new_translation(&Vector3::new(cx, cy, cz)) * Matrix4::new_scaling(m.half),
    };
    let eval = EvalConfig { tile_sizes: None, threads: pool, cancel: CancelToken::new() };
    let t0 = Timer::start();
    let image =
        voxel::render(shape.clone().try_into().expect("no free variables"), &cfg, &eval).expect("not cancelled");
    let dt = t0.stop();
    (image.take().0, dt)
}

/// Our orthographic camera over the same square as Fidget's view. Fidget
/// samples pixel (i, j) at screen (i, j), i.e. at model
/// `x = cx + half·(2i/N − 1)`, `y = cy + half·(1 − 2(j + 1)/N)`; we sample
/// pixel centres, so the eye moves by half a pixel (−half/N in x and y) to
/// put our rays through the same points.
fn our_scene(m: &Model, size: u32, engine: Engine) -> Scene {
    let [cx, cy, cz] = m.center;
    let px = m.half / size as f32;
    let eye = Vec3::new(cx - px, cy - px, cz + m.half);
    Scene {
        shape: m.shape.clone(),
        camera: Camera {
            eye,
            target: eye - Vec3::Z,
            up: Vec3::Y,
            projection: Projection::Orthographic { height: 2.0 * m.half },
        },
        lights: vec![],
        settings: Settings { engine, ..Settings::default() },
    }
}

/// The hit threshold of the extra, untimed agreement check.
const TIGHT_EPSILON: f32 = 1e-5;

fn our_render(scene: &Scene, size: u32, threads: usize) -> (Frame, Timing) {
    // The frame keeps what Fidget's image holds: depth and normals.
    let opts = RenderOptions {
        width: size,
        height: size,
        threads: Some(threads),
        channels: Channels::DEPTH | Channels::NORMAL,
        ..Default::default()
    };
    let t0 = Timer::start();
    let (frame, _stats) = render_geometry(scene, &opts, &|_, _| {}).expect("render_geometry");
    (frame, t0.stop())
}

/// Hit-mask, depth and normal agreement between the two images.
fn compare(m: &Model, size: u32, fid: &[GeometryPixel], ours: &Frame) -> String {
    let n = size as usize * size as usize;
    let [_, _, cz] = m.center;
    let eye_z = cz + m.half;
    let voxel = 2.0 * m.half / size as f32;
    let (mut mask_diff, mut both, mut saturated) = (0usize, 0usize, 0usize);
    let (mut dsum, mut dmax, mut dbad) = (0f64, 0f32, 0usize);
    let (mut asum, mut amax, mut abad, mut nan) = (0f64, 0f32, 0usize, 0usize);
    for (k, fp) in fid.iter().enumerate().take(n) {
        let fh = fp.depth > 0;
        let oh = ours.depth[k].is_finite();
        if fh != oh {
            mask_diff += 1;
        }
        if !(fh && oh) {
            continue;
        }
        if fp.depth >= size {
            saturated += 1;
            continue;
        }
        both += 1;
        // Fidget: the highest inside voxel is d − 1, at world z
        // 2(d − 1)/N − 1; the surface lies within one voxel above it.
        let d = fp.depth as f32;
        let zf = cz + m.half * (2.0 * (d - 1.0) / size as f32 - 1.0) + 0.5 * voxel;
        let zo = eye_z - ours.depth[k];
        let e = (zo - zf).abs() / voxel;
        dsum += e as f64;
        dmax = dmax.max(e);
        if e > 1.0 {
            dbad += 1;
        }
        // Fidget's gradient is taken in screen coordinates, whose y axis
        // points down: flip it back. It is taken at the last voxel inside
        // the surface, where the exact box's sqrt(0) has no derivative, so
        // box pixels get NaN normals: counted apart.
        let [gx, gy, gz] = fp.normal;
        let nf = Vec3::new(gx, -gy, gz);
        if !nf.is_finite() || nf == Vec3::ZERO {
            nan += 1;
            continue;
        }
        let (nf, no) = (nf.normalize(), ours.normal[k].normalize_or_zero());
        let ang = nf.dot(no).clamp(-1.0, 1.0).acos().to_degrees();
        asum += ang as f64;
        amax = amax.max(ang);
        if ang > 5.0 {
            abad += 1;
        }
    }
    let b = both.max(1) as f64;
    let nb = (both - nan).max(1) as f64;
    format!(
        "hit-mask disagreement {:.4}% ({mask_diff} px); on {both} px hit by both: depth |Δ| mean {:.3} / max {:.2} \
         voxels, {:.3}% > 1 voxel; normal angle mean {:.3}° / max {:.1}°, {:.3}% > 5° (Fidget normal NaN on {nan} px){}",
        100.0 * mask_diff as f64 / n as f64,
        dsum / b,
        dmax,
        100.0 * dbad as f64 / b,
        asum / nb,
        amax,
        100.0 * abad as f64 / nb,
        if saturated > 0 { format!(" ({saturated} saturated Fidget px skipped)") } else { String::new() }
    )
}

/// Max |Fidget − ours| over random points in the model's view cube.
fn check_values(m: &Model, shape: &JitShape) -> f32 {
    let lo = m.center.map(|c| c - m.half);
    let hi = m.center.map(|c| c + m.half);
    let n = if m.prims.len() > 1000 { 20_000 } else { 200_000 };
    let [x, y, z] = random_points(n, lo, hi, 0x5eed);
    let mut ev = JitShape::new_float_slice_eval();
    let tape = shape.ez_float_slice_tape();
    let f = ev.eval(&tape, &x, &y, &z).expect("Fidget bulk eval");
    (0..n).map(|i| (f[i] - m.shape.distance(Vec3::new(x[i], y[i], z[i]))).abs()).fold(0.0, f32::max)
}

struct RenderRow {
    model: &'static str,
    threads: usize,
    /// Timed repetitions (empty when Fidget was skipped).
    fidget: Vec<Duration>,
    ours: Vec<(&'static str, Vec<Duration>)>,
}

fn render_bench(o: &Options) -> Vec<RenderRow> {
    let mut rows = Vec::new();
    let size = o.size;
    for name in &o.models {
        let m = model(name);
        println!(
            "\n== {}  (view: centre {:?}, half size {:.3}; {size}x{size}, Fidget {size}^3 voxels)",
            m.label, m.center, m.half
        );
        let use_fidget = o.fidget_lattice || m.name != "lattice";
        let fshape = if use_fidget {
            let t0 = Instant::now();
            let s = fidget_shape(&m);
            println!("Fidget expression built in {:.1} ms (tape size {})", ms(t0.elapsed()), s.size());
            let err = check_values(&m, &s);
            println!("values: max |Fidget − Shape::distance| = {err:.2e} on random points in the view cube");
            Some(s)
        } else {
            println!("Fidget skipped for this model (--no-fidget-lattice)");
            None
        };
        let scenes: Vec<(Engine, Scene)> = Engine::ALL.iter().map(|&e| (e, our_scene(&m, size, e))).collect();
        for &threads in &o.threads {
            let pool = fidget_pool(threads);
            let mut ft = Vec::new();
            let mut ot: Vec<Vec<Duration>> = vec![Vec::new(); scenes.len()];
            // CPU and wall time summed over the timed runs: how many cores
            // each side actually kept busy.
            let mut fbusy = (Duration::ZERO, Duration::ZERO);
            let mut obusy = vec![(Duration::ZERO, Duration::ZERO); scenes.len()];
            for rep in 0..=o.reps {
                // rep 0 is the warm-up, and the one whose images are compared.
                let fimg = fshape.as_ref().map(|s| {
                    let (img, dt) = fidget_render(s, &m, size, pool.as_ref());
                    if rep > 0 {
                        ft.push(dt.wall);
                        fbusy.0 += dt.cpu;
                        fbusy.1 += dt.wall;
                    }
                    img
                });
                for (k, (e, scene)) in scenes.iter().enumerate() {
                    let (frame, dt) = our_render(scene, size, threads);
                    if rep > 0 {
                        ot[k].push(dt.wall);
                        obusy[k].0 += dt.cpu;
                        obusy[k].1 += dt.wall;
                    } else if let Some(fimg) = &fimg {
                        if threads == o.threads[0] {
                            println!("check {:>10}: {}", e.name(), compare(&m, size, fimg, &frame));
                            if k == 0 {
                                // Our hit test is ε = half a pixel footprint:
                                // rays that pass closer than that to a surface
                                // stop there. A tight ε shows how much of the
                                // difference that accounts for.
                                let mut tight = scene.clone();
                                tight.settings.epsilon = Epsilon::Absolute(TIGHT_EPSILON);
                                let (frame, _) = our_render(&tight, size, threads);
                                println!(
                                    "check {:>10} with ε = {TIGHT_EPSILON:e} (untimed): {}",
                                    e.name(),
                                    compare(&m, size, fimg, &frame)
                                );
                            }
                        }
                    } else if threads == o.threads[0] {
                        let hits = frame.depth.iter().filter(|d| d.is_finite()).count();
                        println!("check {:>10}: {hits} px hit (no Fidget image to compare)", e.name());
                    }
                }
            }
            let row = RenderRow {
                model: m.name,
                threads,
                fidget: ft,
                ours: scenes.iter().zip(ot).map(|((e, _), t)| (e.name(), t)).collect(),
            };
            let mut line = format!("threads {threads}: Fidget ");
            line += &if row.fidget.is_empty() { "-".into() } else { format!("{:.1} ms", ms(median(&row.fidget))) };
            for (e, t) in &row.ours {
                line += &format!(", {e} {:.1} ms", ms(median(t)));
            }
            println!("{line}  (medians of {}; load average {})", o.reps, load());
            let busy = |(c, w): (Duration, Duration)| format!("{:.2}", c.as_secs_f64() / w.as_secs_f64().max(1e-9));
            let mut line = "           cores busy (CPU / wall time): ".to_string();
            if fshape.is_some() {
                line += &format!("Fidget {}, ", busy(fbusy));
            }
            line += &scenes
                .iter()
                .zip(&obusy)
                .map(|((e, _), b)| format!("{} {}", e.name(), busy(*b)))
                .collect::<Vec<_>>()
                .join(", ");
            println!("{line}");
            rows.push(row);
        }
    }
    rows
}

// ---------------------------------------------------------------------------
// Bulk evaluation

struct BulkRow {
    name: String,
    fidget: bool,
    times: Vec<Duration>,
}

type Runner<'a> = Box<dyn FnMut(&mut [f32]) + 'a>;

/// Fidget with interval pruning: the cube is cut into `g`³ cells; the points
/// of each cell are evaluated with the tape simplified by an interval
/// evaluation over the cell (and JIT-compiled again). Times binning,
/// interval evaluation, simplification, compilation, evaluation and the
/// scatter back.
fn fidget_pruned(shape: &JitShape, pts: &[Vec<f32>; 3], lo: f32, hi: f32, g: usize, out: &mut [f32]) -> (usize, usize) {
    let n = out.len();
    let cell = |v: f32| (((v - lo) / (hi - lo) * g as f32) as usize).min(g - 1);
    let ncell = g * g * g;
    let mut count = vec![0usize; ncell + 1];
    let ids: Vec<u32> = (0..n)
        .map(|i| {
            let c = cell(pts[0][i]) + g * (cell(pts[1][i]) + g * cell(pts[2][i]));
            count[c + 1] += 1;
            c as u32
        })
        .collect();
    for c in 0..ncell {
        count[c + 1] += count[c];
    }
    let start = count.clone();
    let mut order = vec![0u32; n];
    let mut sorted: [Vec<f32>; 3] = [vec![0.0; n], vec![0.0; n], vec![0.0; n]];
    for i in 0..n {
        let c = ids[i] as usize;
        let k = count[c];
        count[c] += 1;
        order[k] = i as u32;
        for a in 0..3 {
            sorted[a][k] = pts[a][i];
        }
    }
    let mut ieval = JitShape::new_interval_eval();
    let itape = shape.ez_interval_tape();
    let mut feval = JitShape::new_float_slice_eval();
    let (mut min_size, mut max_size) = (usize::MAX, 0);
    let w = (hi - lo) / g as f32;
    for c in 0..ncell {
        let (a, b) = (start[c], start[c + 1]);
        if a == b {
            continue;
        }
        let (i, j, k) = (c % g, (c / g) % g, c / (g * g));
        let iv = |t: usize| Interval::new(lo + w * t as f32, lo + w * (t + 1) as f32);
        let (_, trace) = ieval.eval(&itape, iv(i), iv(j), iv(k)).expect("interval eval");
        let sub = match trace {
            Some(t) => shape.ez_simplify(t).expect("simplify"),
            None => shape.clone(),
        };
        min_size = min_size.min(sub.size());
        max_size = max_size.max(sub.size());
        let tape = sub.ez_float_slice_tape();
        let r = feval.eval(&tape, &sorted[0][a..b], &sorted[1][a..b], &sorted[2][a..b]).expect("bulk eval");
        for (k, v) in r.iter().enumerate() {
            out[order[a + k] as usize] = *v;
        }
    }
    (min_size, max_size)
}

fn bulk_bench(o: &Options) -> Vec<BulkRow> {
    let m = model("many");
    let n = o.points;
    let chunk = o.chunk;
    println!("\n== bulk evaluation: {} points of {} in [-1.2, 1.2]^3, 1 thread", n, m.label);
    let pts = random_points(n, [-1.2; 3], [1.2; 3], 0xb01c);
    let [x, y, z] = &pts;

    let t0 = Instant::now();
    let fshape = fidget_shape(&m);
    let t_build = t0.elapsed();
    let t0 = Instant::now();
    let ftape = fshape.ez_float_slice_tape();
    let t_jit = t0.elapsed();
    let t0 = Instant::now();
    let prog = Program::compile(&m.shape);
    let t_prog = t0.elapsed();
    println!(
        "setup: Fidget expression + VM tape {:.3} ms (size {}), JIT float-slice tape {:.3} ms; ours Program::compile {:.3} ms ({} instructions)",
        ms(t_build),
        fshape.size(),
        ms(t_jit),
        ms(t_prog),
        prog.instructions().len()
    );

    // The raw evaluator takes the variables in the tape's order and skips
    // ShapeBulkEval's copy of x, y, z into its own buffers.
    let raw_tape = fshape.inner().float_slice_tape(Default::default());
    let vars = raw_tape.vars();
    let mut raw_inputs: Vec<&[f32]> = vec![&[]; vars.len()];
    for (v, s) in [(Var::X, &x[..]), (Var::Y, &y[..]), (Var::Z, &z[..])] {
        if let Some(i) = vars.get(&v) {
            raw_inputs[i] = s;
        }
    }

    let mut runners: Vec<(String, bool, Runner<'_>)> = Vec::new();
    let all = &pts;
    {
        let (fs, ft) = (&fshape, &ftape);
        let mut ev = JitShape::new_float_slice_eval();
        runners.push((
            "Fidget JIT, ShapeBulkEval, 1 call".into(),
            true,
            Box::new(move |out: &mut [f32]| out.copy_from_slice(ev.eval(ft, x, y, z).unwrap())),
        ));
        let mut ev = JitShape::new_float_slice_eval();
        runners.push((
            format!("Fidget JIT, ShapeBulkEval, chunks of {chunk}"),
            true,
            Box::new(move |out: &mut [f32]| {
                for (k, o) in out.chunks_mut(chunk).enumerate() {
                    let r = k * chunk..k * chunk + o.len();
                    o.copy_from_slice(ev.eval(ft, &x[r.clone()], &y[r.clone()], &z[r]).unwrap());
                }
            }),
        ));
        let mut ev = JitFloatSliceEval::default();
        let (rt, ri) = (&raw_tape, &raw_inputs);
        runners.push((
            "Fidget JIT, raw JitFloatSliceEval, 1 call".into(),
            true,
            Box::new(move |out: &mut [f32]| out.copy_from_slice(&ev.eval(rt, ri).unwrap()[0])),
        ));
        let mut ev = JitFloatSliceEval::default();
        let mut chunked: Vec<&[f32]> = raw_inputs.clone();
        runners.push((
            format!("Fidget JIT, raw JitFloatSliceEval, chunks of {chunk}"),
            true,
            Box::new(move |out: &mut [f32]| {
                for (k, o) in out.chunks_mut(chunk).enumerate() {
                    let r = k * chunk..k * chunk + o.len();
                    for (c, s) in chunked.iter_mut().zip(ri.iter()) {
                        *c = &s[r.clone()];
                    }
                    o.copy_from_slice(&ev.eval(rt, &chunked).unwrap()[0]);
                }
            }),
        ));
        for &g in &o.prune_grids {
            runners.push((
                format!("Fidget JIT + pruning, {}^3 cells", g),
                true,
                Box::new(move |out: &mut [f32]| {
                    fidget_pruned(fs, all, -1.2, 1.2, g, out);
                }),
            ));
        }
    }
    for b in Backend::available() {
        let p = &prog;
        let mut ev = Evaluator::with_backend(b).expect("available backend");
        runners.push((
            format!("ours program {}, eval_batch, 1 call", b.name()),
            false,
            Box::new(move |out: &mut [f32]| ev.eval_batch(p, x, y, z, out)),
        ));
        let mut ev = Evaluator::with_backend(b).expect("available backend");
        runners.push((
            format!("ours program {}, eval_batch, chunks of {chunk}", b.name()),
            false,
            Box::new(move |out: &mut [f32]| {
                for (k, o) in out.chunks_mut(chunk).enumerate() {
                    let r = k * chunk..k * chunk + o.len();
                    ev.eval_batch(p, &x[r.clone()], &y[r.clone()], &z[r], o);
                }
            }),
        ));
    }
    {
        let s = &m.shape;
        runners.push((
            "ours reference, Shape::distance per point".into(),
            false,
            Box::new(move |out: &mut [f32]| {
                for (i, o) in out.iter_mut().enumerate() {
                    *o = s.distance(Vec3::new(x[i], y[i], z[i]));
                }
            }),
        ));
    }

    // Warm-up and value check against the reference interpreter.
    let mut reference = vec![0f32; n];
    for (i, r) in reference.iter_mut().enumerate() {
        *r = m.shape.distance(Vec3::new(x[i], y[i], z[i]));
    }
    let mut out = vec![0f32; n];
    for (name, _, run) in runners.iter_mut() {
        out.fill(f32::NAN);
        run(&mut out);
        let err = out.iter().zip(&reference).map(|(a, b)| (a - b).abs()).fold(0.0, f32::max);
        println!("check: max |{name} − Shape::distance| = {err:.2e}");
    }
    for &g in &o.prune_grids {
        let (lo, hi) = fidget_pruned(&fshape, &pts, -1.2, 1.2, g, &mut out);
        println!("pruning {g}^3 cells: simplified tape sizes {lo}..{hi} (full {})", fshape.size());
    }

    let mut times: Vec<Vec<Duration>> = vec![Vec::new(); runners.len()];
    for _ in 0..o.reps {
        for (k, (_, _, run)) in runners.iter_mut().enumerate() {
            let t0 = Instant::now();
            run(&mut out);
            times[k].push(t0.elapsed());
            std::hint::black_box(&out);
        }
    }
    println!("load average after the bulk runs: {}", load());
    runners.into_iter().zip(times).map(|((name, fidget, _), times)| BulkRow { name, fidget, times }).collect()
}

// ---------------------------------------------------------------------------

fn print_render_table(rows: &[RenderRow], size: u32, what: &str, stat: fn(&[Duration]) -> Duration) {
    let reps = rows[0].ours[0].1.len();
    println!("\n### Depth + normal render, {size}×{size} (Fidget: {size}³ voxels), {what} of {reps} runs, ms");
    println!("ratio = Fidget time / our time (> 1: we are faster)\n");
    let mut head = "| model | threads | Fidget JIT |".to_string();
    let mut rule = "|---|---:|---:|".to_string();
    for (e, _) in &rows[0].ours {
        head += &format!(" {e} | ratio |");
        rule += "---:|---:|";
    }
    println!("{head}\n{rule}");
    for r in rows {
        let fidget = (!r.fidget.is_empty()).then(|| stat(&r.fidget));
        let mut line = format!(
            "| {} | {} | {} |",
            r.model,
            r.threads,
            fidget.map_or("skipped".into(), |d| format!("{:.1}", ms(d)))
        );
        for (_, t) in &r.ours {
            let d = stat(t);
            let ratio = fidget.map_or("-".into(), |f| format!("{:.2}", f.as_secs_f64() / d.as_secs_f64()));
            line += &format!(" {:.1} | {ratio} |", ms(d));
        }
        println!("{line}");
    }
}

fn main() {
    let o = parse_options();
    println!(
        "fidget-peer: Fidget 0.5.1 (JIT) vs spheretrace; {} timed reps after a warm-up, medians; {} CPUs available",
        o.reps,
        std::thread::available_parallelism().map_or(0, |n| n.get())
    );
    println!("load average at start: {}", load());
    let render_rows = if o.render { render_bench(&o) } else { Vec::new() };
    let bulk_rows = if o.bulk { bulk_bench(&o) } else { Vec::new() };

    if !render_rows.is_empty() {
        print_render_table(&render_rows, o.size, "median", median);
        print_render_table(&render_rows, o.size, "best (minimum)", minimum);
    }
    if !bulk_rows.is_empty() {
        let fastest = |stat: fn(&[Duration]) -> Duration| {
            bulk_rows.iter().filter(|r| r.fidget).map(|r| stat(&r.times)).min().expect("Fidget rows")
        };
        let (fm, fb) = (fastest(median), fastest(minimum));
        println!("\n### Bulk evaluation, {} points of model (b), 1 thread, {} runs", o.points, o.reps);
        println!(
            "ratio = fastest Fidget row / this row, by median and by best run (> 1: faster than every Fidget row)\n"
        );
        println!("| evaluator | median ms | best ms | Mpoints/s (median) | ratio (median) | ratio (best) |");
        println!("|---|---:|---:|---:|---:|---:|");
        for r in &bulk_rows {
            let (t, tb) = (median(&r.times), minimum(&r.times));
            let ratio = |f: Duration, t: Duration| {
                if r.fidget {
                    "-".to_string()
                } else {
                    format!("{:.2}", f.as_secs_f64() / t.as_secs_f64())
                }
            };
            println!(
                "| {} | {:.2} | {:.2} | {:.1} | {} | {} |",
                r.name,
                ms(t),
                ms(tb),
                o.points as f64 / t.as_secs_f64() / 1e6,
                ratio(fm, t),
                ratio(fb, tb)
            );
        }
    }
}
