//! The validated command line: everything a command needs, checked before
//! any (possibly long) render starts. A [`HiArgs`] holds a loaded scene,
//! render options within limits, and output paths whose format is
//! supported and whose directory accepts files.

use std::path::{Path, PathBuf};

use anyhow::{bail, Context, Result};
use spheretrace_render::output::{self, ImageFormat};
use spheretrace_render::{Aov, Channels, RenderOptions, Scene};

use crate::lowargs::{
    BakeArgs, BenchArgs, CheckArgs, Command, EvalArgs, GridArgs, ImageArgs, ImportArgs, LowArgs, RenderArgs,
};
use crate::scene_arg::load_scene;

/// The largest image width or height.
pub const MAX_SIDE: u32 = 16384;
/// The largest number of pixels (64 Mpixel, e.g. 8192×8192): a frame keeps
/// about 56 bytes a pixel (colour and AOVs), so this is about 3.8 GB.
pub const MAX_PIXELS: u64 = 64 * 1024 * 1024;
/// The largest `--spp` (N×N samples a pixel).
pub const MAX_SPP: u32 = 16;
/// The largest `--threads`: far beyond any core count, but a typo such as
/// 10000 would otherwise start that many OS threads.
pub const MAX_THREADS: usize = 1024;
/// The largest `bench --repeat`.
pub const MAX_REPEAT: u32 = 1000;

/// The scene name used when `render` gets no SCENE.
pub const DEFAULT_SCENE: &str = "default";

/// A command ready to run.
pub enum HiArgs {
    Render(RenderJob),
    Scenes,
    Bench(BenchJob),
    Eval(EvalJob),
    Check(CheckJob),
    Bake(BakeJob),
    Import(ImportJob),
    /// `spheretrace diagram` and `spheretrace slice`.
    Diagram(crate::diagram_cmd::DiagramJob),
    Mesh(crate::mesh_cmd::MeshJob),
}

/// `spheretrace bake`.
pub struct BakeJob {
    pub scene_name: String,
    pub scene: Scene,
    pub output: PathBuf,
    pub options: spheretrace_field::BakeOptions,
    pub quiet: bool,
}

/// `spheretrace import`.
pub struct ImportJob {
    pub mesh: PathBuf,
    pub output: PathBuf,
    pub resolution: usize,
    pub padding: f32,
    pub limits: spheretrace_field::Limits,
    pub quiet: bool,
}

/// The largest `--resolution` of `bake` and `import`.
pub const MAX_RESOLUTION: usize = 4096;

/// `spheretrace eval`.
pub struct EvalJob {
    pub scene: Scene,
    /// The points, read and checked (every coordinate finite).
    pub points: Vec<[f64; 3]>,
    pub output: PathBuf,
    /// `--normalized`: divide by the shape's Lipschitz bound.
    pub normalized: bool,
    /// `--gradient`: write (D, ∇D) rows.
    pub gradient: bool,
}

/// `spheretrace check`.
pub struct CheckJob {
    pub scene_name: String,
    pub scene: Scene,
    /// Warnings the script's load raised, as `file:line: warning: ...`.
    pub load_warnings: Vec<String>,
}

/// `render --watch`: the scene file, the `--set` values to reload it
/// with, and the files its last successful load read (grids, meshes).
pub struct Watch {
    pub path: PathBuf,
    pub sets: Vec<String>,
    pub files: Vec<PathBuf>,
}

/// `spheretrace render`.
pub struct RenderJob {
    /// The SCENE argument, for messages.
    pub scene_name: String,
    pub scene: Scene,
    pub options: RenderOptions,
    /// The beauty image.
    pub output: PathBuf,
    pub aovs: Vec<AovOutput>,
    pub quiet: bool,
    /// `--march`, `--engine` and `--no-pruning` overrides, applied to every
    /// (re)loaded scene.
    pub march: Option<spheretrace_render::MarchMode>,
    pub engine: Option<spheretrace_render::Engine>,
    pub pruning: Option<bool>,
    /// `--watch`: what to poll and how to reload.
    pub watch: Option<Watch>,
}

/// One `--aov NAME=FILE`.
#[derive(Clone, Debug, PartialEq)]
pub struct AovOutput {
    pub aov: Aov,
    pub path: PathBuf,
}

