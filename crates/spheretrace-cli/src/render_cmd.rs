//! `spheretrace render`: render, then write the image and the AOVs.

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant, SystemTime};

use anyhow::{Context, Result};
use spheretrace_render::{output, render, Scene};

use crate::hiargs::{RenderJob, Watch};
use crate::progress::Progress;
use crate::report;

pub fn run(job: &RenderJob) -> Result<()> {
    match &job.watch {
        None => render_once(job, &job.scene),
        Some(w) => watch(job, w),
    }
}

/// How often `--watch` looks at the scene file and the files it reads.
const WATCH_INTERVAL: Duration = Duration::from_millis(200);

/// What `--watch` compares: a file's modification time and size, `None`
/// while it is missing.
type Stamp = Option<(SystemTime, u64)>;

fn stamp(p: &Path) -> Stamp {
    std::fs::metadata(p).ok().map(|m| (m.modified().unwrap_or(SystemTime::UNIX_EPOCH), m.len()))
}

/// Renders, then re-renders whenever the scene file, or a grid or mesh
/// file it read (with a grid's sidecar), changes its modification time or
/// size. Script and render errors are printed and the loop waits for the
/// next change; it ends only when interrupted. The files watched are those
/// of the last load that succeeded.
fn watch(job: &RenderJob, w: &Watch) -> Result<()> {
    let path = w.path.as_path();
    let mut files = w.files.clone();
    let stamps = |files: &[PathBuf]| -> Vec<Stamp> { files.iter().map(|f| stamp(f)).collect() };
    let mut seen = (stamp(path), stamps(&files));
    // An empty scene stands for a script that failed to load at start.
    if !(job.scene.shape.bounds().is_empty() && job.scene.lights.is_empty()) {
        if let Err(e) = render_once(job, &job.scene) {
            crate::print_error(&e);
        }
    }
    eprintln!("spheretrace: watching {} for changes (Ctrl-C to stop)", path.display());
    loop {
        std::thread::sleep(WATCH_INTERVAL);
        let now = (stamp(path), stamps(&files));
        if now == seen || now.0.is_none() {
            continue;
        }
        // Let an editor finish writing before reading the files.
        std::thread::sleep(Duration::from_millis(50));
        // Stamps taken before the render, so that an edit made while it
        // runs starts the next one.
        let script = stamp(path);
        let loaded = crate::scene_arg::load_scene_file_detailed(path, &w.sets);
        if let Ok(l) = &loaded {
            files.clone_from(&l.files);
        }
        seen = (script, stamps(&files));
        if let Err(e) = loaded.and_then(|l| render_once(job, &l.scene)) {
            crate::print_error(&e);
        }
    }
}

fn render_once(job: &RenderJob, scene: &Scene) -> Result<()> {
    let mut scene = scene.clone();
    if let Some(m) = job.march {
        scene.settings.march = m;
    }
    if let Some(e) = job.engine {
        scene.settings.engine = e;
    }
    if let Some(p) = job.pruning {
        scene.settings.pruning = p;
    }
    let scene = &scene;
    let progress = Progress::new(job.quiet);
    let start = Instant::now();
    let (frame, stats) = render(scene, &job.options, &|done, total| progress.update(done, total))
        .with_context(|| format!("rendering scene '{}' failed", job.scene_name))?;
    let elapsed = start.elapsed();
    progress.finish();

    // Files are written only now, after the render has completed, all or
    // nothing: each to its temporary, then all renamed into place. A failed
    // or interrupted run leaves every old file as it was.
    let mut staged = vec![output::stage_beauty(&job.output, &frame)?];
    for a in &job.aovs {
        staged.push(output::stage_aov(&a.path, &frame, a.aov)?);
    }
    output::commit(staged)?;

    if !job.quiet {
        let o = &job.options;
        let aovs = match job.aovs.len() {
            0 => String::new(),
            1 => " (+1 AOV)".to_string(),
            n => format!(" (+{n} AOVs)"),
        };
        eprintln!(
            "spheretrace: rendered '{}' at {}x{}, {}x{} spp in {}: {}rays/s, {} steps per primary ray -> {}{aovs}",
            job.scene_name,
            o.width,
            o.height,
            o.spp,
            o.spp,
            report::duration(elapsed),
            report::rate(stats.primary_rays, elapsed),
            report::mean(stats.primary_steps, stats.primary_rays),
            job.output.display(),
        );
    }
    Ok(())
}
