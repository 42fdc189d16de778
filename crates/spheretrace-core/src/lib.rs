//! # spheretrace-core
//!
//! Signed distance fields for sphere tracing: primitives, CSG, transforms
//! and domain operations, with a reference evaluator, gradients, bounding
//! boxes, Lipschitz bounds and materials.
//!
//! Conventions: right-handed world, +y up; distances are negative inside,
//! positive outside, zero on the surface; angles are in degrees in
//! user-facing APIs; rotations are right-handed and chained calls apply in
//! reading order.
//!
//! ```
//! use spheretrace_core::{cuboid, sphere};
//! use glam::Vec3;
//!
//! let s = sphere(1.0).translate(2.0, 0.0, 0.0).rotate_z(90.0);
//! // The centre moved from +x to +y, so (0, 2, 0) is one radius deep.
//! assert!((s.distance(Vec3::new(0.0, 2.0, 0.0)) + 1.0).abs() < 1e-5);
//! let rounded = cuboid(Vec3::ONE) - sphere(1.2);
//! assert!(rounded.distance(Vec3::ZERO) > 0.0);
//! ```
//!
//! A [`Shape`] is a cheap-to-clone, immutable, `Send + Sync` handle: build
//! the tree once and evaluate it from every thread.

pub mod aabb;
pub mod catalog;
pub mod domain;
pub mod eval;
pub mod gradient;
pub mod grid;
pub mod interval;
pub mod material;
pub mod ops;
pub mod primitives;
pub mod program;
pub mod shape;
pub mod transform;

pub use aabb::Aabb;
pub use catalog::{Exactness, OpInfo};
pub use domain::Pattern;
pub use eval::Sample;
pub use glam;
pub use grid::{Grid, GridError, LipschitzEstimate};
pub use material::Material;
pub use ops::{difference, intersection, union};
pub use primitives::*;
pub use program::{Backend, Evaluator, Program};
pub use shape::{BoolOp, Node, Shape};
pub use transform::TransformError;
