//! Renders a built-in scene to an sRGB PNG and prints timing and stats.
//!
//! `cargo run --release -p spheretrace-render --example preview -- [scene]
//! [width] [height] [spp] [out.png] [adaptive]`
//!
//! (The CLI is the real front end; this is for looking at the renderer
//! alone.)

use std::time::Instant;

use spheretrace_render::{builtin, builtin_names, render, RenderOptions};

fn srgb(c: f32) -> u8 {
    let c = c.clamp(0.0, 1.0);
    let s = if c <= 0.003_130_8 { 12.92 * c } else { 1.055 * c.powf(1.0 / 2.4) - 0.055 };
    (s * 255.0 + 0.5) as u8
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let name = args.first().map(String::as_str).unwrap_or("default");
    let num = |i: usize, d: u32| args.get(i).and_then(|s| s.parse().ok()).unwrap_or(d);
    let (width, height, spp) = (num(1, 1280), num(2, 720), num(3, 1));
    let out = args.get(4).cloned().unwrap_or_else(|| format!("{name}.png"));
    let adaptive = args.get(5).is_some_and(|s| s == "adaptive");
    let Some(scene) = builtin(name) else {
        eprintln!("unknown scene {name}; known: {:?}", builtin_names());
        std::process::exit(2);
    };
    let opts = RenderOptions { width, height, spp, adaptive, ..RenderOptions::default() };
    let start = Instant::now();
    let (frame, stats) = match render(&scene, &opts, &|_, _| {}) {
        Ok(r) => r,
        Err(e) => {
            eprintln!("error: {e}");
            std::process::exit(1);
        }
    };
    let secs = start.elapsed().as_secs_f64();
    println!(
        "{name} {width}x{height} spp {spp}: {secs:.3} s, {:.0} primary rays/s, {:.2} steps/ray, {:.1} evaluations/pixel, {} supersampled",
        stats.primary_rays as f64 / secs,
        stats.mean_steps(),
        stats.evaluations as f64 / (width as f64 * height as f64),
        stats.supersampled_pixels,
    );
    let bytes: Vec<u8> = frame.color.iter().flat_map(|c| [srgb(c.x), srgb(c.y), srgb(c.z)]).collect();
    let file = std::io::BufWriter::new(std::fs::File::create(&out).expect("create output"));
    let mut enc = png::Encoder::new(file, width, height);
    enc.set_color(png::ColorType::Rgb);
    enc.set_depth(png::BitDepth::Eight);
    enc.write_header().and_then(|mut w| w.write_image_data(&bytes)).expect("write png");
}
