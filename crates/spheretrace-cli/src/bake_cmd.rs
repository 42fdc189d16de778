//! `spheretrace bake` and `spheretrace import`: scenes and meshes into
//! sampled grids.

use std::time::Instant;

use anyhow::{Context, Result};
use spheretrace_core::Grid;

use crate::hiargs::{BakeJob, ImportJob};
use crate::progress::Progress;
use crate::report;

pub fn bake(job: &BakeJob) -> Result<()> {
    let progress = Progress::new(job.quiet);
    let start = Instant::now();
    let grid = spheretrace_field::bake(&job.scene.shape, &job.options, &|done: usize, total: usize| {
        progress.update(done as u64, total as u64)
    })
    .with_context(|| format!("cannot bake scene '{}'", job.scene_name))?;
    progress.finish();
    spheretrace_field::save_grid(&job.output, &grid, Some(&job.scene_name))?;
    summary(job.quiet, &grid, start, &job.output);
    Ok(())
}

pub fn import(job: &ImportJob) -> Result<()> {
    let (mesh, report) = spheretrace_field::load_mesh(&job.mesh)?;
    // Dropped triangles and a winding turned round are shown even with
    // --quiet: they change the grid.
    if !job.quiet || !report.is_clean() || report.winding != spheretrace_field::Winding::Outward {
        eprintln!("spheretrace: {}: {report}", job.mesh.display());
    }
    let sdf = spheretrace_field::MeshSdf::new(&mesh);
    let progress = Progress::new(job.quiet);
    let start = Instant::now();
    let grid =
        spheretrace_field::mesh_to_grid(&sdf, job.resolution, job.padding, &job.limits, &|d: usize, t: usize| {
            progress.update(d as u64, t as u64)
        })
        .with_context(|| format!("cannot turn {} into a grid", job.mesh.display()))?;
    progress.finish();
    let source = job.mesh.display().to_string();
    spheretrace_field::save_grid(&job.output, &grid, Some(&source))?;
    summary(job.quiet, &grid, start, &job.output);
    Ok(())
}

fn summary(quiet: bool, grid: &Grid, start: Instant, output: &std::path::Path) {
    if quiet {
        return;
    }
    let [nx, ny, nz] = grid.dims();
    let b = grid.bounds();
    eprintln!(
        "spheretrace: baked {nx}x{ny}x{nz} samples over [{}, {}, {}]..[{}, {}, {}] in {} (Lipschitz {:.3}) -> {}",
        b.min.x,
        b.min.y,
        b.min.z,
        b.max.x,
        b.max.y,
        b.max.z,
        report::duration(start.elapsed()),
        grid.lipschitz(),
        output.display()
    );
}
