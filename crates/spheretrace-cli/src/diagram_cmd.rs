//! `spheretrace diagram` and `spheretrace slice`: 2D pictures of a scene's
//! distance field on a plane (spheretrace-viz), as SVG or PNG.
//!
//! The arguments are declared here rather than in [`crate::lowargs`], and
//! validated here into jobs (plane, rays, size, view and output format
//! before the scene is loaded; rays must lie in the plane), so that the
//! two commands stay in one place.

use std::io::Write;
use std::path::PathBuf;

use anyhow::{bail, Context, Result};
use clap::Args;
use spheretrace_render::output;
use spheretrace_render::Scene;
use spheretrace_viz::{diagram, parse_size, write_figure, DiagramOptions, Plane, RaySpec, TraceParams, View};

use crate::lowargs::ParamArgs;
use crate::scene_arg::load_scene;

/// The most iso-distance contours on each side of the surface.
pub const MAX_CONTOURS: u32 = 100;

#[derive(Debug, Args)]
pub struct DiagramArgs {
    /// The scene: a scene script (FILE.rhai) or a built-in scene name.
    #[arg(value_name = "SCENE")]
    pub scene: String,

    /// The figure: FILE.svg or FILE.png.
    #[arg(short = 'o', long = "output", value_name = "FILE")]
    pub output: PathBuf,

    /// The plane to slice: x=C, y=C, z=C, or three points X,Y,Z;X,Y,Z;X,Y,Z.
    #[arg(long, value_name = "PLANE")]
    pub plane: String,

    /// A ray to trace, in the plane: origin and direction OX,OY,OZ:DX,DY,DZ. Repeatable.
    #[arg(long = "ray", value_name = "O:D", allow_hyphen_values = true)]
    pub rays: Vec<String>,

    /// Figure size in pixels, WxH.
    #[arg(long, value_name = "WxH", default_value = "800x600")]
    pub size: String,

    /// Iso-distance contours on each side of the surface (0: the surface only).
    #[arg(long, value_name = "N", default_value_t = 0)]
    pub contours: u32,

    /// The part of the plane to show, U0,V0:U1,V1 in plane coordinates [default: frame the objects and rays].
    #[arg(long, value_name = "U0,V0:U1,V1", allow_hyphen_values = true)]
    pub view: Option<String>,

    /// The hit threshold ε [default: the scene's; for a pixel-footprint ε, its minimum].
    #[arg(long, value_name = "E")]
    pub epsilon: Option<f32>,

    /// Also draw a colour bar of the field.
    #[arg(long)]
    pub colorbar: bool,

    #[command(flatten)]
    pub params: ParamArgs,
}

#[derive(Debug, Args)]
pub struct SliceArgs {
    /// The scene: a scene script (FILE.rhai) or a built-in scene name.
    #[arg(value_name = "SCENE")]
    pub scene: String,

    /// The image: FILE.png or FILE.svg.
    #[arg(short = 'o', long = "output", value_name = "FILE")]
    pub output: PathBuf,

    /// The plane to slice: x=C, y=C, z=C, or three points X,Y,Z;X,Y,Z;X,Y,Z.
    #[arg(long, value_name = "PLANE")]
    pub plane: String,

    /// Image size in pixels, WxH.
    #[arg(long, value_name = "WxH", default_value = "800x600")]
    pub size: String,

    /// Iso-distance contours on each side of the surface (0: the surface only).
    #[arg(long, value_name = "N", default_value_t = 8)]
    pub contours: u32,

    /// The part of the plane to show, U0,V0:U1,V1 in plane coordinates [default: frame the objects].
    #[arg(long, value_name = "U0,V0:U1,V1", allow_hyphen_values = true)]
    pub view: Option<String>,

    #[command(flatten)]
    pub params: ParamArgs,
}

/// A validated `diagram` or `slice`.
pub struct DiagramJob {
    pub scene: Scene,
    pub output: PathBuf,
    pub options: DiagramOptions,
}

/// What `diagram` and `slice` share, as given on the command line.
struct Spec<'a> {
    scene: &'a str,
    sets: &'a [String],
    output: PathBuf,
    plane: &'a str,
    rays: &'a [String],
    size: &'a str,
    contours: u32,
    view: Option<&'a str>,
}

/// Checks what does not need the scene, then loads it.
fn job(spec: Spec<'_>) -> Result<(Scene, PathBuf, DiagramOptions)> {
    let Spec { scene, sets, output, plane, rays, size, contours, view } = spec;
    let plane: Plane = plane.parse()?;
    let rays = rays.iter().map(|r| r.parse::<RaySpec>()).collect::<Result<Vec<_>, _>>()?;
    for r in &rays {
        r.check_in_plane(&plane)?;
    }
    let (width, height) = parse_size(size)?;
    if contours > MAX_CONTOURS {
        bail!("invalid --contours {contours}: must be in 0..={MAX_CONTOURS}");
    }
    let view = view.map(str::parse::<View>).transpose()?;
    spheretrace_viz::FigureFormat::from_path(&output).context("invalid --output")?;
    let scene = load_scene(scene, sets)?;
    output::check_writable(&output)?;
    let options = DiagramOptions {
        plane,
        rays,
        width,
        height,
        contours,
        view,
        colorbar: false,
        trace: TraceParams::from_settings(&scene.settings),
        title: None,
    };
    Ok((scene, output, options))
}

impl DiagramJob {
    pub fn from_diagram_args(args: DiagramArgs) -> Result<DiagramJob> {
        if let Some(e) = args.epsilon.filter(|e| !(e.is_finite() && *e > 0.0)) {
            bail!("invalid --epsilon {e}: must be a positive number");
        }
        let (scene, output, mut options) = job(Spec {
            scene: &args.scene,
            sets: &args.params.set,
            output: args.output,
            plane: &args.plane,
            rays: &args.rays,
            size: &args.size,
            contours: args.contours,
            view: args.view.as_deref(),
        })?;
        if let Some(e) = args.epsilon {
            options.trace.epsilon = e;
        }
        options.colorbar = args.colorbar;
        options.title = Some(format!("sphere tracing {} on the plane {}", args.scene, options.plane));
        Ok(DiagramJob { scene, output, options })
    }

    pub fn from_slice_args(args: SliceArgs) -> Result<DiagramJob> {
        let (scene, output, mut options) = job(Spec {
            scene: &args.scene,
            sets: &args.params.set,
            output: args.output,
            plane: &args.plane,
            rays: &[],
            size: &args.size,
            contours: args.contours,
            view: args.view.as_deref(),
        })?;
        options.colorbar = true;
        options.title = Some(format!("distance field of {} on the plane {}", args.scene, options.plane));
        Ok(DiagramJob { scene, output, options })
    }
}

/// Draws and writes the figure; prints one line per ray (its outcome and
/// step count) to `out`.
pub fn run(job: &DiagramJob, out: &mut impl Write) -> Result<()> {
    let fig = diagram(&job.scene.shape, &job.options)?;
    write_figure(&job.output, &fig)?;
    let labels = fig.items.iter().filter(|i| i.class == "label");
    for (ray, label) in job.options.rays.iter().zip(labels) {
        if let spheretrace_viz::figure::Shape2::Text { text, .. } = &label.shape {
            writeln!(out, "ray {}: {text}", ray.spec())?;
        }
    }
    Ok(())
}
