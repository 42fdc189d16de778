//! # spheretrace-mesh
//!
//! Triangle meshes from distance fields: watertight, consistently wound
//! meshes of any [`Shape`], with sharp edges kept ([`Mode::Sharp`], dual
//! contouring) or a smooth surface net ([`Mode::Smooth`]), and writers for
//! binary STL, OBJ, binary PLY and glTF binary ([`write`]).
//!
//! The pipeline:
//!
//! 1. **Lattice.** The bounds are covered by cubic cells, `resolution` of
//!    them along the longest side ([`layout`]). The field is clipped to the
//!    bounds shrunk by half a cell (`max(D, box)`), so a solid that leaves
//!    the bounds is closed there, and every sample on the lattice's outer
//!    layer is outside.
//! 2. **Octree.** Blocks of 8³ cells are found by refining an octree from
//!    the whole lattice down, dropping every node whose interval bound
//!    ([`Shape::interval`], the Lipschitz bound where no tighter rule
//!    applies, which stays safe for fields with L > 1) proves it free of
//!    surface. Work grows with the surface area, not with the volume.
//! 3. **Samples.** Each remaining block's corners are evaluated in one
//!    batch by the compiled [`Program`] and its SIMD evaluator; cells whose
//!    corners differ in sign are the surface cells, kept in a sorted sparse
//!    list. A closure step adds any cell next to a sign-changing edge that
//!    the bounds dropped, so that every such edge has all four of its cells.
//! 4. **Vertices.** Each cell gets one vertex per surface patch through it
//!    ([`contour`]): in sharp mode the minimiser of the quadratic error
//!    function of the tangent planes at its edge crossings ([`qef`]), in
//!    smooth mode the mass point of the crossings, either way clamped to
//!    stay strictly inside its cell and pulled onto the surface by Newton
//!    steps that stay inside it. A vertex still more than a hundredth of a
//!    cell off the surface (a feature thinner than the cell) is tried again
//!    from the mass point and from each crossing, and the start that ends
//!    nearest the surface wins.
//! 5. **Faces.** One quad per sign-changing edge joins the vertices of its
//!    four cells, wound counter-clockwise seen from outside, and is split
//!    into two triangles along a diagonal that keeps both facing outwards.
//!
//! Why this and not an adaptive (octree-leaf) dual contouring: with one
//! vertex per patch on one uniform finest-level grid, the mesh is closed and
//! consistently wound by construction, with no cracks between levels and no
//! degenerate or flipped triangles; the octree does its job, skipping empty
//! and full space, before any vertex is placed. The cost is more triangles
//! on flat regions than a simplifying mesher would emit.
//!
//! Everything runs in parallel with rayon and the result does not depend on
//! the thread count: blocks, cells and quads are kept in a fixed order.
//! After the search, the field is evaluated in SIMD batches of the compiled
//! program ([`probe`]): the root searches on the edges, the Newton steps,
//! the normals (central differences) and the choice of each quad's
//! diagonal advance in lockstep over a few hundred points at a time.
//!
//! ```
//! use spheretrace_core::sphere;
//! use spheretrace_mesh::{mesh, MeshOptions, Mode, Topology};
//! use spheretrace_core::Aabb;
//! use glam::Vec3;
//!
//! let options = MeshOptions::new(Aabb::symmetric(Vec3::splat(1.2)), 32, Mode::Smooth);
//! let out = mesh(&sphere(1.0), &options, &spheretrace_field::no_progress).unwrap();
//! assert!(Topology::of(&out.mesh).is_watertight());
//! ```

pub mod contour;
pub mod probe;
pub mod qef;
pub mod sparse;
pub mod topology;
pub mod write;

use std::time::{Duration, Instant};

use glam::Vec3;
use rayon::prelude::*;
use spheretrace_core::{cuboid, intersection, Aabb, Program, Shape};

pub use topology::Topology;
pub use write::Format;

use crate::sparse::{Lattice, MAX_CELLS};

