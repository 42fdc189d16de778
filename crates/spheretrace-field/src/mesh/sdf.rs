//! The signed distance to a triangle mesh.

use glam::Vec3;
use spheretrace_core::{Aabb, Grid};

use super::bvh::Bvh;
use super::Mesh;
use crate::bake::{bake_fn, grid_layout, padded, Progress};
use crate::error::Result;
use crate::npy::Limits;

/// The signed distance field of a triangle mesh: `±|p − nearest point|`,
/// negative where the generalised winding number exceeds ½.
///
/// The magnitude is exact (nearest triangle through a BVH). The sign is
/// the generalised winding number `w(p) = Σ Ω_t(p) / 4π` (Jacobson et al.
/// 2013), evaluated with the hierarchical dipole approximation of Barill
/// et al. 2018: 1 inside a closed mesh, 0 outside, and for a mesh with
/// small holes still close to 1 or 0 away from the holes, so the sign stays
/// right where a ray-parity test would flip. For a closed mesh the field
/// is the exact signed distance (1-Lipschitz); across a large hole the
/// sign can switch where the distance is not zero, a jump no Lipschitz
/// bound covers.
///
/// Immutable and `Send + Sync`: build it once, query it from every thread.
#[derive(Clone, Debug)]
pub struct MeshSdf {
    bvh: Bvh,
    bounds: Aabb,
    triangles: usize,
}

impl MeshSdf {
    pub fn new(mesh: &Mesh) -> MeshSdf {
        MeshSdf { bvh: Bvh::new(&mesh.triangles), bounds: mesh.bounds(), triangles: mesh.triangles.len() }
    }

    /// The bounding box of the triangles.
    pub fn bounds(&self) -> Aabb {
        self.bounds
    }

    pub fn triangle_count(&self) -> usize {
        self.triangles
    }

    /// The exact distance to the nearest triangle.
    pub fn unsigned_distance(&self, p: Vec3) -> f32 {
        self.bvh.closest_squared(p).sqrt()
    }

    /// The generalised winding number (hierarchical approximation).
    pub fn winding_number(&self, p: Vec3) -> f32 {
        self.bvh.winding_number(p)
    }

    /// The generalised winding number summed over every triangle (slow;
    /// the oracle for [`MeshSdf::winding_number`]).
    pub fn winding_number_exact(&self, p: Vec3) -> f32 {
        self.bvh.winding_number_exact(p)
    }

    /// The signed distance at `p`.
    pub fn distance(&self, p: Vec3) -> f32 {
        let d = self.unsigned_distance(p);
        if self.winding_number(p) > 0.5 {
            -d
        } else {
            d
        }
    }
}

/// Bakes a mesh's signed distance to a grid with `resolution` samples along
/// the longest axis of its box padded by `padding` (a fraction of the
/// largest extent per side, e.g. [`crate::bake::DEFAULT_PADDING`]), in
/// parallel.
pub fn mesh_to_grid(
    mesh: &MeshSdf,
    resolution: usize,
    padding: f32,
    limits: &Limits,
    progress: &impl Progress,
) -> Result<Grid> {
    let (bounds, dims) = grid_layout(padded(mesh.bounds(), padding), resolution)?;
    bake_fn(|p| mesh.distance(p), bounds, dims, limits, progress)
}
