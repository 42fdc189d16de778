//! Timing of the default scene at 1920×1080, 1 spp. Ignored by default:
//! `cargo test --release -p spheretrace-render --test bench -- --ignored
//! --nocapture` (or the `preview` example, which also writes the image).

use std::time::Instant;

use spheretrace_render::{builtin, render, Engine, RenderOptions};

#[test]
#[ignore]
fn default_scene_1080p() {
    for engine in Engine::ALL {
        let mut scene = builtin("default").unwrap();
        scene.settings.engine = engine;
        let opts = RenderOptions { width: 1920, height: 1080, ..RenderOptions::default() };
        let start = Instant::now();
        let (_, stats) = render(&scene, &opts, &|_, _| {}).unwrap();
        let secs = start.elapsed().as_secs_f64();
        println!(
            "default 1920x1080 1 spp, {} engine: {secs:.2} s on {} threads, {:.0} primary rays/s, {:.2} steps/ray, \
             {:.1} evaluations/pixel",
            engine.name(),
            rayon::current_num_threads(),
            stats.primary_rays as f64 / secs,
            stats.mean_steps(),
            stats.evaluations as f64 / stats.primary_rays as f64
        );
    }
}
