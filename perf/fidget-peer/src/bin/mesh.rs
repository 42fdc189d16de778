//! Side-by-side benchmark of `spheretrace_mesh::mesh` against Fidget 0.5.1's
//! mesher (`fidget::mesh`: its octree and manifold dual contouring, JIT
//! backend) on the same models and the same finest grid, on 1 and 2
//! threads, with triangle counts, accuracy and topology beside the times.
//!
//! Run with `bash perf/fidget-peer/mesh.sh [options]`; `--help` lists them.

use std::time::{Duration, Instant};

use fidget::context::{Context, Node};
use fidget::jit::JitShape;
use fidget::mesh::{Octree, Settings};
use fidget::render::{CancelToken, ThreadPool};
use fidget::shape::BoundShape;
use nalgebra::{Matrix4, Vector3};
use spheretrace_core::glam::Vec3;
use spheretrace_core::{cuboid, sphere, union, Aabb, Shape};
use spheretrace_mesh::{mesh, MeshOptions, Mode, Topology, TriangleMesh};

const HELP: &str = "fidget-peer mesh: spheretrace vs Fidget mesher benchmark

options:
  --reps N          timed repetitions per case, after one warm-up (default 3)
  --depth LIST      octree depths; our resolution is 2^depth (default 7)
  --threads LIST    thread counts, comma separated (default 1,2)
  --models LIST     spheres,blends,twist,shell,thin (default all)";

fn die(msg: &str) -> ! {
    eprintln!("fidget-peer mesh: {msg}\n\n{HELP}");
    std::process::exit(2)
}

fn parse_list<T: std::str::FromStr>(s: &str, what: &str) -> Vec<T> {
    s.split(',').map(|v| v.trim().parse().unwrap_or_else(|_| die(&format!("bad {what}: {v:?}")))).collect()
}

struct Options {
    reps: usize,
    depths: Vec<u8>,
    threads: Vec<usize>,
    models: Vec<String>,
}

fn parse_options() -> Options {
    let mut o = Options {
        reps: 3,
        depths: vec![7],
        threads: vec![1, 2],
        models: ["spheres", "blends", "twist", "shell", "thin"].map(String::from).to_vec(),
    };
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        let mut value = || args.next().unwrap_or_else(|| die(&format!("{a} needs a value")));
        match a.as_str() {
            "--reps" => o.reps = parse_list(&value(), "--reps")[0],
            "--depth" => o.depths = parse_list(&value(), "--depth"),
            "--threads" => o.threads = parse_list(&value(), "--threads"),
            "--models" => o.models = parse_list(&value(), "--models"),
            "-h" | "--help" => {
                println!("{HELP}");
                std::process::exit(0)
            }
            _ => die(&format!("unknown argument {a:?}")),
        }
    }
    if o.reps == 0 || o.threads.contains(&0) || o.depths.iter().any(|&d| !(3..=11).contains(&d)) {
        die("reps and threads must be positive, depths in 3..=11");
    }
    o
}

// ---------------------------------------------------------------------------
// Models: one expression, built on both sides

enum Expr {
    Sphere {
        c: [f32; 3],
        r: f32,
    },
    Cuboid {
        c: [f32; 3],
        h: [f32; 3],
    },
    Union(Vec<Expr>),
    /// Polynomial smooth union (`spheretrace_core::ops::smin`).
    Smooth(Box<Expr>, Box<Expr>, f32),
    /// Twist about y by `k` radians per unit of y.
    Twist(Box<Expr>, f32),
    /// `|D| - t`.
    Onion(Box<Expr>, f32),
}

impl Expr {
    fn ours(&self) -> Shape {
        match self {
            Expr::Sphere { c, r } => sphere(*r).translate(c[0], c[1], c[2]),
            Expr::Cuboid { c, h } => cuboid(Vec3::from(*h)).translate(c[0], c[1], c[2]),
            Expr::Union(v) => union(v.iter().map(Expr::ours)),
            Expr::Smooth(a, b, k) => a.ours().smooth_union(&b.ours(), *k),
            Expr::Twist(a, k) => a.ours().twist(*k),
            Expr::Onion(a, t) => a.ours().onion(*t),
        }
    }

