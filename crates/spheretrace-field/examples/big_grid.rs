//! Bake, save, load and render a large grid (default 512³, 512 MiB), with
//! the time of each stage. Run under `/usr/bin/time -v` for peak memory:
//!
//! `cargo run --release -p spheretrace-field --example big_grid -- 512 /tmp/big.npy`

mod common;

use std::time::Instant;

use glam::Vec3;
use spheretrace_core::{sphere, torus, Shape};
use spheretrace_field::{bake, load_grid, no_progress, save_grid, BakeOptions};

fn main() {
    let mut args = std::env::args().skip(1);
    let res: usize = args.next().map(|s| s.parse().expect("resolution")).unwrap_or(512);
    let path = std::path::PathBuf::from(args.next().unwrap_or_else(|| "/tmp/spheretrace-big.npy".into()));
    let shape = torus(1.0, 0.3).smooth_union(&sphere(0.6).translate(0.0, 0.5, 0.0), 0.2);

    let t0 = Instant::now();
    // Cubic bounds, so the grid is res³.
    let bounds = Some(spheretrace_core::Aabb::symmetric(Vec3::splat(1.6)));
    let grid = bake(&shape, &BakeOptions { bounds, ..BakeOptions::new(res) }, &no_progress).unwrap();
    println!("bake {:?} in {:.2} s (L = {:.3})", grid.dims(), t0.elapsed().as_secs_f64(), grid.lipschitz());
    let t0 = Instant::now();
    // Saving also computes the sample-based Lipschitz figure for the sidecar.
    save_grid(&path, &grid, Some("big_grid example")).unwrap();
    let bytes = std::fs::metadata(&path).unwrap().len();
    println!("save {} MiB in {:.2} s", bytes >> 20, t0.elapsed().as_secs_f64());
    drop(grid);

    let t0 = Instant::now();
    let grid = load_grid(&path, None).unwrap();
    println!("load in {:.2} s (samples read and Lipschitz recomputed)", t0.elapsed().as_secs_f64());
    let g = Shape::grid(grid);
    let l = g.lipschitz();
    let t0 = Instant::now();
    let (depth, evals) = common::render(&|p| g.distance(p), l, Vec3::new(1.5, 2.0, 3.5), 256);
    let hits = depth.iter().filter(|d| d.is_finite()).count();
    println!("render 256x256 in {:.2} s ({evals} evaluations, {hits} pixels hit)", t0.elapsed().as_secs_f64());
    let t0 = Instant::now();
    let (exact, _) = common::render(&|p| shape.distance(p), shape.lipschitz(), Vec3::new(1.5, 2.0, 3.5), 256);
    let (median, p99, mismatched) = common::depth_error(&depth, &exact);
    println!(
        "analytic render in {:.2} s; depth error median {median:.1e}, p99 {p99:.1e}, {mismatched} pixels differ in hit/miss",
        t0.elapsed().as_secs_f64()
    );
    let _ = std::fs::remove_file(&path);
    let _ = std::fs::remove_file(spheretrace_field::sidecar_path(&path));
}
