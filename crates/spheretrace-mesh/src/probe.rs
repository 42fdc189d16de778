//! Batched evaluation for the stages after the search: the compiled
//! program's values and central-difference gradients at many points at a
//! time, through [`Evaluator::eval_batch`] (SIMD lanes) instead of one
//! point after another.

use glam::Vec3;
use rayon::prelude::*;
use spheretrace_core::{Evaluator, Program};

/// Points per parallel task: enough to fill the SIMD batches, few enough to
/// spread the work over the threads.
pub const CHUNK: usize = 2048;

/// One worker's buffers.
pub struct Probe {
    eval: Evaluator,
    x: Vec<f32>,
    y: Vec<f32>,
    z: Vec<f32>,
    d: Vec<f32>,
}

impl Default for Probe {
    fn default() -> Probe {
        Probe::new()
    }
}

/// The six offsets of a central difference, `±delta` along x, y and z.
fn offsets(delta: f32) -> [Vec3; 6] {
    [Vec3::X, Vec3::NEG_X, Vec3::Y, Vec3::NEG_Y, Vec3::Z, Vec3::NEG_Z].map(|v| v * delta)
}

impl Probe {
    pub fn new() -> Probe {
        Probe { eval: Evaluator::new(), x: Vec::new(), y: Vec::new(), z: Vec::new(), d: Vec::new() }
    }

    fn run(&mut self, program: &Program, points: impl Iterator<Item = Vec3>) -> &[f32] {
        self.x.clear();
        self.y.clear();
        self.z.clear();
        for p in points {
            self.x.push(p.x);
            self.y.push(p.y);
            self.z.push(p.z);
        }
        self.d.clear();
        self.d.resize(self.x.len(), 0.0);
        self.eval.eval_batch(program, &self.x, &self.y, &self.z, &mut self.d);
        &self.d
    }

    /// `D(p)` at each point.
    pub fn values(&mut self, program: &Program, points: impl Iterator<Item = Vec3>) -> &[f32] {
        self.run(program, points)
    }

    /// `(D(p), ∇D(p))` at each point of `points` (an iterator that can be
    /// walked twice), the gradient by central differences with step
    /// `delta`: seven samples a point.
    pub fn values_and_gradients<I>(&mut self, program: &Program, points: I, delta: f32, out: &mut Vec<(f32, Vec3)>)
    where
        I: Iterator<Item = Vec3> + Clone,
    {
        let off = offsets(delta);
        let all = points.clone().flat_map(|p| std::iter::once(p).chain(off.iter().map(move |&o| p + o)));
        let d = self.run(program, all);
        let inv = 0.5 / delta;
        out.clear();
        out.extend(d.chunks_exact(7).map(|s| (s[0], Vec3::new(s[1] - s[2], s[3] - s[4], s[5] - s[6]) * inv)));
    }
}

/// [`Probe::values_and_gradients`] of every point, in parallel; the result
/// is the same for any thread count.
pub fn gradients(program: &Program, points: &[Vec3], delta: f32) -> Vec<(f32, Vec3)> {
    points
        .par_chunks(CHUNK)
        .map_init(Probe::new, |probe, chunk| {
            let mut out = Vec::with_capacity(chunk.len());
            probe.values_and_gradients(program, chunk.iter().copied(), delta, &mut out);
            out
        })
        .flatten_iter()
        .collect()
}

/// [`Probe::values`] of every point, in parallel.
pub fn values(program: &Program, points: &[Vec3]) -> Vec<f32> {
    points
        .par_chunks(CHUNK)
        .map_init(Probe::new, |probe, chunk| probe.values(program, chunk.iter().copied()).to_vec())
        .flatten_iter()
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use spheretrace_core::sphere;

    #[test]
    fn gradients_of_a_sphere_point_outwards() {
        let program = Program::compile(&sphere(1.0));
        let pts: Vec<Vec3> = (0..100).map(|i| Vec3::new(1.0 + i as f32 * 0.01, 0.3, -0.2)).collect();
        for (p, (d, g)) in pts.iter().zip(gradients(&program, &pts, 1e-3)) {
            assert!((d - (p.length() - 1.0)).abs() < 1e-6);
            assert!((g - p.normalize()).length() < 1e-3, "{g} at {p}");
        }
    }
}