/// Cells along the longest side when none is asked for.
pub const DEFAULT_RESOLUTION: usize = 128;
/// The largest resolution.
pub const MAX_RESOLUTION: usize = 4096;

/// Where vertices go.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Mode {
    /// Dual contouring: sharp edges and corners stay sharp.
    #[default]
    Sharp,
    /// Surface nets: mass points of the crossings, projected onto the
    /// surface; for fields whose gradients are unreliable (strong twists,
    /// heavy blends), where the planes of sharp mode can spike.
    Smooth,
}

impl Mode {
    pub fn name(self) -> &'static str {
        match self {
            Mode::Sharp => "sharp",
            Mode::Smooth => "smooth",
        }
    }
}

/// What to mesh: the box, the cells along its longest side, the mode and
/// the worker threads (`None`: rayon's global pool).
#[derive(Clone, Copy, Debug)]
pub struct MeshOptions {
    pub bounds: Aabb,
    pub resolution: usize,
    pub mode: Mode,
    pub threads: Option<usize>,
}

impl MeshOptions {
    pub fn new(bounds: Aabb, resolution: usize, mode: Mode) -> MeshOptions {
        MeshOptions { bounds, resolution, mode, threads: None }
    }
}

/// An indexed triangle mesh; triangles are counter-clockwise seen from
/// outside.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct TriangleMesh {
    pub positions: Vec<Vec3>,
    /// Unit normals of the field at the vertices (zero where the gradient
    /// vanishes).
    pub normals: Vec<Vec3>,
    /// Linear RGB albedo of the vertices, when the shape has materials.
    pub colors: Option<Vec<Vec3>>,
    pub triangles: Vec<[u32; 3]>,
}

/// A mesh and what making it took.
#[derive(Clone, Debug)]
pub struct MeshOutput {
    pub mesh: TriangleMesh,
    pub stats: MeshStats,
}

/// Numbers about a run.
#[derive(Clone, Copy, Debug)]
pub struct MeshStats {
    /// The lattice's box (the requested bounds widened to whole cells).
    pub bounds: Aabb,
    pub cell_size: f32,
    pub cells: [u32; 3],
    pub search: sparse::Search,
    pub surface_cells: usize,
    /// Whether the solid reaches the bounds and was closed there.
    pub clipped: bool,
    pub phases: Phases,
    /// The whole run; what the phases leave is the vertex normals and
    /// colours.
    pub elapsed: Duration,
}

/// Time spent in the stages of [`mesh`].
#[derive(Clone, Copy, Debug, Default)]
pub struct Phases {
    /// Octree, block sampling and closure.
    pub search: Duration,
    /// Crossings, normals and vertex placement.
    pub vertices: Duration,
    /// Quads and their split into triangles.
    pub faces: Duration,
}

