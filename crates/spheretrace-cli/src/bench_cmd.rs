//! `spheretrace bench`: repeated renders, median time and throughput.

use std::io::Write;
use std::time::{Duration, Instant};

use anyhow::{Context, Result};
use spheretrace_render::{render, RenderStats};

use crate::hiargs::BenchJob;
use crate::report;

pub fn run(job: &BenchJob, out: &mut dyn Write) -> Result<()> {
    let o = &job.options;
    let threads = match o.threads {
        Some(n) => n.to_string(),
        None => format!("all ({})", std::thread::available_parallelism().map_or(1, |n| n.get())),
    };
    writeln!(
        out,
        "bench: scene '{}', {}x{}, {}x{} spp{}, threads: {threads}, {} runs",
        job.scene_name,
        o.width,
        o.height,
        o.spp,
        o.spp,
        if o.adaptive { " (adaptive)" } else { "" },
        job.repeat
    )?;
    let mut runs: Vec<(Duration, RenderStats)> = Vec::with_capacity(job.repeat as usize);
    for k in 1..=job.repeat {
        let start = Instant::now();
        let (_, stats) = render(&job.scene, o, &|_, _| {})
            .with_context(|| format!("rendering scene '{}' failed", job.scene_name))?;
        let elapsed = start.elapsed();
        writeln!(out, "  run {k}/{}: {}", job.repeat, report::duration(elapsed))?;
        runs.push((elapsed, stats));
    }
    runs.sort_by_key(|(d, _)| *d);
    // The upper median for an even count: a real run, not an average.
    let (median, stats) = runs[runs.len() / 2];
    writeln!(
        out,
        "median {} | {}rays/s (primary) | {} steps per ray | {}evaluations/s",
        report::duration(median),
        report::rate(stats.primary_rays, median),
        report::mean(stats.primary_steps, stats.primary_rays),
        report::rate(stats.evaluations, median),
    )?;
    Ok(())
}
