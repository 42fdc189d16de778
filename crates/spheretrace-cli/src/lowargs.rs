//! The command line as clap parses it: plain values, nothing checked
//! beyond their types. [`crate::hiargs`] validates them into what the
//! commands run on.

use std::path::PathBuf;

use clap::{Args, Parser, Subcommand};

#[derive(Debug, Parser)]
#[command(
    name = "spheretrace",
    version,
    about = "Render signed distance fields by sphere tracing",
    long_about = "Render signed distance fields by sphere tracing.\n\n\
        Renders a scene to an image, optionally with arbitrary output variables \
        (depth, normals, step counts, positions, albedo) as data files, and \
        benchmarks the renderer.",
    after_help = "Examples:\n  \
        spheretrace render -o out.png\n  \
        spheretrace render default -o out.png --width 640 --height 480 --spp 2 --aov depth=depth.npy\n  \
        spheretrace scenes\n  \
        spheretrace bench --repeat 5",
    propagate_version = true
)]
pub struct LowArgs {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Debug, Subcommand)]
pub enum Command {
    /// Render a scene to an image file (and AOV files).
    #[command(
        long_about = "Render a scene to an image file, and optionally AOVs (arbitrary output \
            variables) to files of their own.\n\n\
            Every option is checked before rendering starts. Files are written only once the \
            render has finished, all or nothing: each to a temporary file in the same directory \
            (.NAME.spheretrace-tmp.PID), then all renamed once all are complete. A failed or \
            interrupted run (SIGINT, SIGTERM) leaves no partial file and keeps every existing \
            one; an overwritten file keeps its permissions.",
        after_long_help = "Output formats (chosen by the file extension):\n  \
            .png  beauty: 8-bit sRGB; AOV: a visualisation (depth: grey, near = white, far = \
            dark, miss = black; normal: 0.5+0.5n; steps: viridis heat map scaled to the \
            largest step count, with a colour bar of the step counts in a strip below the image, \
            so the PNG is taller than --height (narrow images get no bar); position: scaled to the bounding box of the hits; material: \
            sRGB albedo)\n  \
            .npy  float32 '<f4', C order: H x W (depth, steps) or H x W x 3 (beauty in linear \
            RGB, normal, position, material)\n  \
            .exr  float32 channels: Z (depth), Y (steps), R G B (beauty in linear RGB, and \
            x y z of normal and position, or the albedo)\n\n\
            Misses: depth and position are +inf, normal and material are 0.\n\n\
            Examples:\n  \
            spheretrace render -o out.png\n  \
            spheretrace render default -o out.png --width 640 --height 360 --spp 3\n  \
            spheretrace render -o out.png --aov depth=depth.npy --aov normal=normal.png --aov steps=steps.exr"
    )]
    Render(RenderArgs),
    /// List the built-in scenes, one name a line.
    Scenes,
    /// Evaluate a scene's distance field at points from a .npy file.
    #[command(long_about = "Evaluate a scene's distance field at points: reads an (N, 3) float32 or \
        float64 .npy array of points and writes an (N) float32 .npy array of signed distances \
        (negative inside), for sampling SDFs, e.g. to train neural fields.\n\n\
        The values are the field the renderer marches. Where the scene's exactness (see \
        `spheretrace check`) is \"not a bound\" (twist, bend, displace, chamfers, grids with \
        L > 1), a value can exceed the true distance by up to the Lipschitz bound L; only D/L is \
        a bound. --normalized writes D/L, a lower bound of the true distance for every scene. \
        --gradient writes an (N, 4) array instead, rows (D, dD/dx, dD/dy, dD/dz), the gradient \
        taken through the shape tree (central differences with the scene's normal step where a \
        node needs them). A row of the points with a NaN or infinite coordinate is an error \
        that names the row.")]
    Eval(EvalArgs),
    /// Check a scene: tree size, bounding box, Lipschitz bound and warnings.
    #[command(long_about = "Parse a scene and report its shape-tree size, bounding box, Lipschitz \
        bound and exactness, with warnings for operations that make the field a bound or slow \
        down marching. Exits non-zero only if the scene cannot be loaded.")]
    Check(CheckArgs),
    /// Bake a scene's distance field into a sampled 3D grid (.npy + .json sidecar).
    #[command(long_about = "Bake a scene's distance field into a sampled 3D grid: a float32 .npy \
        array indexed [z][y][x] (x fastest) with samples on the cell corners, plus a JSON \
        sidecar FILE.npy.json with the bounds, resolution, source and Lipschitz estimate. \
        Load it in scenes with grid(\"FILE.npy\").")]
    Bake(BakeArgs),
    /// Turn a triangle mesh (.obj, .stl, .ply) into a signed distance grid (.npy + .json sidecar).
    #[command(long_about = "Turn a triangle mesh (.obj, .stl or .ply) into a signed distance grid: the \
        exact distance to the triangles (through a BVH), signed by the generalised winding number \
        so that slightly open meshes still work. Degenerate and non-finite triangles are dropped \
        and reported.")]
    Import(ImportArgs),
    /// Draw a 2D diagram of sphere tracing on a plane: the field, its contours, and rays with every step.
    #[command(
        long_about = "Draw the 2D slice of a scene's distance field on a plane, with the \
        surface (the zero contour), optional iso-distance contours and a signed colour map, and \
        trace rays that lie in the plane, drawing every sphere-tracing step: the point and its \
        unbounding circle of radius D/L. Hits, misses and step limits are marked and the steps \
        counted. Writes SVG, or PNG by the extension.",
        after_long_help = "Examples:\n  \
            spheretrace diagram examples/figure1.rhai -o fig1.svg --plane z=0 --ray=-3,2.5,0:1,-0.4,0\n  \
            spheretrace diagram examples/figure2.rhai -o fig2.png --plane z=0 --ray=-3,1.07,0:1,0,0 --contours 4"
    )]
    Diagram(crate::diagram_cmd::DiagramArgs),
    /// Draw a scene's distance field on a plane as an image with contours and a colour bar.
    #[command(after_long_help = "Examples:\n  \
        spheretrace slice examples/csg.rhai -o slice.png --plane y=0.5\n  \
        spheretrace slice default -o slice.svg --plane z=0 --size 600x600 --contours 12")]
    Slice(crate::diagram_cmd::SliceArgs),
    /// Mesh a scene's surface into a triangle mesh file (.stl, .obj, .ply, .glb).
    #[command(
        long_about = "Mesh a scene's surface into a watertight triangle mesh: binary STL, OBJ, binary \
        PLY or glTF binary (.glb), by the extension, with per-vertex normals (and material colours \
        in OBJ, PLY and glTF). The mesher skips space that interval bounds prove empty or full and \
        keeps sharp edges (--mode sharp, dual contouring) or makes a smooth surface net (--mode \
        smooth). The file is written atomically.",
        after_long_help = "Examples:\n  \
            spheretrace mesh examples/csg.rhai -o csg.stl --bounds=-2,-0.5,-2:2,2,2\n  \
            spheretrace mesh spheres -o spheres.glb --resolution 256 --mode smooth"
    )]
    Mesh(crate::mesh_cmd::MeshArgs),
    /// Time repeated renders of a scene (no file is written).
    #[command(long_about = "Render a scene several times and print the median time, primary rays \
        per second, mean sphere-tracing steps per primary ray and distance-field evaluations \
        per second. No file is written.")]
    Bench(BenchArgs),
}

