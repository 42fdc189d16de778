//! Compiled evaluation: a shape tree flattened into a register program.
//!
//! The pipeline is `Shape` → [`Program::compile`] → [`Program`] →
//! [`Evaluator`]. The reference evaluator ([`Shape::distance`]) stays the
//! oracle; `tests/conformance.rs` runs one suite against it and against
//! every evaluator here.
//!
//! # Shared and per-thread
//!
//! * A [`Program`] is immutable and shared: an `Arc` inside, so cloning is
//!   cheap and one program serves every thread.
//! * An [`Evaluator`] holds the register file (scratch space) and is owned
//!   by one thread; make one per worker and reuse it across calls.
//!
//! # Instruction set
//!
//! Two register files: *point* registers `P[i]` (a 3-vector; `P[0]` is the
//! input point) and *value* registers `V[i]` (one float). Every instruction
//! reads registers written by earlier instructions and writes one register,
//! so a program is a straight line with no branches or loops, which is what
//! a GLSL emitter (one statement per instruction, `vec3`/`float` locals) or
//! a shader interpreter loop (a `switch` over [`Instr`] in a uniform
//! buffer) needs. The [`Instr`] variants and their formulas:
//!
//! | instruction | formula |
//! |---|---|
//! | `Affine { dst, src, m }` | `P[dst] = m · P[src]` (a constant affine map) |
//! | `Mirror { dst, src, axes }` | `P[dst] = P[src]` with flagged coordinates made `|·|` |
//! | `Elongate { dst, src, h }` | `P[dst] = P[src] - clamp(P[src], -h, h)` |
//! | `Prim { dst, p, prim }` | `V[dst] = prim(P[p])` |
//! | `PrimAt { dst, p, offset, prim }` | `V[dst] = prim(P[p] + offset)` (a translated primitive) |
//! | `MinPrimAt { dst, a, p, offset, prim }` | `V[dst] = min(V[a], prim(P[p] + offset))` (a union member, fused) |
//! | `Const { dst, v }` | `V[dst] = v` |
//! | `Min { dst, a, b }` | `V[dst] = V[b] < V[a] ? V[b] : V[a]` |
//! | `Max { dst, a, b }` | `V[dst] = V[b] > V[a] ? V[b] : V[a]` |
//! | `Difference { dst, a, b }` | `V[dst] = -V[b] > V[a] ? -V[b] : V[a]` |
//! | `Smooth { op, dst, a, b, k }` | polynomial smooth union / intersection / difference |
//! | `Chamfer { op, dst, a, b, k }` | hg_sdf chamfered union / intersection / difference |
//! | `Scale { dst, a, k }` | `V[dst] = k · V[a]` (the factor of a transform) |
//! | `Offset { dst, a, k }` | `V[dst] = V[a] - k` (round) |
//! | `Shell { dst, a, t }` | `V[dst] = |V[a]| - t` (onion) |
//! | `Displace { dst, a, p, pattern, amplitude, frequency }` | `V[dst] = V[a] + amplitude · pattern(frequency · P[p])` |
//! | `Fallback { dst, p, shape }` | `V[dst] = shape.distance(P[p])` by the reference evaluator |
//!
//! The compiler folds transforms into `Affine` constants (a chain of
//! transforms becomes one matrix and one `Scale`), evaluates a subtree that
//! appears several times (the same `Arc` node, see [`Shape::ptr_eq`]) at
//! the same point once, and reuses registers once their last reader has run,
//! so the register file stays small however large the tree is.
//!
//! Nodes whose evaluation loops over candidate cells (twist, bend,
//! repetition, polar copies) and grids become `Fallback` instructions: the
//! reference evaluator runs that subtree. Material tags are transparent:
//! programs compute distances only, and materials (needed only at hits) come
//! from the reference [`Shape::sample`].
//!
//! # Batches and SIMD
//!
//! [`Evaluator::eval_batch`] takes points in structure-of-arrays form
//! (`x[]`, `y[]`, `z[]` → `out[]`) and runs the program on chunks of
//! [`LANES`] = 8 points, each register an `[f32; 8]`, in loops LLVM
//! vectorises. On x86-64 the same code is also compiled with
//! `#[target_feature(enable = "avx2,fma")]` and chosen at run time when the
//! CPU has AVX2 ([`Backend::detect`]); users need no `target-cpu=native`.
//! Elsewhere (including aarch64, where the portable code compiles to NEON,
//! which is baseline there) the portable path runs.

mod compile;
mod eval;
mod lanes;

use std::sync::Arc;

use glam::{Affine3A, BVec3, Vec3};

