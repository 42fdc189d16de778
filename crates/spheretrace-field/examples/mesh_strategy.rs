//! Should a scene evaluate a mesh directly or bake it to a grid at load?
//! Renders depth images of meshes both ways and prints the cost of each
//! and the grid's depth error against the direct render.
//!
//! `cargo run --release -p spheretrace-field --example mesh_strategy`

mod common;

use std::time::Instant;

use glam::Vec3;
use spheretrace_field::{mesh_to_grid, no_progress, Limits, Mesh, MeshSdf};

fn main() {
    let size = 160;
    let meshes = [
        ("icosphere L5", common::icosphere(5)),
        ("icosphere L6", common::icosphere(6)),
        ("torus 256x128", common::torus(1.0, 0.35, 256, 128)),
        ("box 16x16/face", common::cube(Vec3::new(1.0, 0.6, 0.8), 16)),
    ];
    println!("{size}x{size} depth images; errors relative to the object's size (2 units)\n");
    println!("| mesh | triangles | mode | setup s | render s | total s | evals | ns/eval | median depth err | p99 | pixel hit mismatches |");
    println!("|---|---|---|---|---|---|---|---|---|---|---|");
    for (name, (v, f)) in meshes {
        let (mesh, _) = Mesh::from_indexed(&v, &f);
        let t0 = Instant::now();
        let sdf = MeshSdf::new(&mesh);
        let setup = t0.elapsed().as_secs_f64();
        let eye = Vec3::new(1.2, 1.6, 3.2);
        let t0 = Instant::now();
        let (reference, evals) = common::render(&|p| sdf.distance(p), 1.0, eye, size);
        let direct = t0.elapsed().as_secs_f64();
        println!(
            "| {name} | {} | direct | {setup:.3} | {direct:.2} | {:.2} | {evals} | {:.0} | - | - | - |",
            mesh.triangles.len(),
            setup + direct,
            direct * 2e9 / evals as f64, // two threads
        );
        for res in [32, 64, 128] {
            let t0 = Instant::now();
            let grid = mesh_to_grid(&sdf, res, 0.1, &Limits::default(), &no_progress).unwrap();
            let bake = t0.elapsed().as_secs_f64();
            let l = grid.field_lipschitz();
            let t0 = Instant::now();
            let (depth, evals) = common::render(&|p| grid.distance(p), l, eye, size);
            let render = t0.elapsed().as_secs_f64();
            let (median, p99, mismatched) = common::depth_error(&depth, &reference);
            println!(
                "| {name} | {} | grid {res}³ (L = {l:.2}) | {bake:.2} | {render:.3} | {:.2} | {evals} | {:.0} | {:.1e} | {:.1e} | {mismatched} |",
                mesh.triangles.len(),
                bake + render,
                render * 2e9 / evals as f64,
                median / 2.0,
                p99 / 2.0,
            );
        }
    }
}