#[derive(Debug, Args)]
pub struct RenderArgs {
    /// The scene: a scene script (FILE.rhai) or a built-in scene name (see `spheretrace scenes`) [default: default].
    ///
    /// A built-in name wins over a file of the same name (write ./NAME for
    /// the file).
    #[arg(value_name = "SCENE")]
    pub scene: Option<String>,

    #[command(flatten)]
    pub params: ParamArgs,

    /// Marching: hart (plain sphere tracing) or relaxed (over-relaxation with a safe fallback) [default: the scene's].
    #[arg(long, value_name = "MODE", value_parser = ["hart", "relaxed"])]
    pub march: Option<String>,

    /// Field evaluator: reference (tree interpreter), program (compiled) or packet (compiled, 8-ray SIMD packets with per-tile pruning) [default: the scene's].
    #[arg(long, value_name = "ENGINE", value_parser = ["reference", "program", "packet"])]
    pub engine: Option<String>,

    /// Evaluate the whole shape at every step, without the hierarchy and culling that skip far objects (a slow baseline; the same image).
    #[arg(long)]
    pub no_pruning: bool,

    /// Re-render whenever the scene file changes (live preview); stop with Ctrl-C.
    ///
    /// Errors in the edited script are printed and the previous image is
    /// kept; rendering resumes once the script is fixed.
    #[arg(long)]
    pub watch: bool,

