//! Evaluators of a [`Program`]: one point at a time, or batches in
//! structure-of-arrays form, 8 lanes at a time.

use glam::Vec3;

use super::lanes::{self, Lane, LanePoint};
use super::{Instr, Program, LANES};
use crate::ops::{chamfer_min, smin};
use crate::shape::BoolOp;

/// Which compiled code runs batches.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Backend {
    /// The 8-lane loops compiled for the target's baseline (SSE2 on
    /// x86-64, NEON on aarch64).
    Portable,
    /// The same loops compiled with AVX2 and FMA enabled; x86-64 only,
    /// chosen at run time.
    Avx2,
}

impl Backend {
    /// The fastest backend this CPU supports.
    pub fn detect() -> Backend {
        if Backend::Avx2.is_available() {
            Backend::Avx2
        } else {
            Backend::Portable
        }
    }

    /// Whether this CPU can run the backend.
    pub fn is_available(self) -> bool {
        match self {
            Backend::Portable => true,
            #[cfg(target_arch = "x86_64")]
            Backend::Avx2 => is_x86_feature_detected!("avx2") && is_x86_feature_detected!("fma"),
            #[cfg(not(target_arch = "x86_64"))]
            Backend::Avx2 => false,
        }
    }

    /// Every backend this CPU supports.
    pub fn available() -> Vec<Backend> {
        [Backend::Portable, Backend::Avx2].into_iter().filter(|b| b.is_available()).collect()
    }

    /// A short lowercase name (`portable`, `avx2`).
    pub fn name(self) -> &'static str {
        match self {
            Backend::Portable => "portable",
            Backend::Avx2 => "avx2",
        }
    }
}

/// Per-thread scratch space for evaluating [`Program`]s: register files for
/// single points and for 8-lane chunks. Not shared: make one per thread
/// (it is cheap) and reuse it; it grows to fit the largest program seen.
#[derive(Clone, Debug)]
pub struct Evaluator {
    backend: Backend,
    points: Vec<Vec3>,
    values: Vec<f32>,
    lane_points: Vec<LanePoint>,
    lane_values: Vec<Lane>,
    /// Register files of batches, [`lanes::BLOCK`] chunks per register.
    block_points: Vec<LanePoint>,
    block_values: Vec<Lane>,
    evaluations: u64,
}

impl Default for Evaluator {
    fn default() -> Self {
        Evaluator::new()
    }
}

impl Evaluator {
    /// An evaluator using the fastest backend the CPU supports.
    pub fn new() -> Evaluator {
        Evaluator::with_backend(Backend::detect()).expect("the detected backend is available")
    }

    /// An evaluator using `backend`, or `None` if this CPU cannot run it.
    pub fn with_backend(backend: Backend) -> Option<Evaluator> {
        backend.is_available().then(|| Evaluator {
            backend,
            points: Vec::new(),
            values: Vec::new(),
            lane_points: Vec::new(),
            lane_values: Vec::new(),
            block_points: Vec::new(),
            block_values: Vec::new(),
            evaluations: 0,
        })
    }

    /// The backend running batches.
    pub fn backend(&self) -> Backend {
        self.backend
    }

    /// Points evaluated so far (single points and batch entries).
    pub fn evaluations(&self) -> u64 {
        self.evaluations
    }

    /// The program's distance at `p`.
    pub fn eval_point(&mut self, program: &Program, p: Vec3) -> f32 {
        self.evaluations += 1;
        if p.is_nan() {
            return f32::NAN;
        }
        let prog = &program.0;
        // A single primitive on the input point (most children of a
        // scene's top-level union): the loop's own formula, without the
        // register files.
        match prog.instrs[..] {
            [Instr::Prim { p: 0, ref prim, .. }] => return prim.distance(p),
            [Instr::PrimAt { p: 0, offset, ref prim, .. }] => return prim.distance(p + offset),
            _ => {}
        }
        if self.points.len() < prog.point_regs {
            self.points.resize(prog.point_regs, Vec3::ZERO);
        }
        if self.values.len() < prog.value_regs {
            self.values.resize(prog.value_regs, 0.0);
        }
        let (pts, vals) = (&mut self.points[..], &mut self.values[..]);
        pts[0] = p;
        for instr in &prog.instrs {
            match instr {
                Instr::Affine { dst, src, m } => pts[*dst as usize] = m.transform_point3(pts[*src as usize]),
                Instr::Mirror { dst, src, axes } => {
                    let mut q = pts[*src as usize];
                    for i in 0..3 {
                        if axes.test(i) {
                            q[i] = q[i].abs();
                        }
                    }
                    pts[*dst as usize] = q;
                }
                Instr::Elongate { dst, src, h } => {
                    let q = pts[*src as usize];
                    pts[*dst as usize] = q - q.clamp(-*h, *h);
                }
                Instr::Prim { dst, p, prim } => vals[*dst as usize] = prim.distance(pts[*p as usize]),
                Instr::PrimAt { dst, p, offset, prim } => {
                    vals[*dst as usize] = prim.distance(pts[*p as usize] + *offset)
                }
                Instr::MinPrimAt { dst, a, p, offset, prim } => {
                    let (a, b) = (vals[*a as usize], prim.distance(pts[*p as usize] + *offset));
                    vals[*dst as usize] = if b < a { b } else { a };
                }
                Instr::Const { dst, v } => vals[*dst as usize] = *v,
                Instr::Min { dst, a, b } => {
                    let (a, b) = (vals[*a as usize], vals[*b as usize]);
                    vals[*dst as usize] = if b < a { b } else { a };
                }
                Instr::Max { dst, a, b } => {
                    let (a, b) = (vals[*a as usize], vals[*b as usize]);
                    vals[*dst as usize] = if b > a { b } else { a };
                }
                Instr::Difference { dst, a, b } => {
                    let (a, b) = (vals[*a as usize], vals[*b as usize]);
                    vals[*dst as usize] = if -b > a { -b } else { a };
                }
                Instr::Smooth { op, dst, a, b, k } => {
                    let (a, b) = (vals[*a as usize], vals[*b as usize]);
                    vals[*dst as usize] = match op {
                        BoolOp::Union => smin(a, b, *k).0,
                        BoolOp::Intersection => -smin(-a, -b, *k).0,
                        BoolOp::Difference => -smin(-a, b, *k).0,
                    };
                }
                Instr::Chamfer { op, dst, a, b, k } => {
                    let (a, b) = (vals[*a as usize], vals[*b as usize]);
                    vals[*dst as usize] = match op {
                        BoolOp::Union => chamfer_min(a, b, *k),
                        BoolOp::Intersection => -chamfer_min(-a, -b, *k),
                        BoolOp::Difference => -chamfer_min(-a, b, *k),
                    };
                }
                Instr::Scale { dst, a, k } => vals[*dst as usize] = vals[*a as usize] * k,
                Instr::Offset { dst, a, k } => vals[*dst as usize] = vals[*a as usize] - k,
                Instr::Shell { dst, a, t } => vals[*dst as usize] = vals[*a as usize].abs() - t,
                Instr::Displace { dst, a, p, pattern, amplitude, frequency } => {
                    let q = pts[*p as usize];
                    vals[*dst as usize] = vals[*a as usize] + amplitude * pattern.value(q * *frequency);
                }
                Instr::Fallback { dst, p, shape } => vals[*dst as usize] = shape.distance(pts[*p as usize]),
            }
        }
        vals[prog.output as usize]
    }