/// `spheretrace bench`.
pub struct BenchJob {
    /// `(name, scene)` pairs, in order.
    pub scenes: Vec<(String, Scene)>,
    pub engines: Vec<spheretrace_render::Engine>,
    pub marches: Vec<spheretrace_render::MarchMode>,
    /// Pruning on (`true`), off, or both, in that order.
    pub pruning: Vec<bool>,
    pub options: RenderOptions,
    pub repeat: u32,
    pub geometry: bool,
    pub eval: bool,
}

impl HiArgs {
    /// Validates the parsed command line. Cheap checks (numbers, names,
    /// extensions) come before loading the scene, and the output
    /// directories are probed last.
    pub fn from_low(low: LowArgs) -> Result<HiArgs> {
        if let Some(params) = low.command.script_options() {
            crate::scene_arg::configure(params)?;
        }
        match low.command {
            Command::Render(args) => Ok(HiArgs::Render(RenderJob::from_args(args)?)),
            Command::Scenes => Ok(HiArgs::Scenes),
            Command::Bench(args) => Ok(HiArgs::Bench(BenchJob::from_args(args)?)),
            Command::Eval(args) => Ok(HiArgs::Eval(EvalJob::from_args(args)?)),
            Command::Check(args) => Ok(HiArgs::Check(CheckJob::from_args(args)?)),
            Command::Bake(args) => Ok(HiArgs::Bake(BakeJob::from_args(args)?)),
            Command::Import(args) => Ok(HiArgs::Import(ImportJob::from_args(args)?)),
            Command::Diagram(args) => Ok(HiArgs::Diagram(crate::diagram_cmd::DiagramJob::from_diagram_args(args)?)),
            Command::Slice(args) => Ok(HiArgs::Diagram(crate::diagram_cmd::DiagramJob::from_slice_args(args)?)),
            Command::Mesh(args) => Ok(HiArgs::Mesh(crate::mesh_cmd::MeshJob::from_args(args)?)),
        }
    }
}

impl RenderJob {
    fn from_args(args: RenderArgs) -> Result<RenderJob> {
        let mut options = render_options(&args.image)?;
        ImageFormat::from_path(&args.output).context("invalid --output")?;
        let aovs = args.aovs.iter().map(|spec| parse_aov_spec(spec)).collect::<Result<Vec<_>>>()?;
        // The frame keeps only what is written out.
        options.channels = aovs.iter().fold(Channels::COLOR, |c, a| c | Channels::of(a.aov));
        let mut paths: Vec<&Path> = vec![&args.output];
        for a in &aovs {
            if let Some(p) = paths.iter().find(|p| same_path(p, &a.path)) {
                bail!("{} is given as more than one output file", p.display());
            }
            paths.push(&a.path);
        }
        let scene_name = args.scene.unwrap_or_else(|| DEFAULT_SCENE.to_string());
        let watch = if args.watch {
            let path = PathBuf::from(&scene_name);
            if spheretrace_render::scenes::builtin(&scene_name).is_some() || !path.is_file() {
                bail!("--watch needs a scene file to watch; '{scene_name}' is not one");
            }
            Some(Watch { path, sets: args.params.set.clone(), files: Vec::new() })
        } else {
            None
        };
        for p in &paths {
            output::check_writable(p)?;
        }
        // With --watch a broken script at start is reported by the watch
        // loop, which keeps waiting for a fix.
        let mut watch = watch;
        let loaded = match &mut watch {
            Some(w) => crate::scene_arg::load_scene_file_detailed(&w.path, &w.sets).map(|l| {
                w.files = l.files;
                l.scene
            }),
            None => load_scene(&scene_name, &args.params.set),
        };
        let scene = match loaded {
            Ok(scene) => scene,
            Err(e) if watch.is_some() && e.downcast_ref::<crate::scene_arg::ScriptError>().is_some() => {
                crate::print_error(&e);
                spheretrace_render::Scene {
                    shape: spheretrace_core::union(std::iter::empty()),
                    camera: Default::default(),
                    lights: Vec::new(),
                    settings: Default::default(),
                }
            }
            Err(e) => return Err(e),
        };
        let march = args.march.as_deref().map(|m| match m {
            "relaxed" => spheretrace_render::MarchMode::Relaxed,
            _ => spheretrace_render::MarchMode::Hart,
        });
        let engine = args.engine.as_deref().map(|e| match e {
            "program" => spheretrace_render::Engine::Program,
            "packet" => spheretrace_render::Engine::Packet,
            _ => spheretrace_render::Engine::Reference,
        });
        let pruning = args.no_pruning.then_some(false);
        Ok(RenderJob {
            scene_name,
            scene,
            options,
            output: args.output,
            aovs,
            quiet: args.quiet,
            march,
            engine,
            pruning,
            watch,
        })
    }
}