    /// The beauty image: FILE.png (8-bit sRGB), FILE.exr or FILE.npy (linear float32 RGB).
    #[arg(short = 'o', long = "output", value_name = "FILE")]
    pub output: PathBuf,

    #[command(flatten)]
    pub image: ImageArgs,

    /// Also write an AOV: depth, normal, steps, position or material, to FILE (.npy, .exr or .png).
    ///
    /// Repeat the option for several AOVs. The format follows the
    /// extension; see the list of formats below.
    #[arg(long = "aov", value_name = "NAME=FILE")]
    pub aovs: Vec<String>,

    /// Print no progress bar and no summary.
    #[arg(short, long)]
    pub quiet: bool,
}

/// Options of scene scripts: `--set NAME=VALUE` (read with
/// `param("NAME", default)`) and the limits on the files a script reads.
#[derive(Debug, Args, Default)]
pub struct ParamArgs {
    /// Pass a parameter to the scene script, read there with param("NAME", default). Repeatable.
    #[arg(long = "set", value_name = "NAME=VALUE")]
    pub set: Vec<String>,

    /// Let grid() and mesh() read files outside the scene's folder (scripts from others should not need this).
    #[arg(long)]
    pub allow_outside_paths: bool,

    /// The most samples a grid may have: one that grid() loads or mesh() bakes, and the grid that bake writes [default: 2·512³ = 268435456, 1 GiB of float32].
    #[arg(long, value_name = "N")]
    pub max_grid_samples: Option<usize>,
}

impl Command {
    /// The scene-script options of the subcommand, if it loads a scene.
    pub fn script_options(&self) -> Option<&ParamArgs> {
        match self {
            Command::Render(a) => Some(&a.params),
            Command::Eval(a) => Some(&a.params),
            Command::Check(a) => Some(&a.params),
            Command::Bake(a) => Some(&a.params),
            Command::Diagram(a) => Some(&a.params),
            Command::Slice(a) => Some(&a.params),
            Command::Mesh(a) => Some(&a.params),
            _ => None,
        }
    }
}

#[derive(Debug, Args)]
pub struct EvalArgs {
    /// The scene: a scene script (FILE.rhai) or a built-in scene name.
    #[arg(value_name = "SCENE")]
    pub scene: String,

    /// Input points: an (N, 3) float32 or float64 .npy array.
    #[arg(long, value_name = "IN.npy")]
    pub points: PathBuf,

    /// Output distances: an (N) float32 .npy array, written atomically ((N, 4) with --gradient).
    #[arg(short = 'o', long = "output", value_name = "OUT.npy")]
    pub output: PathBuf,

    /// Divide the values (and gradients) by the scene's Lipschitz bound L: a lower bound of the true distance even where the field is not one.
    #[arg(long)]
    pub normalized: bool,

    /// Also write the gradient: an (N, 4) float32 array with rows (D, dD/dx, dD/dy, dD/dz).
    #[arg(long)]
    pub gradient: bool,

    #[command(flatten)]
    pub params: ParamArgs,
}

#[derive(Debug, Args)]
pub struct CheckArgs {
    /// The scene: a scene script (FILE.rhai) or a built-in scene name.
    #[arg(value_name = "SCENE")]
    pub scene: String,

    #[command(flatten)]
    pub params: ParamArgs,
}

#[derive(Debug, Args)]
pub struct BakeArgs {
    /// The scene: a scene script (FILE.rhai) or a built-in scene name.
    #[arg(value_name = "SCENE")]
    pub scene: String,

    /// The grid file to write (.npy); its sidecar is FILE.npy.json.
    #[arg(short = 'o', long = "output", value_name = "FILE.npy")]
    pub output: PathBuf,

    #[command(flatten)]
    pub grid: GridArgs,

    /// The box to sample [default: the shape's bounding box, padded by 10%].
    #[arg(long, value_name = "XMIN,YMIN,ZMIN,XMAX,YMAX,ZMAX", allow_hyphen_values = true)]
    pub bounds: Option<String>,

    #[command(flatten)]
    pub params: ParamArgs,
}

#[derive(Debug, Args)]
pub struct ImportArgs {
    /// The mesh: FILE.obj, FILE.stl or FILE.ply.
    #[arg(value_name = "MESH")]
    pub mesh: PathBuf,

    /// The grid file to write (.npy); its sidecar is FILE.npy.json.
    #[arg(short = 'o', long = "output", value_name = "FILE.npy")]
    pub output: PathBuf,