    /// Makes room in the register files for `program`, so that
    /// [`Evaluator::eval_chunk`] need not grow them.
    pub fn reserve(&mut self, program: &Program) {
        let prog = &program.0;
        if self.lane_points.len() < prog.point_regs {
            self.lane_points.resize(prog.point_regs, [[0.0; LANES]; 3]);
        }
        if self.lane_values.len() < prog.value_regs {
            self.lane_values.resize(prog.value_regs, [0.0; LANES]);
        }
    }

    /// Evaluates one chunk of [`LANES`] points (`p = [x, y, z]` lanes) and
    /// returns the distances; the building block of packet marchers.
    ///
    /// It is always inlined and dispatches on nothing: the caller chooses
    /// the code it is compiled into, so a marcher compiled with
    /// `#[target_feature(enable = "avx2,fma")]` (after checking
    /// [`Backend::Avx2`] is available) runs it as AVX2 code, and an
    /// ordinary caller gets the portable code.
    #[inline(always)]
    pub fn eval_chunk(&mut self, program: &Program, p: [[f32; LANES]; 3]) -> [f32; LANES] {
        self.evaluations += LANES as u64;
        let prog = &program.0;
        if let Some(r) = lanes::run_single(&prog.instrs, &p) {
            return lanes::nan_where_nan(&p, r);
        }
        if self.lane_points.len() < prog.point_regs || self.lane_values.len() < prog.value_regs {
            self.reserve(program);
        }
        self.lane_points[0] = p;
        lanes::run_chunk(&prog.instrs, &mut self.lane_points, &mut self.lane_values);
        lanes::nan_where_nan(&p, self.lane_values[prog.output as usize])
    }

    /// Evaluates a batch in structure-of-arrays form:
    /// `out[i] = distance((x[i], y[i], z[i]))`, [`LANES`] points at a time.
    ///
    /// # Panics
    /// If the slices differ in length.
    pub fn eval_batch(&mut self, program: &Program, x: &[f32], y: &[f32], z: &[f32], out: &mut [f32]) {
        let n = out.len();
        assert!(x.len() == n && y.len() == n && z.len() == n, "eval_batch: slices differ in length");
        self.evaluations += n as u64;
        let prog = &program.0;
        let (np, nv) = (prog.point_regs * lanes::BLOCK, prog.value_regs * lanes::BLOCK);
        if self.block_points.len() < np {
            self.block_points.resize(np, [[0.0; LANES]; 3]);
        }
        if self.block_values.len() < nv {
            self.block_values.resize(nv, [0.0; LANES]);
        }
        let (pts, vals) = (&mut self.block_points[..], &mut self.block_values[..]);
        let output = prog.output as usize;
        match self.backend {
            Backend::Portable => lanes::run_all(&prog.instrs, output, (x, y, z), out, pts, vals),
            #[cfg(target_arch = "x86_64")]
            // SAFETY: an `Avx2` evaluator is only built when the CPU has
            // AVX2 and FMA (`Backend::is_available`).
            Backend::Avx2 => unsafe { lanes::run_avx2(&prog.instrs, output, (x, y, z), out, pts, vals) },
            #[cfg(not(target_arch = "x86_64"))]
            Backend::Avx2 => unreachable!("AVX2 evaluators are only built on x86-64"),
        }
    }
}
