//! `spheretrace mesh`: a scene's surface as a triangle mesh file
//! (spheretrace-mesh), binary STL, OBJ, binary PLY or glTF binary.
//!
//! The arguments are declared and validated here, like those of `diagram`:
//! the numbers, the mode and the output's format and directory are checked
//! before the scene is loaded, and the bounds after (their default is the
//! scene's bounding box).

use std::path::PathBuf;
use std::time::Instant;

use anyhow::{bail, Context, Result};
use clap::Args;
use spheretrace_core::Aabb;
use spheretrace_mesh::{Format, MeshOptions, Mode, Topology, DEFAULT_RESOLUTION, MAX_RESOLUTION};
use spheretrace_render::output::{self, EncodeError};
use spheretrace_render::Scene;

use crate::hiargs::{parse_bounds, MAX_THREADS};
use crate::lowargs::ParamArgs;
use crate::progress::Progress;
use crate::report;
use crate::scene_arg::load_scene;

#[derive(Debug, Args)]
pub struct MeshArgs {
    /// The scene: a scene script (FILE.rhai) or a built-in scene name.
    #[arg(value_name = "SCENE")]
    pub scene: String,

    /// The mesh file: FILE.stl (binary), FILE.obj, FILE.ply (binary) or FILE.glb (glTF binary).
    #[arg(short = 'o', long = "output", value_name = "FILE")]
    pub output: PathBuf,

    /// Cells along the longest side of the bounds (1..=4096) [default: 128].
    #[arg(long, value_name = "N", conflicts_with = "cell_size")]
    pub resolution: Option<usize>,

    /// The cell size in world units, instead of --resolution.
    #[arg(long, value_name = "H")]
    pub cell_size: Option<f32>,

    /// The box to mesh, XMIN,YMIN,ZMIN:XMAX,YMAX,ZMAX [default: the scene's bounding box, padded by 10%]; a solid that leaves it is closed at its faces.
    #[arg(long, value_name = "MIN:MAX", allow_hyphen_values = true)]
    pub bounds: Option<String>,

    /// sharp: dual contouring, edges and corners stay sharp; smooth: surface nets, for fields whose normals are unreliable (strong twists, heavy blends).
    #[arg(long, value_name = "MODE", default_value = "sharp", value_parser = ["sharp", "smooth"])]
    pub mode: String,

    /// Worker threads (1..=1024) [default: all cores]. The mesh does not depend on it.
    #[arg(long, value_name = "N")]
    pub threads: Option<usize>,

    /// Print no progress bar and no summary.
    #[arg(short, long)]
    pub quiet: bool,

    /// Also print the time of each stage: search (octree and samples), vertices, faces, normals and colours.
    #[arg(long)]
    pub timings: bool,

    #[command(flatten)]
    pub params: ParamArgs,
}

/// `spheretrace mesh`, validated.
pub struct MeshJob {
    pub scene_name: String,
    pub scene: Scene,
    pub output: PathBuf,
    pub format: Format,
    pub options: MeshOptions,
    pub quiet: bool,
    pub timings: bool,
}

impl MeshJob {
    pub fn from_args(args: MeshArgs) -> Result<MeshJob> {
        let mode = if args.mode == "smooth" { Mode::Smooth } else { Mode::Sharp };
        if let Some(n) = args.resolution.filter(|n| !(1..=MAX_RESOLUTION).contains(n)) {
            bail!("invalid --resolution {n}: must be in 1..={MAX_RESOLUTION}");
        }
        if let Some(h) = args.cell_size.filter(|h| !(h.is_finite() && *h > 0.0)) {
            bail!("invalid --cell-size {h}: must be a positive number");
        }
        if let Some(n) = args.threads.filter(|n| !(1..=MAX_THREADS).contains(n)) {
            bail!("invalid --threads {n}: must be in 1..={MAX_THREADS}");
        }
        let Some(format) = Format::from_path(&args.output) else {
            let names = Format::ALL.map(|f| format!(".{}", f.extension())).join(", ");
            bail!("invalid --output {}: unknown mesh format (use {names})", args.output.display());
        };
        // MIN:MAX, or the six numbers of `bake --bounds`.
        let bounds = args.bounds.as_deref().map(parse_mesh_bounds).transpose()?;
        output::check_writable(&args.output)?;
        let scene = load_scene(&args.scene, &args.params.set)?;
        let bounds = match bounds {
            Some(b) => b,
            None => default_bounds(&args.scene, &scene)?,
        };
        let resolution = match args.cell_size {
            Some(h) => {
                let n = (bounds.size().max_element() / h).ceil();
                if n.is_nan() || n > MAX_RESOLUTION as f32 {
                    bail!(
                        "invalid --cell-size {h}: {n} cells along the longest side of the bounds, at most \
                         {MAX_RESOLUTION} allowed"
                    );
                }
                (n as usize).max(1)
            }
            None => args.resolution.unwrap_or(DEFAULT_RESOLUTION),
        };
        let options = MeshOptions { bounds, resolution, mode, threads: args.threads };
        Ok(MeshJob {
            scene_name: args.scene,
            scene,
            output: args.output,
            format,
            options,
            quiet: args.quiet,
            timings: args.timings,
        })
    }
}