impl BenchJob {
    fn from_args(args: BenchArgs) -> Result<BenchJob> {
        let mut options = render_options(&ImageArgs {
            width: args.width,
            height: args.height,
            spp: args.spp,
            threads: args.threads,
            adaptive: args.adaptive,
        })?;
        // What the timed renders keep: the colour, as a render to a PNG
        // does, or the depth and normals.
        options.channels = if args.geometry { Channels::DEPTH | Channels::NORMAL } else { Channels::COLOR };
        if !(1..=MAX_REPEAT).contains(&args.repeat) {
            bail!("invalid --repeat {}: must be in 1..={MAX_REPEAT}", args.repeat);
        }
        use spheretrace_render::{Engine, MarchMode};
        let names = if args.scene.is_empty() {
            ["spheres", "many", "lattice", "default"].map(String::from).to_vec()
        } else {
            args.scene
        };
        let mut scenes = Vec::new();
        for name in names {
            let mut scene = load_scene(&name, &[])?;
            if args.ortho {
                scene.camera = crate::bench_cmd::front_ortho(&scene.shape, options.width, options.height)
                    .with_context(|| format!("--ortho: scene '{name}' has an unbounded shape"))?;
            }
            scenes.push((name, scene));
        }
        let engines = if args.engine.is_empty() {
            Engine::ALL.to_vec()
        } else {
            Engine::ALL.into_iter().filter(|e| args.engine.iter().any(|n| n == e.name())).collect()
        };
        let marches = if args.march.is_empty() {
            MarchMode::ALL.to_vec()
        } else {
            MarchMode::ALL.into_iter().filter(|m| args.march.iter().any(|n| n == m.name())).collect()
        };
        let mut pruning: Vec<bool> = [true, false]
            .into_iter()
            .filter(|&p| args.pruning.iter().any(|n| n == if p { "on" } else { "off" }))
            .collect();
        if pruning.is_empty() {
            pruning.push(true);
        }
        Ok(BenchJob {
            scenes,
            engines,
            marches,
            pruning,
            options,
            repeat: args.repeat,
            geometry: args.geometry,
            eval: !args.no_eval,
        })
    }
}

impl EvalJob {
    fn from_args(args: EvalArgs) -> Result<EvalJob> {
        check_input("--points", &args.points)?;
        if args.output.extension().is_none_or(|e| !e.eq_ignore_ascii_case("npy")) {
            bail!("invalid --output {}: eval writes .npy files", args.output.display());
        }
        let scene = load_scene(&args.scene, &args.params.set)?;
        output::check_writable(&args.output)?;
        let points = crate::eval_cmd::read_points(&args.points)
            .with_context(|| format!("--points {}", args.points.display()))?;
        Ok(EvalJob { scene, points, output: args.output, normalized: args.normalized, gradient: args.gradient })
    }
}

impl CheckJob {
    fn from_args(args: CheckArgs) -> Result<CheckJob> {
        // A script's load warnings (a mesh cleaned or turned round) join
        // the report.
        let (scene, load_warnings) = match Path::new(&args.scene) {
            p if spheretrace_render::scenes::builtin(&args.scene).is_none() && p.is_file() => {
                let l = crate::scene_arg::load_scene_file_for_check(p, &args.params.set)?;
                (l.scene, l.warnings)
            }
            _ => (load_scene(&args.scene, &args.params.set)?, Vec::new()),
        };
        Ok(CheckJob { scene_name: args.scene, scene, load_warnings })
    }
}

/// Checks that the input file `path` (given as `what`) can be opened: it
/// exists and is a regular file, not a FIFO, a device or a folder
/// ([`spheretrace_files::input::open`], which does not block on a FIFO).
fn check_input(what: &str, path: &Path) -> Result<()> {
    match spheretrace_files::input::open(path) {
        Ok(_) => Ok(()),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => bail!("{what} {}: no such file", path.display()),
        Err(e) => bail!("{what} {}: {e}", path.display()),
    }
}

