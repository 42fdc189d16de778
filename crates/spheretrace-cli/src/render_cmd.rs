//! `spheretrace render`: render, then write the image and the AOVs.

use std::time::Instant;

use anyhow::{Context, Result};
use spheretrace_render::{output, render};

use crate::hiargs::RenderJob;
use crate::progress::Progress;
use crate::report;

pub fn run(job: &RenderJob) -> Result<()> {
    let progress = Progress::new(job.quiet);
    let start = Instant::now();
    let (frame, stats) = render(&job.scene, &job.options, &|done, total| progress.update(done, total))
        .with_context(|| format!("rendering scene '{}' failed", job.scene_name))?;
    let elapsed = start.elapsed();
    progress.finish();

    // Files are written only now, after the render has completed, and each
    // one atomically: an interrupted run leaves no partial file.
    output::write_beauty(&job.output, &frame)?;
    for a in &job.aovs {
        output::write_aov(&a.path, &frame, a.aov)?;
    }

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
