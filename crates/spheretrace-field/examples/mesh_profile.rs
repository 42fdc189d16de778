//! Cost of the two mesh queries (nearest triangle, winding number) apart.
//! `cargo run --release -p spheretrace-field --example mesh_profile`

mod common;

use std::time::Instant;

use glam::Vec3;
use spheretrace_field::{Mesh, MeshSdf};

fn main() {
    for level in [3, 5, 6] {
        let (v, f) = common::icosphere(level);
        let (mesh, _) = Mesh::from_indexed(&v, &f);
        let sdf = MeshSdf::new(&mesh);
        // Points near the surface (where a marcher spends its time) and far.
        let near: Vec<Vec3> = (0..20000)
            .map(|i| {
                let t = i as f32 / 20000.0;
                let (z, phi) = (1.0 - 2.0 * t, i as f32 * 2.399_963);
                let r = (1.0 - z * z).sqrt();
                Vec3::new(r * phi.cos(), z, r * phi.sin()) * (1.0 + 0.05 * ((i % 7) as f32 - 3.0) / 3.0)
            })
            .collect();
        let far: Vec<Vec3> = near.iter().map(|p| *p * 2.5).collect();
        for (label, pts) in [("near", &near), ("far", &far)] {
            let t0 = Instant::now();
            let mut s = 0.0;
            for p in pts.iter() {
                s += sdf.unsigned_distance(*p);
            }
            let du = t0.elapsed().as_secs_f64() * 1e9 / pts.len() as f64;
            let t0 = Instant::now();
            for p in pts.iter() {
                s += sdf.winding_number(*p);
            }
            let dw = t0.elapsed().as_secs_f64() * 1e9 / pts.len() as f64;
            println!("{} tris, {label}: nearest {du:.0} ns, winding {dw:.0} ns ({s:.1})", mesh.triangles.len());
        }
    }
}