/// Checks `--resolution`, `--max-grid-samples` and that OUTPUT is a writable `.npy`.
fn grid_args(grid: &GridArgs, max_samples: Option<usize>, output: &Path) -> Result<spheretrace_field::Limits> {
    if !(2..=MAX_RESOLUTION).contains(&grid.resolution) {
        bail!("invalid --resolution {}: must be in 2..={MAX_RESOLUTION}", grid.resolution);
    }
    let mut limits = spheretrace_field::Limits::default();
    if let Some(n) = max_samples {
        if n < 8 {
            bail!("invalid --max-grid-samples {n}: must be at least 8");
        }
        limits.max_samples = n;
    }
    if output.extension().is_none_or(|e| !e.eq_ignore_ascii_case("npy")) {
        bail!("invalid --output {}: grids are written as .npy files", output.display());
    }
    output::check_writable(output)?;
    Ok(limits)
}

/// Parses `xmin,ymin,zmin,xmax,ymax,zmax`.
pub fn parse_bounds(spec: &str) -> Result<spheretrace_core::Aabb> {
    let v: Vec<f32> =
        spec.split(',').map(|x| x.trim().parse::<f32>()).collect::<std::result::Result<_, _>>().map_err(|_| {
            anyhow::anyhow!("invalid --bounds '{spec}': expected six numbers xmin,ymin,zmin,xmax,ymax,zmax")
        })?;
    if v.len() != 6 || v.iter().any(|x| !x.is_finite()) {
        bail!("invalid --bounds '{spec}': expected six finite numbers xmin,ymin,zmin,xmax,ymax,zmax");
    }
    let (min, max) = (glam::Vec3::new(v[0], v[1], v[2]), glam::Vec3::new(v[3], v[4], v[5]));
    if min.cmpge(max).any() {
        bail!("invalid --bounds '{spec}': each minimum must be below its maximum");
    }
    if !(max - min).is_finite() {
        bail!("invalid --bounds '{spec}': the box is too large, its extent overflows f32");
    }
    Ok(spheretrace_core::Aabb::new(min, max))
}

impl BakeJob {
    fn from_args(args: BakeArgs) -> Result<BakeJob> {
        let limits = grid_args(&args.grid, args.params.max_grid_samples, &args.output)?;
        let bounds = args.bounds.as_deref().map(parse_bounds).transpose()?;
        let scene = load_scene(&args.scene, &args.params.set)?;
        let b = scene.shape.bounds();
        if bounds.is_none() && !b.is_empty() && !b.is_finite() {
            bail!(
                "scene '{}' is unbounded (its bounding box is {} .. {}): give the box to sample with --bounds XMIN,YMIN,ZMIN,XMAX,YMAX,ZMAX",
                args.scene,
                b.min,
                b.max
            );
        }
        let options = spheretrace_field::BakeOptions { bounds, resolution: args.grid.resolution, limits };
        Ok(BakeJob { scene_name: args.scene, scene, output: args.output, options, quiet: args.grid.quiet })
    }
}

impl ImportJob {
    fn from_args(args: ImportArgs) -> Result<ImportJob> {
        let limits = grid_args(&args.grid, args.max_grid_samples, &args.output)?;
        check_input("mesh", &args.mesh)?;
        if !(0.0..=10.0).contains(&args.padding) {
            bail!("invalid --padding {}: must be in 0..=10", args.padding);
        }
        Ok(ImportJob {
            mesh: args.mesh,
            output: args.output,
            resolution: args.grid.resolution,
            padding: args.padding,
            limits,
            quiet: args.grid.quiet,
        })
    }
}

/// Checks the image size, sampling and thread count.
pub fn render_options(args: &ImageArgs) -> Result<RenderOptions> {
    let (w, h) = (args.width, args.height);
    for (name, v) in [("--width", w), ("--height", h)] {
        if !(1..=MAX_SIDE).contains(&v) {
            bail!("invalid {name} {v}: must be in 1..={MAX_SIDE}");
        }
    }
    let pixels = w as u64 * h as u64;
    if pixels > MAX_PIXELS {
        bail!(
            "image {w}x{h} is too large: {pixels} pixels, at most {MAX_PIXELS} ({} Mpixel) allowed",
            MAX_PIXELS >> 20
        );
    }
    if !(1..=MAX_SPP).contains(&args.spp) {
        bail!("invalid --spp {}: must be in 1..={MAX_SPP} (N means NxN samples a pixel)", args.spp);
    }
    if let Some(n) = args.threads.filter(|n| !(1..=MAX_THREADS).contains(n)) {
        bail!("invalid --threads {n}: must be in 1..={MAX_THREADS}");
    }
    Ok(RenderOptions {
        width: w,
        height: h,
        spp: args.spp,
        threads: args.threads,
        adaptive: args.adaptive,
        ..RenderOptions::default()
    })
}