    #[command(flatten)]
    pub grid: GridArgs,

    /// Padding around the mesh's bounding box, as a fraction of its largest extent (0..=10).
    #[arg(long, value_name = "F", default_value_t = 0.1, allow_negative_numbers = true)]
    pub padding: f32,

    /// The most samples the grid may have [default: 2·512³ = 268435456, 1 GiB of float32].
    #[arg(long, value_name = "N")]
    pub max_grid_samples: Option<usize>,
}

/// Grid size options of `bake` and `import`.
#[derive(Debug, Args)]
pub struct GridArgs {
    /// Samples along the longest axis (2..=4096); the other axes get the same spacing.
    #[arg(long, value_name = "N")]
    pub resolution: usize,

    /// Print no progress bar and no summary.
    #[arg(short, long)]
    pub quiet: bool,
}

#[derive(Debug, Args)]
pub struct BenchArgs {
    /// The scenes to render, comma-separated built-in names or scene scripts [default: spheres,many,lattice,default].
    ///
    /// The four default scenes are the fixed benchmark set: (a) `spheres`, a
    /// sphere and a box; (b) `many`, 64 spheres; (c) `lattice`, 10,000
    /// primitives; (d) `default`, with shadows, AO and a reflection.
    #[arg(long, value_name = "SCENES", value_delimiter = ',')]
    pub scene: Vec<String>,

    /// Engines to compare, comma-separated [default: reference,program,packet].
    #[arg(long, value_name = "ENGINES", value_delimiter = ',', value_parser = ["reference", "program", "packet"])]
    pub engine: Vec<String>,

    /// March modes to compare, comma-separated [default: hart,relaxed].
    #[arg(long, value_name = "MODES", value_delimiter = ',', value_parser = ["hart", "relaxed"])]
    pub march: Vec<String>,

    /// Pruning settings to compare, comma-separated: on (the default) and off (every step evaluates the whole shape, the baseline of a renderer without pruning) [default: on].
    #[arg(long, value_name = "LIST", value_delimiter = ',', value_parser = ["on", "off"])]
    pub pruning: Vec<String>,

    /// Time depth-and-normal renders only (no shading, shadows or materials; the frames keep the depth and normals only, as the renders without it keep the colour only).
    #[arg(long)]
    pub geometry: bool,

    /// Replace each scene's camera by an orthographic view along -z that frames the shape's bounding box.
    #[arg(long)]
    pub ortho: bool,

    /// Skip the point-evaluation table.
    #[arg(long)]
    pub no_eval: bool,

    /// Image width in pixels.
    #[arg(long, value_name = "W", default_value_t = 1920)]
    pub width: u32,

    /// Image height in pixels.
    #[arg(long, value_name = "H", default_value_t = 1080)]
    pub height: u32,

    /// Supersampling: N x N stratified samples per pixel (1..=16).
    #[arg(long, value_name = "N", default_value_t = 1)]
    pub spp: u32,

    /// Worker threads (1..=1024) [default: all cores].
    #[arg(long, value_name = "N")]
    pub threads: Option<usize>,

    /// Supersample only edge pixels (with --spp > 1).
    #[arg(long)]
    pub adaptive: bool,

    /// Number of timed renders; the median is reported.
    #[arg(long, value_name = "K", default_value_t = 3)]
    pub repeat: u32,
}

/// Image size and sampling options of `render`.
#[derive(Debug, Args)]
pub struct ImageArgs {
    /// Image width in pixels (1..=16384).
    #[arg(long, value_name = "W", default_value_t = 1280)]
    pub width: u32,

    /// Image height in pixels (1..=16384).
    #[arg(long, value_name = "H", default_value_t = 720)]
    pub height: u32,

    /// Supersampling: N x N stratified samples per pixel (1..=16), so --spp 3 traces 9 rays a pixel.
    ///
    /// Each pixel is split into an N x N grid and one ray goes through the
    /// centre of each cell; the colour is their average. AOVs always come
    /// from the ray through the pixel centre.
    #[arg(long, value_name = "N", default_value_t = 1)]
    pub spp: u32,

    /// Worker threads (1..=1024) [default: all cores]. The image does not depend on it.
    #[arg(long, value_name = "N")]
    pub threads: Option<usize>,

    /// Supersample only pixels on edges (depth, normal or material discontinuities) when --spp > 1.
    #[arg(long)]
    pub adaptive: bool,
}