    fn fidget(&self, ctx: &mut Context, p: [Node; 3]) -> Node {
        let shifted = |ctx: &mut Context, c: &[f32; 3]| -> [Node; 3] {
            std::array::from_fn(|i| if c[i] == 0.0 { p[i] } else { ctx.sub(p[i], c[i]).unwrap() })
        };
        match self {
            Expr::Sphere { c, r } => {
                let [dx, dy, dz] = shifted(ctx, c);
                let (x2, y2, z2) = (ctx.square(dx).unwrap(), ctx.square(dy).unwrap(), ctx.square(dz).unwrap());
                let s = ctx.add(x2, y2).unwrap();
                let s = ctx.add(s, z2).unwrap();
                let len = ctx.sqrt(s).unwrap();
                ctx.sub(len, *r).unwrap()
            }
            Expr::Cuboid { c, h } => {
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
            Expr::Union(v) => {
                let mut level: Vec<Node> = v.iter().map(|e| e.fidget(ctx, p)).collect();
                while level.len() > 1 {
                    level = level
                        .chunks(2)
                        .map(|c| if c.len() == 2 { ctx.min(c[0], c[1]).unwrap() } else { c[0] })
                        .collect();
                }
                level[0]
            }
            Expr::Smooth(a, b, k) => {
                // h = clamp(0.5 + 0.5 (b - a) / k, 0, 1); b + (a - b) h - k h (1 - h)
                let (a, b) = (a.fidget(ctx, p), b.fidget(ctx, p));
                let ba = ctx.sub(b, a).unwrap();
                let t = ctx.mul(ba, 0.5 / k).unwrap();
                let t = ctx.add(t, 0.5).unwrap();
                let t = ctx.max(t, 0.0).unwrap();
                let h = ctx.min(t, 1.0).unwrap();
                let ab = ctx.sub(a, b).unwrap();
                let mix = ctx.mul(ab, h).unwrap();
                let mix = ctx.add(b, mix).unwrap();
                let one_minus = ctx.sub(1.0, h).unwrap();
                let hh = ctx.mul(h, one_minus).unwrap();
                let hh = ctx.mul(hh, *k).unwrap();
                ctx.sub(mix, hh).unwrap()
            }
            Expr::Twist(a, k) => {
                // (c x - s z, y, s x + c z) with (s, c) = sin/cos(k y); the
                // same field as ours inside the cylinder around the child,
                // which holds the whole surface.
                let ky = ctx.mul(p[1], *k).unwrap();
                let (s, c) = (ctx.sin(ky).unwrap(), ctx.cos(ky).unwrap());
                let (cx, sz) = (ctx.mul(c, p[0]).unwrap(), ctx.mul(s, p[2]).unwrap());
                let (sx, cz) = (ctx.mul(s, p[0]).unwrap(), ctx.mul(c, p[2]).unwrap());
                let x = ctx.sub(cx, sz).unwrap();
                let z = ctx.add(sx, cz).unwrap();
                a.fidget(ctx, [x, p[1], z])
            }
            Expr::Onion(a, t) => {
                let d = a.fidget(ctx, p);
                let d = ctx.abs(d).unwrap();
                ctx.sub(d, *t).unwrap()
            }
        }
    }
}

struct Model {
    name: &'static str,
    label: &'static str,
    expr: Expr,
    /// Centre and half size of the cube both meshers cover.
    center: [f32; 3],
    half: f32,
}

fn sph(c: [f32; 3], r: f32) -> Expr {
    Expr::Sphere { c, r }
}

fn smooth(a: Expr, b: Expr, k: f32) -> Expr {
    Expr::Smooth(Box::new(a), Box::new(b), k)
}

/// The models; sizes below a cell are fractions of a cell at depth 7.
fn model(name: &str) -> Model {
    let cell7 = 2.0 / 128.0;
    match name {
        "spheres" => Model {
            name: "spheres",
            label: "sphere + box (sharp edges)",
            expr: Expr::Union(vec![sph([0.0; 3], 1.0), Expr::Cuboid { c: [2.2, 0.0, 0.0], h: [0.7; 3] }]),
            center: [0.95, 0.0, 0.0],
            half: 1.95 * 1.02,
        },
        "blends" => {
            // Eight spheres at the corners of a cube, blended in pairs, the
            // pairs blended, and the two halves blended: smooth blends of
            // smooth blends, three deep.
            let s = |i: usize| {
                let c = [0, 1, 2].map(|a| if i >> a & 1 == 1 { 0.45 } else { -0.45 });
                sph(c, 0.3 + 0.03 * i as f32)
            };
            let pair = |i: usize| smooth(s(i), s(i + 1), 0.35);
            let quad = |i: usize| smooth(pair(i), pair(i + 2), 0.3);
            Model {
                name: "blends",
                label: "smooth blends of smooth blends",
                expr: smooth(quad(0), quad(4), 0.25),
                center: [0.0; 3],
                half: 1.0,
            }
        }
        "twist" => Model {
            name: "twist",
            label: "box twisted by 4 rad/unit",
            expr: Expr::Twist(Box::new(Expr::Cuboid { c: [0.0; 3], h: [0.35, 0.9, 0.2] }), 4.0),
            center: [0.0; 3],
            half: 1.0,
        },
        "shell" => Model {
            name: "shell",
            label: "sphere shell 0.6 cell thick",
            expr: Expr::Onion(Box::new(sph([0.0; 3], 0.8)), 0.3 * cell7),
            center: [0.0; 3],
            half: 1.0,
        },
        "thin" => Model {
            name: "thin",
            label: "plate 0.5 cell + rods 0.7 cell",
            expr: Expr::Union(vec![
                sph([0.0, 0.3, 0.0], 0.45),
                Expr::Cuboid { c: [0.0, -0.1, 0.0], h: [0.8, 0.25 * cell7, 0.8] },
                Expr::Cuboid { c: [0.5, 0.4, 0.0], h: [0.35 * cell7, 0.5, 0.35 * cell7] },
                Expr::Cuboid { c: [-0.5, 0.4, 0.3], h: [0.35 * cell7, 0.35 * cell7, 0.4] },
            ]),
            center: [0.0; 3],
            half: 1.0,
        },
        _ => die(&format!("unknown model {name:?}")),
    }
}

fn fidget_shape(m: &Model) -> JitShape {
    let mut ctx = Context::new();
    let axes = ctx.axes();
    let root = m.expr.fidget(&mut ctx, axes);
    JitShape::new(&ctx, root).expect("a valid Fidget shape")
}

// ---------------------------------------------------------------------------
// Quality, measured the same way for both meshes

struct Quality {
    vertices: usize,
    triangles: usize,
    topo: Topology,
    /// Triangles whose normal points against the field's gradient at
    /// their centroid (our reference evaluator).
    flipped: usize,
    /// max and mean |D(v)| over the vertices, in cells.
    max_err: f64,
    mean_err: f64,
}

fn quality(shape: &Shape, m: &TriangleMesh, h: f32) -> Quality {
    use rayon::prelude::*;
    let errs: Vec<f64> = m.positions.par_iter().map(|&p| (shape.distance(p) / h).abs() as f64).collect();
    let max_err = errs.iter().copied().fold(0.0, f64::max);
    let mean_err = errs.iter().sum::<f64>() / errs.len().max(1) as f64;
    let flipped = m
        .triangles
        .par_iter()
        .filter(|t| {
            let [a, b, c] = t.map(|i| m.positions[i as usize]);
            let n = (b - a).cross(c - a);
            let g = shape.gradient((a + b + c) / 3.0, 1e-3 * h);
            n.dot(g) < 0.0
        })
        .count();
    Quality {
        vertices: m.positions.len(),
        triangles: m.triangles.len(),
        topo: Topology::of(m),
        flipped,
        max_err,
        mean_err,
    }
}

fn from_fidget(f: &fidget::mesh::Mesh) -> TriangleMesh {
    TriangleMesh {
        positions: f.vertices.iter().map(|v| Vec3::new(v.x, v.y, v.z)).collect(),
        normals: Vec::new(),
        colors: None,
        triangles: f.triangles.iter().map(|t| [t.x as u32, t.y as u32, t.z as u32]).collect(),
    }
}

// ---------------------------------------------------------------------------
// Timing

fn median(v: &[Duration]) -> Duration {
    let mut s = v.to_vec();
    s.sort();
    s[s.len() / 2]
}

fn ms(d: Duration) -> f64 {
    d.as_secs_f64() * 1e3
}

fn fidget_mesh(
    shape: &BoundShape<'_, fidget::jit::JitFunction, f32>,
    m: &Model,
    depth: u8,
    pool: Option<&ThreadPool>,
) -> fidget::mesh::Mesh {
    let [cx, cy, cz] = m.center;
    let settings = Settings {
        depth,
        world_to_model: Matrix4::new_translation(&Vector3::new(cx, cy, cz)) * Matrix4::new_scaling(m.half),
        threads: pool,
        cancel: CancelToken::new(),
    };
    Octree::build(shape, &settings).expect("not cancelled").walk_dual()
}

fn main() {
    let o = parse_options();
    println!("fidget-peer mesh: spheretrace-mesh vs Fidget 0.5.1 (fidget::mesh, JIT)");
    println!("load average at start: {}", std::fs::read_to_string("/proc/loadavg").unwrap_or_default().trim());
    let pools: Vec<(usize, Option<ThreadPool>, rayon::ThreadPool)> = o
        .threads
        .iter()
        .map(|&n| {
            let fidget =
                (n > 1).then(|| ThreadPool::Custom(rayon::ThreadPoolBuilder::new().num_threads(n).build().unwrap()));
            (n, fidget, rayon::ThreadPoolBuilder::new().num_threads(n).build().unwrap())
        })
        .collect();
    let mut rows = Vec::new();
    for name in &o.models {
        let m = model(name);
        let ours = m.expr.ours();
        let fid: BoundShape<'_, _, f32> = fidget_shape(&m).try_into().expect("no extra variables");
        let c = Vec3::from(m.center);
        let bounds = Aabb::new(c - m.half, c + m.half);
        for &depth in &o.depths {
            let resolution = 1usize << depth;
            let h = 2.0 * m.half / resolution as f32;
            let options = MeshOptions::new(bounds, resolution, Mode::Sharp);
            for (threads, fpool, pool) in &pools {
                // One untimed round of each, then the timed rounds interleaved.
                let f_mesh = fidget_mesh(&fid, &m, depth, fpool.as_ref());
                let o_out = pool.install(|| mesh(&ours, &options, &|_, _| {}).expect("mesh"));
                let p = o_out.stats.phases;
                eprintln!(
                    "  ours, {}: search {:.1} ms, vertices {:.1} ms, faces {:.1} ms, normals and colours {:.1} ms",
                    m.name,
                    ms(p.search),
                    ms(p.vertices),
                    ms(p.faces),
                    ms(o_out.stats.elapsed - p.search - p.vertices - p.faces)
                );
                let o_mesh = o_out.mesh;
                let (mut tf, mut to) = (Vec::new(), Vec::new());
                for _ in 0..o.reps {
                    let t = Instant::now();
                    std::hint::black_box(fidget_mesh(&fid, &m, depth, fpool.as_ref()));
                    tf.push(t.elapsed());
                    let t = Instant::now();
                    std::hint::black_box(pool.install(|| mesh(&ours, &options, &|_, _| {}).expect("mesh")));
                    to.push(t.elapsed());
                }
                let (qf, qo) = if *threads == o.threads[0] {
                    (Some(quality(&ours, &from_fidget(&f_mesh), h)), Some(quality(&ours, &o_mesh, h)))
                } else {
                    (None, None)
                };
                rows.push((m.name, m.label, depth, *threads, median(&tf), median(&to), qf, qo));
                eprintln!(
                    "  {} depth {depth} threads {threads}: fidget {:.1} ms, ours {:.1} ms",
                    m.name,
                    ms(median(&tf)),
                    ms(median(&to))
                );
            }
        }
    }
    println!("\nTimes: median of {} runs after one warm-up (ms); ratio = Fidget / ours (> 1: ours faster)\n", o.reps);
    println!("| model | depth | threads | Fidget ms | ours ms | ratio |");
    println!("|---|---|---|---|---|---|");
    for (name, _, depth, threads, tf, to, _, _) in &rows {
        println!(
            "| {name} | {depth} | {threads} | {:.1} | {:.1} | {:.2} |",
            ms(*tf),
            ms(*to),
            tf.as_secs_f64() / to.as_secs_f64()
        );
    }
    println!("\nMeshes (|D(v)| by spheretrace's reference evaluator, in cells; flipped: normal against the gradient at the centroid)\n");
    println!("| model | depth | mesher | vertices | triangles | max |D| | mean |D| | boundary edges | non-manifold edges | misoriented edges | degenerate | flipped |");
    println!("|---|---|---|---|---|---|---|---|---|---|---|---|");
    for (name, label, depth, _, _, _, qf, qo) in &rows {
        for (who, q) in [("Fidget", qf), ("ours", qo)] {
            if let Some(q) = q {
                println!(
                    "| {name} ({label}) | {depth} | {who} | {} | {} | {:.3} | {:.4} | {} | {} | {} | {} | {} |",
                    q.vertices,
                    q.triangles,
                    q.max_err,
                    q.mean_err,
                    q.topo.boundary_edges,
                    q.topo.nonmanifold_edges,
                    q.topo.misoriented_edges,
                    q.topo.degenerate_triangles,
                    q.flipped
                );
            }
        }
    }
}