use crate::domain::Pattern;
use crate::primitives::Primitive;
use crate::shape::{BoolOp, Shape};

pub use eval::{Backend, Evaluator};
pub(crate) use lanes::primitive_gradient;

/// The value of a [`Program::single_sphere`] program at eight points:
/// what [`Evaluator::eval_chunk`] gives for it, bit for bit (the same
/// code).
#[inline(always)]
pub fn sphere_lanes(offset: Vec3, radius: f32, p: &[[f32; LANES]; 3]) -> [f32; LANES] {
    lanes::sphere_at(radius, offset, p)
}

/// Points per SIMD chunk of a batch.
pub const LANES: usize = 8;

/// Index of a register (point or value, by the instruction's field).
pub type Reg = u32;

/// One instruction of a [`Program`]; see the [module docs](self) for the
/// formulas.
#[derive(Clone, Debug)]
pub enum Instr {
    Affine { dst: Reg, src: Reg, m: Affine3A },
    Mirror { dst: Reg, src: Reg, axes: BVec3 },
    Elongate { dst: Reg, src: Reg, h: Vec3 },
    Prim { dst: Reg, p: Reg, prim: Primitive },
    PrimAt { dst: Reg, p: Reg, offset: Vec3, prim: Primitive },
    MinPrimAt { dst: Reg, a: Reg, p: Reg, offset: Vec3, prim: Primitive },
    Const { dst: Reg, v: f32 },
    Min { dst: Reg, a: Reg, b: Reg },
    Max { dst: Reg, a: Reg, b: Reg },
    Difference { dst: Reg, a: Reg, b: Reg },
    Smooth { op: BoolOp, dst: Reg, a: Reg, b: Reg, k: f32 },
    Chamfer { op: BoolOp, dst: Reg, a: Reg, b: Reg, k: f32 },
    Scale { dst: Reg, a: Reg, k: f32 },
    Offset { dst: Reg, a: Reg, k: f32 },
    Shell { dst: Reg, a: Reg, t: f32 },
    Displace { dst: Reg, a: Reg, p: Reg, pattern: Pattern, amplitude: f32, frequency: f32 },
    Fallback { dst: Reg, p: Reg, shape: Shape },
}

#[derive(Debug)]
struct ProgramData {
    instrs: Vec<Instr>,
    point_regs: usize,
    value_regs: usize,
    output: Reg,
}

/// A compiled shape: shared, immutable and cheap to clone (see the
/// [module docs](self)).
#[derive(Clone, Debug)]
pub struct Program(Arc<ProgramData>);

impl Program {
    /// Compiles `shape` (its distance only; material tags are ignored).
    pub fn compile(shape: &Shape) -> Program {
        Program(Arc::new(compile::compile(shape)))
    }

    /// The instructions, in execution order.
    pub fn instructions(&self) -> &[Instr] {
        &self.0.instrs
    }

    /// `Some((offset, radius))` when the program is one sphere at an
    /// offset, `|p + offset| - radius`: a caller can evaluate it with
    /// [`sphere_lanes`] without the program's dispatch.
    pub fn single_sphere(&self) -> Option<(Vec3, f32)> {
        match &self.0.instrs[..] {
            [Instr::PrimAt { p: 0, offset, prim: Primitive::Sphere(s), .. }] => Some((*offset, s.radius)),
            _ => None,
        }
    }

    /// `Some((normal, offset))` when the program is one plane on the input
    /// point, `dot(p, normal) - offset` (with the operations of
    /// [`Evaluator::eval_chunk`]: `p.x·n.x + p.y·n.y + p.z·n.z - offset`).
    pub fn single_plane(&self) -> Option<(Vec3, f32)> {
        match &self.0.instrs[..] {
            [Instr::Prim { p: 0, prim: Primitive::Plane(pl), .. }] => Some((pl.normal, pl.offset)),
            _ => None,
        }
    }

    /// Number of point registers (at least 1: `P[0]` is the input).
    pub fn point_registers(&self) -> usize {
        self.0.point_regs
    }

    /// Number of value registers.
    pub fn value_registers(&self) -> usize {
        self.0.value_regs
    }

    /// The value register holding the result.
    pub fn output(&self) -> Reg {
        self.0.output
    }

    /// How many instructions call back into the reference evaluator.
    pub fn fallback_count(&self) -> usize {
        self.0.instrs.iter().filter(|i| matches!(i, Instr::Fallback { .. })).count()
    }
}

impl Shape {
    /// Compiles this shape into a [`Program`]; see [`crate::program`].
    pub fn compile(&self) -> Program {
        Program::compile(self)
    }
}
