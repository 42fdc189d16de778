use spheretrace_core::glam::Vec3;
use spheretrace_render::*;
fn main() {
    let mut scene = builtin("many").unwrap();
    scene.camera = Camera {
        eye: Vec3::new(0.0, 0.0, 4.45),
        target: Vec3::ZERO,
        up: Vec3::Y,
        projection: Projection::Orthographic { height: 2.415 },
    };
    let opts = RenderOptions {
        width: std::env::var("SZ").map(|v| v.parse().unwrap()).unwrap_or(1024),
        height: std::env::var("SZ").map(|v| v.parse().unwrap()).unwrap_or(1024),
        threads: Some(1),
        ..Default::default()
    };
    let t = std::time::Instant::now();
    let (f, st) = render_geometry(&scene, &opts, &|_, _| {}).unwrap();
    println!("{:?} {:?}", t.elapsed(), st);
    let mut hist = vec![0u64; 300];
    let mut hist_hit = vec![0u64; 300];
    for (s, d) in f.steps.iter().zip(&f.depth) {
        hist[*s as usize] += 1;
        if d.is_finite() {
            hist_hit[*s as usize] += 1;
        }
    }
    let total: u64 = f.steps.iter().map(|&s| s as u64).sum();
    println!("total steps {total}");
    for (i, (h, hh)) in hist.iter().zip(&hist_hit).enumerate() {
        if *h > 0 {
            print!("{i}:{h}/{hh} ");
        }
    }
    println!();
}