/// `XMIN,YMIN,ZMIN:XMAX,YMAX,ZMAX`, or the six comma-separated numbers of
/// `bake --bounds`, checked by the same parser.
fn parse_mesh_bounds(spec: &str) -> Result<Aabb> {
    parse_bounds(&spec.replacen(':', ",", 1)).map_err(|e| {
        let msg = e.to_string();
        let why = msg.split_once("': ").map_or(msg.as_str(), |(_, why)| why);
        anyhow::anyhow!(
            "invalid --bounds '{spec}': {}",
            why.replace("xmin,ymin,zmin,xmax,ymax,zmax", "XMIN,YMIN,ZMIN:XMAX,YMAX,ZMAX")
        )
    })
}

/// The scene's bounding box, padded as `bake` pads it; an unbounded scene
/// (a ground plane, infinite repetition) has none and needs `--bounds`.
fn default_bounds(name: &str, scene: &Scene) -> Result<Aabb> {
    spheretrace_field::default_bounds(&scene.shape).map_err(|_| {
        let b = scene.shape.bounds();
        anyhow::anyhow!(
            "scene '{name}' is unbounded (its bounding box is {} .. {}, e.g. a ground plane or an infinite \
             repetition): give the box to mesh with --bounds XMIN,YMIN,ZMIN:XMAX,YMAX,ZMAX",
            b.min,
            b.max
        )
    })
}

pub fn run(job: &MeshJob) -> Result<()> {
    let progress = Progress::labelled(job.quiet, "meshing", "blocks");
    let start = Instant::now();
    let out = spheretrace_mesh::mesh(&job.scene.shape, &job.options, &|done: usize, total: usize| {
        progress.update(done as u64, total as u64)
    })
    .with_context(|| format!("cannot mesh scene '{}'", job.scene_name))?;
    progress.finish();
    output::write_atomic(&job.output, |w| job.format.write(&out.mesh, w).map_err(EncodeError::Io))?;
    let mesh = &out.mesh;
    if mesh.triangles.is_empty() {
        let b = out.stats.bounds;
        eprintln!(
            "spheretrace: warning: no surface inside the bounds {} .. {}; wrote an empty mesh to {}",
            b.min,
            b.max,
            job.output.display()
        );
        return Ok(());
    }
    if job.quiet {
        return Ok(());
    }
    let topo = Topology::of(mesh);
    let [nx, ny, nz] = out.stats.cells;
    eprintln!(
        "spheretrace: meshed '{}' ({} mode, {nx}x{ny}x{nz} cells of {}) in {}: {} vertices, {} triangles, {topo}{} -> {}",
        job.scene_name,
        job.options.mode.name(),
        out.stats.cell_size,
        report::duration(start.elapsed()),
        mesh.positions.len(),
        mesh.triangles.len(),
        if out.stats.clipped { ", closed at the bounds" } else { "" },
        job.output.display()
    );
    if job.timings {
        let p = out.stats.phases;
        let s = out.stats.search;
        eprintln!(
            "spheretrace: stages: search {} ({} of {} blocks, {} samples), vertices {}, faces {}, normals and colours {}",
            report::duration(p.search),
            s.blocks_sampled,
            s.blocks_total,
            s.samples,
            report::duration(p.vertices),
            report::duration(p.faces),
            report::duration(out.stats.elapsed - p.search - p.vertices - p.faces)
        );
    }
    Ok(())
}