/// Why a mesh could not be made.
#[derive(Debug, thiserror::Error)]
pub enum MeshError {
    #[error("resolution {resolution} is out of range: must be in 1..={MAX_RESOLUTION}")]
    Resolution { resolution: usize },
    #[error(transparent)]
    Layout(#[from] spheretrace_field::FieldError),
    #[error("cannot start {threads} worker threads")]
    Threads {
        threads: usize,
        #[source]
        source: rayon::ThreadPoolBuildError,
    },
}

/// The lattice for `bounds` at `resolution` cells along the longest side:
/// [`spheretrace_field::grid_layout`]'s cubic cells (the same layout as a
/// baked grid with one more sample per side).
pub fn layout(bounds: Aabb, resolution: usize) -> Result<Lattice, MeshError> {
    if !(1..=MAX_RESOLUTION).contains(&resolution) {
        return Err(MeshError::Resolution { resolution });
    }
    let (b, dims) = spheretrace_field::grid_layout(bounds, resolution + 1)?;
    let cells = dims.map(|n| (n - 1) as u32);
    debug_assert!(cells.iter().all(|&n| n < MAX_CELLS));
    let h = b.size().max_element() / resolution as f32;
    Ok(Lattice { min: b.min, h, cells })
}

/// Meshes `shape` over `options.bounds`, calling `progress(done, total)`
/// while sampling blocks.
pub fn mesh(
    shape: &Shape,
    options: &MeshOptions,
    progress: &(impl Fn(usize, usize) + Sync),
) -> Result<MeshOutput, MeshError> {
    let lattice = layout(options.bounds, options.resolution)?;
    match options.threads {
        None => Ok(mesh_on(shape, &lattice, options.mode, progress)),
        Some(threads) => {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .map_err(|source| MeshError::Threads { threads, source })?;
            Ok(pool.install(|| mesh_on(shape, &lattice, options.mode, progress)))
        }
    }
}

/// The box the field is clipped to: the lattice shrunk by half a cell.
fn clip_box(lattice: &Lattice) -> Shape {
    let clip = Aabb::new(lattice.min, lattice.point(lattice.cells)).pad(-0.5 * lattice.h);
    cuboid(0.5 * clip.size()).translate_v(clip.center())
}

impl MeshStats {
    /// `shape` clipped as it was meshed: `max(D, box)`, with the box of
    /// the lattice shrunk by half a cell. The mesh approximates its surface.
    pub fn clipped(&self, shape: &Shape) -> Shape {
        let lattice = Lattice { min: self.bounds.min, h: self.cell_size, cells: self.cells };
        intersection([shape.clone(), clip_box(&lattice)])
    }
}

fn mesh_on(shape: &Shape, lattice: &Lattice, mode: Mode, progress: &(impl Fn(usize, usize) + Sync)) -> MeshOutput {
    let start = Instant::now();
    let box_shape = clip_box(lattice);
    let clipped_shape = intersection([shape.clone(), box_shape.clone()]);
    let program = Program::compile(&clipped_shape);
    let (cells, search) = sparse::surface_cells(&clipped_shape, &program, lattice, progress);
    let t_search = start.elapsed();
    let index: contour::CellIndex = cells.iter().enumerate().map(|(i, c)| (sparse::key(c.index), i as u32)).collect();
    let (positions, info) = contour::vertices(&program, lattice, &cells, &index, mode);
    let t_vertices = start.elapsed();
    let triangles = contour::triangles(&program, lattice, &cells, &index, &info, &positions, mode);
    let t_faces = start.elapsed();
    let delta = contour::GRADIENT_STEP * lattice.h;
    let normals =
        probe::gradients(&program, &positions, delta).into_iter().map(|(_, g)| g.normalize_or_zero()).collect();
    // Colours need the original shape's materials, and the clipping test
    // its distance.
    let colors = has_material(shape).then(|| {
        let samples: Vec<_> = positions.par_iter().map(|&p| shape.sample(p)).collect();
        samples
            .iter()
            .any(|s| s.material.is_some())
            .then(|| samples.iter().map(|s| s.material.unwrap_or_default().color).collect())
    });
    let unclipped = Program::compile(shape);
    let distance = probe::values(&unclipped, &positions);
    let box_program = Program::compile(&box_shape);
    let to_box = probe::values(&box_program, &positions);
    let clipped = distance.iter().zip(&to_box).any(|(&d, &b)| d < b - 0.01 * lattice.h);
    let mesh = TriangleMesh { positions, normals, colors: colors.flatten(), triangles };
    let stats = MeshStats {
        bounds: Aabb::new(lattice.min, lattice.point(lattice.cells)),
        cell_size: lattice.h,
        cells: lattice.cells,
        search,
        surface_cells: cells.len(),
        clipped,
        phases: Phases { search: t_search, vertices: t_vertices - t_search, faces: t_faces - t_vertices },
        elapsed: start.elapsed(),
    };
    MeshOutput { mesh, stats }
}

/// Whether any part of `shape` has a material.
fn has_material(shape: &Shape) -> bool {
    matches!(shape.node(), spheretrace_core::Node::Material { .. }) || shape.children().into_iter().any(has_material)
}