/// Parses `NAME=FILE`, checking the AOV name and the file's extension.
pub fn parse_aov_spec(spec: &str) -> Result<AovOutput> {
    let valid = || Aov::ALL.map(Aov::name).join(", ");
    let Some((name, file)) = spec.split_once('=') else {
        bail!("invalid --aov '{spec}': expected NAME=FILE, e.g. depth=depth.npy (NAME is one of: {})", valid());
    };
    let Some(aov) = Aov::from_name(name.trim()) else {
        bail!("invalid --aov '{spec}': unknown AOV '{name}' (valid: {})", valid());
    };
    if file.is_empty() {
        bail!("invalid --aov '{spec}': no file name after '='");
    }
    let path = PathBuf::from(file);
    ImageFormat::from_path(&path).with_context(|| format!("invalid --aov '{spec}'"))?;
    Ok(AovOutput { aov, path })
}

/// Whether two output paths name the same file (as far as can be told
/// before either exists: same directory and same name).
fn same_path(a: &Path, b: &Path) -> bool {
    let canon = |p: &Path| {
        let dir = p.parent().filter(|d| !d.as_os_str().is_empty()).unwrap_or(Path::new("."));
        (dir.canonicalize().unwrap_or_else(|_| dir.to_path_buf()), p.file_name().map(|n| n.to_owned()))
    };
    a == b || canon(a) == canon(b)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn image(width: u32, height: u32, spp: u32, threads: Option<usize>) -> ImageArgs {
        ImageArgs { width, height, spp, threads, adaptive: false }
    }

    #[test]
    fn size_limits() {
        assert!(render_options(&image(1, 1, 1, None)).is_ok());
        assert!(render_options(&image(MAX_SIDE, 4096, 1, None)).is_ok());
        assert!(render_options(&image(0, 10, 1, None)).is_err());
        assert!(render_options(&image(10, 0, 1, None)).is_err());
        assert!(render_options(&image(MAX_SIDE + 1, 10, 1, None)).is_err());
        let err = render_options(&image(MAX_SIDE, MAX_SIDE, 1, None)).unwrap_err().to_string();
        assert!(err.contains("too large"), "{err}");
    }

    #[test]
    fn spp_and_threads() {
        assert!(render_options(&image(8, 8, 16, Some(1))).is_ok());
        assert!(render_options(&image(8, 8, 0, None)).is_err());
        assert!(render_options(&image(8, 8, 17, None)).is_err());
        assert!(render_options(&image(8, 8, 1, Some(0))).is_err());
        assert!(render_options(&image(8, 8, 1, Some(MAX_THREADS))).is_ok());
        assert!(render_options(&image(8, 8, 1, Some(MAX_THREADS + 1))).is_err());
    }

    #[test]
    fn aov_specs() {
        assert_eq!(parse_aov_spec("depth=d.npy").unwrap(), AovOutput { aov: Aov::Depth, path: "d.npy".into() });
        assert_eq!(parse_aov_spec("steps=a=b.exr").unwrap().path, PathBuf::from("a=b.exr"));
        let err = parse_aov_spec("depth").unwrap_err().to_string();
        assert!(err.contains("NAME=FILE") && err.contains("normal"), "{err}");
        let err = parse_aov_spec("albedo=a.npy").unwrap_err().to_string();
        assert!(err.contains("unknown AOV 'albedo'") && err.contains("depth, normal, steps, position, material"));
        assert!(parse_aov_spec("depth=").is_err());
        let err = format!("{:#}", parse_aov_spec("depth=d.jpg").unwrap_err());
        assert!(err.contains("'.jpg'"), "{err}");
    }

    #[test]
    fn same_output_paths() {
        assert!(same_path(Path::new("a.png"), Path::new("./a.png")));
        assert!(!same_path(Path::new("a.png"), Path::new("b.png")));
    }
}
