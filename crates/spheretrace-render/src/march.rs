//! Sphere tracing (§2 of the paper, Hart 1994): march a ray through a
//! distance field in steps of `D / L` until it comes within ε of a surface.
//!
//! ```text
//! ray(t) = o + t·d                      |d| = 1, equation (14)
//! t_{n+1} = t_n + D(ray(t_n)) / L        L = shape.lipschitz()
//! hit  when D(ray(t))/L < ε(t)           ε absolute or the pixel footprint
//! miss when t leaves the bounding box or passes max_distance
//! ```
//!
//! Because `D / L` never exceeds the distance to the nearest surface, a step
//! never crosses one. Decisions made here, each at its point in the code:
//!
//! * **Bounding box.** The march starts where the ray enters the shape's
//!   [`Aabb`](spheretrace_core::Aabb) and gives up where it leaves it; rays
//!   that miss the box cost no evaluation at all. Boxes may be infinite.
//!   Within the box, a ray looks only at the objects of the top-level union
//!   whose boxes it passes near ([`Field::restrict_to_segment`]).
//! * **Starting inside a solid.** [`InsideStart::MarchOut`] (primary rays)
//!   walks out of the solid and then traces on, so a camera inside a solid
//!   sees the scene with that solid clipped away, like a near plane, rather
//!   than a screen-filling surface. [`InsideStart::Hit`] reports a hit at the
//!   start instead (for rays where "inside" means "blocked").
//! * **Step limit.** A ray that runs out of steps is a grazing ray creeping
//!   along a surface. It counts as a hit when it is within
//!   [`GRAZING_FACTOR`]`·ε` of the surface (at pixel scale it *is* on the
//!   silhouette), otherwise as a miss ([`Outcome::Exhausted`]).
//! * **Refinement.** The ε test stops up to ε short of the surface (much
//!   more along a grazing ray). After a hit, [`refine`] moves the point onto
//!   the surface with safeguarded secant steps and, if one of them lands
//!   inside, a bracketed false-position search, so the reported depth is
//!   within `1e-5·max(1, t)` of the true surface for exact fields whatever ε
//!   was, and always on the outside of it.

use glam::{Vec3, Vec3A};
use spheretrace_core::program::{Evaluator, Program};
use spheretrace_core::{Aabb, Node, Sample, Shape};

use crate::camera::{Footprint, Ray};
use crate::scene::{Epsilon, MarchMode, NormalMethod};

/// A ray that runs out of steps within `GRAZING_FACTOR · ε` of a surface
/// counts as a hit.
pub const GRAZING_FACTOR: f32 = 4.0;

/// Relative tolerance of the refined hit distance: `REFINE_TOLERANCE ·
/// max(1, t)`.
pub const REFINE_TOLERANCE: f32 = 1e-5;

/// The over-relaxation factor ω of [`MarchMode::Relaxed`]. Keinert et
/// al. suggest 1.2 to 1.6. Measured on the built-in scenes at 96×54, 1.6
/// saved the most steps (about 10% on `default`) while 1.2 and 1.4 saved
/// fewer and changed which surface a silhouette near miss stops on; a
/// failed relaxed step costs one evaluation, so scenes of mostly head-on
/// rays (`spheres`) take more steps than plain tracing. (Auto-relaxation
/// from the slope of the last step, Bálint and Valasek 2018, rejected
/// fewer steps but moved silhouette near misses onto other surfaces.)
pub const RELAXATION: f32 = 1.6;

/// Most secant steps of the refinement.
const MAX_SECANT_STEPS: u32 = 16;
/// Most false-position steps once the surface is bracketed.
const MAX_BRACKET_STEPS: u32 = 24;
/// A secant step is at first at most this many sphere steps long, so that
/// it cannot leap across a thin wall that the sphere steps would have
/// found; the cap grows while the field proves linear along the ray.
const MAX_SECANT_STRETCH: f32 = 8.0;

/// The distance field as the marcher sees it: `D / L` (a lower bound of the
/// distance to the surface), with the bounding box and an evaluation
/// counter.
///
/// The [`Shape`] is shared by every thread; each thread owns its `Field`,
/// whose counter is its scratch state.
///
/// # Culling the top-level union
///
/// Scenes are usually a union of objects, and a point is near only a few of
/// them. When the root is a union (possibly under a material tag),
/// [`Field::distance`] evaluates the child whose bounding box is nearest
/// first and skips every child whose box is at least as far as the best
/// value so far: its true distance is at least its box distance, so
/// skipping it cannot raise the result above the true distance to the
/// union. For exact children the result equals the reference `min`
/// exactly; for bounds it may be larger than the reference value but is
/// still a bound. Each child's value is divided by its own Lipschitz bound
/// rather than the scene's, so one twisted or displaced object does not
/// shrink the steps everywhere. Normals use the culled field too (near a surface the
/// nearest child is never skipped); materials use the reference
/// [`Shape::sample`].
///
/// # Engines
///
/// [`Field::new`] evaluates distances with the reference interpreter;
/// [`Field::compiled`] with the [`Program`]s of a [`FieldPrograms`] (one
/// for the whole shape and one per child of the root union, so culling
/// works the same), through a per-thread [`Evaluator`] the field owns.
/// Programs agree with the reference within `1e-5·max(1, |d|)` (the
/// conformance suite of spheretrace-core checks it), and exactly for the
/// primitives, CSG and translations that make up most scenes.
#[derive(Debug)]
pub struct Field<'a> {
    shape: &'a Shape,
    /// Compiled programs, or `None` for the reference evaluator.
    programs: Option<&'a FieldPrograms>,
    /// Per-thread scratch of the programs.
    evaluator: Evaluator,
    inv_lipschitz: f32,
    bounds: Aabb,
    /// The root union's children with their boxes; empty when the root is
    /// not a union.
    children: Vec<CullChild<'a>>,
    /// The children [`Field::distance`] looks at: all of them, or those
    /// along the current segment.
    active: Vec<CullChild<'a>>,
    /// Whether the root is a union worth culling.
    culling: bool,
    /// Scratch: the active children's squared box distances at the current
    /// point.
    box_distances: Vec<f32>,
    /// Scratch: the active child that decided the last culled distance.
    winner: usize,
    evaluations: u64,
}

impl<'a> Field<'a> {
    /// Wraps `shape`. A Lipschitz bound that is not finite and positive is
    /// treated as 1 (the renderer rejects such shapes before getting here).
    pub fn new(shape: &'a Shape) -> Field<'a> {
        Field::build(shape, None)
    }

    /// Wraps `shape`, evaluating distances with `programs`, which must have
    /// been compiled from this same shape ([`FieldPrograms::compile`]).
    pub fn compiled(shape: &'a Shape, programs: &'a FieldPrograms) -> Field<'a> {
        Field::build(shape, Some(programs))
    }

    fn build(shape: &'a Shape, programs: Option<&'a FieldPrograms>) -> Field<'a> {
        let l = shape.lipschitz();
        let inv_lipschitz = if l.is_finite() && l > 0.0 { 1.0 / l } else { 1.0 };
        let children: Vec<CullChild<'a>> = culled_children(shape)
            .iter()
            .enumerate()
            .map(|(index, c)| {
                let b = c.bounds();
                let l = c.lipschitz();
                let inv_lipschitz = if l.is_finite() && l > 0.0 { 1.0 / l } else { 1.0 };
                CullChild { min: b.min.into(), max: b.max.into(), inv_lipschitz, shape: c, index }
            })
            .collect();
        if let Some(p) = programs {
            assert_eq!(p.children.len(), children.len(), "FieldPrograms compiled from another shape");
        }
        let box_distances = vec![0.0; children.len()];
        Field {
            shape,
            programs,
            evaluator: Evaluator::new(),
            inv_lipschitz,
            bounds: shape.bounds(),
            active: children.clone(),
            culling: !children.is_empty(),
            children,
            box_distances,
            winner: 0,
            evaluations: 0,
        }
    }

    pub fn shape(&self) -> &'a Shape {
        self.shape
    }

    /// The shape's bounding box.
    pub fn bounds(&self) -> Aabb {
        self.bounds
    }

    /// `D(p) / L`: never larger than the distance from `p` to the surface
    /// (with the top-level union culled, see the type's docs), or, while
    /// [restricted](Field::restrict_to_segment), to the surface of the
    /// children that the segment can reach.
    #[inline]
    pub fn distance(&mut self, p: Vec3) -> f32 {
        self.evaluations += 1;
        if !self.culling {
            let d = match self.programs.and_then(|progs| progs.root.as_ref()) {
                Some(root) => self.evaluator.eval_point(root, p),
                None => self.shape.distance(p),
            };
            return d * self.inv_lipschitz;
        }
        // Box distances are true distances; compare them (squared, to save
        // the square roots) with D/L.
        let q = Vec3A::from(p);
        let mut first = usize::MAX;
        let mut first_d2 = f32::INFINITY;
        for (i, c) in self.active.iter().enumerate() {
            let d = (c.min - q).max(q - c.max).max(Vec3A::ZERO);
            let d2 = d.length_squared();
            self.box_distances[i] = d2;
            if d2 < first_d2 || first == usize::MAX {
                (first, first_d2) = (i, d2);
            }
        }
        let Some(c) = self.active.get(first) else {
            return f32::INFINITY;
        };
        let mut best = c.distance(self.programs, &mut self.evaluator, p);
        let mut winner = first;
        for (i, c) in self.active.iter().enumerate() {
            if i != first && best > 0.0 && self.box_distances[i] < best * best {
                let d = c.distance(self.programs, &mut self.evaluator, p);
                if d < best {
                    (best, winner) = (d, i);
                }
            }
        }
        self.winner = winner;
        best
    }

    /// Restricts [`Field::distance`] to the children of the root union
    /// whose boxes, grown by `pad`, meet the segment `ray(t0..=t1)`, until
    /// [`Field::unrestrict`].
    ///
    /// The restricted value is only meaningful on that segment: there it is
    /// still a safe step, since the segment never enters the boxes of the
    /// children left out and so cannot cross their surfaces, and it is the
    /// full field wherever that is below `pad`, so the ε test (and the
    /// penumbra test of soft shadows, with `pad = t1/k`) sees every surface
    /// it would have seen. Rays pay only for the objects along them.
    pub fn restrict_to_segment(&mut self, ray: &Ray, t0: f32, t1: f32, pad: f32) {
        if !self.culling {
            return;
        }
        self.active.clear();
        let pad = Vec3A::splat(pad.max(0.0));
        for c in &self.children {
            let b = Aabb::new((c.min - pad).into(), (c.max + pad).into());
            if let Some((b0, b1)) = b.ray_interval(ray.origin, ray.dir) {
                if b0 <= t1 && b1 >= t0 {
                    self.active.push(c.clone());
                }
            }
        }
    }

    /// Lifts [`Field::restrict_to_segment`].
    pub fn unrestrict(&mut self) {
        if self.culling && self.active.len() != self.children.len() {
            self.active.clone_from(&self.children);
        }
    }

    /// The raw field value and material at `p` (one evaluation).
    pub fn sample(&mut self, p: Vec3) -> Sample {
        self.evaluations += 1;
        self.shape.sample(p)
    }

    /// The unit normal at `p` by `method`, or zero where the gradient
    /// vanishes.
    ///
    /// Central differences follow the tree ([`Shape::gradient`]): the
    /// deciding member of the root union, then the chain rule through CSG,
    /// blends and affine maps, with six evaluations of the primitive (or
    /// subtree) that decides the distance; sampled grids use their smooth
    /// interpolated gradient, so their cells do not show as facets. The
    /// tetrahedron method differentiates the culled field as a whole.
    pub fn normal(&mut self, p: Vec3, method: NormalMethod) -> Vec3 {
        let g = match method {
            NormalMethod::Central { delta } => {
                let mut target = self.shape;
                if self.culling {
                    self.distance(p);
                    if let Some(c) = self.active.get(self.winner) {
                        target = c.shape;
                    }
                }
                self.evaluations += 6;
                target.gradient(p, delta)
            }
            NormalMethod::Tetrahedron { delta } => {
                const K: [Vec3; 4] = [
                    Vec3::new(1.0, -1.0, -1.0),
                    Vec3::new(-1.0, -1.0, 1.0),
                    Vec3::new(-1.0, 1.0, -1.0),
                    Vec3::new(1.0, 1.0, 1.0),
                ];
                K.iter().map(|&k| k * self.distance(p + k * delta)).sum()
            }
        };
        g.normalize_or_zero()
    }

    /// Field evaluations so far.
    pub fn evaluations(&self) -> u64 {
        self.evaluations
    }
}

/// A child of the root union with its bounding box, for culling.
#[derive(Clone, Debug)]
struct CullChild<'a> {
    min: Vec3A,
    max: Vec3A,
    /// `1 / L` of this child alone: `min_i D_i/L_i` is a bound of the
    /// union, so a twisted or displaced object slows the march only near
    /// itself, not across the whole scene.
    inv_lipschitz: f32,
    shape: &'a Shape,
    /// Position among the root union's children (and their programs).
    index: usize,
}

impl CullChild<'_> {
    /// `D_i(p) / L_i` by the reference evaluator or the child's program.
    #[inline]
    fn distance(&self, programs: Option<&FieldPrograms>, evaluator: &mut Evaluator, p: Vec3) -> f32 {
        let d = match programs {
            Some(progs) => evaluator.eval_point(&progs.children[self.index], p),
            None => self.shape.distance(p),
        };
        d * self.inv_lipschitz
    }
}

/// The children of the root union (under any material tags) that
/// [`Field`] culls; empty when the root is not a union of several.
fn culled_children(shape: &Shape) -> &[Shape] {
    let mut root = shape;
    while let Node::Material { shape, .. } = root.node() {
        root = shape;
    }
    match root.node() {
        Node::Union(v) if v.len() > 1 => v,
        _ => &[],
    }
}

/// The compiled form of a shape for [`Field::compiled`]: a [`Program`] of
/// the whole shape and one per child of the root union. Compile once per
/// render and share it across threads (programs are `Arc`s inside); each
/// thread's [`Field`] brings its own [`Evaluator`].
#[derive(Clone, Debug)]
pub struct FieldPrograms {
    /// The whole shape; `None` when the root union is culled (then only
    /// the children's programs run).
    root: Option<Program>,
    children: Vec<Program>,
}

impl FieldPrograms {
    pub fn compile(shape: &Shape) -> FieldPrograms {
        let children = culled_children(shape).iter().map(Program::compile).collect::<Vec<_>>();
        let root = children.is_empty().then(|| Program::compile(shape));
        FieldPrograms { root, children }
    }
}

/// What to do when the ray starts inside a solid.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum InsideStart {
    /// Report a hit at the start of the ray (`t = t_min`), unrefined.
    Hit,
    /// Walk out of the solid (steps of `max(|D|/L, ε)`) and trace on from
    /// there; the exit surface itself is not a hit.
    MarchOut,
}

/// Settings of one march.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MarchParams {
    pub max_steps: u32,
    pub max_distance: f32,
    pub epsilon: Epsilon,
    /// The pixel footprint, for [`Epsilon::PixelFootprint`].
    pub footprint: Footprint,
    /// The march starts at `t_min` (or the box entry, if later).
    pub t_min: f32,
    pub inside: InsideStart,
    /// Plain or over-relaxed steps (outside solids; walking out of one is
    /// always plain).
    pub mode: MarchMode,
}

impl MarchParams {
    /// The hit threshold ε at distance `t`.
    #[inline]
    pub fn epsilon_at(&self, t: f32) -> f32 {
        match self.epsilon {
            Epsilon::Absolute(e) => e,
            Epsilon::PixelFootprint { factor, min } => (factor * self.footprint.at(t)).max(min),
        }
    }
}

/// How a march ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Outcome {
    /// Within ε of a surface (or started inside with [`InsideStart::Hit`]).
    Hit,
    /// Left the bounding box or passed `max_distance` (or missed the box).
    Miss,
    /// Ran out of steps away from any surface; treated as a miss.
    Exhausted,
}

/// The result of [`march`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct March {
    pub outcome: Outcome,
    /// The refined hit distance for a hit; where the march stopped
    /// otherwise.
    pub t: f32,
    /// Sphere-tracing steps (field evaluations of the march proper, not
    /// counting the refinement).
    pub steps: u32,
    /// The ray's origin was inside a solid.
    pub started_inside: bool,
}

impl March {
    pub fn is_hit(&self) -> bool {
        self.outcome == Outcome::Hit
    }
}

/// Sphere-traces `ray` through `field`. See the module docs for the
/// decisions taken at the box, inside the solid, at the step limit and
/// after the hit.
pub fn march(field: &mut Field<'_>, ray: &Ray, params: &MarchParams) -> March {
    let Some((box_in, box_out)) = field.bounds().ray_interval(ray.origin, ray.dir) else {
        return March { outcome: Outcome::Miss, t: f32::INFINITY, steps: 0, started_inside: false };
    };
    let t_start = box_in.max(params.t_min);
    let t_end = box_out.min(params.max_distance);
    // (NaN bounds fail the comparison and count as a miss too.)
    if t_start.partial_cmp(&t_end).is_none_or(|o| o.is_gt()) || params.max_steps == 0 {
        return March { outcome: Outcome::Miss, t: f32::INFINITY, steps: 0, started_inside: false };
    }
    // Only the objects within the widest ε of the ray matter to it (a
    // grazing ray's final test uses GRAZING_FACTOR·ε).
    let pad = GRAZING_FACTOR * params.epsilon_at(t_end).min(1e6);
    field.restrict_to_segment(ray, t_start, t_end, pad);
    let m = march_segment(field, ray, params, box_in, t_start, t_end);
    field.unrestrict();
    m
}

/// The march proper, on `[t_start, t_end]` (`box_in` is the entry of the
/// shape's box, possibly before `t_min`).
fn march_segment(
    field: &mut Field<'_>,
    ray: &Ray,
    params: &MarchParams,
    box_in: f32,
    t_start: f32,
    t_end: f32,
) -> March {
    let stop = |outcome, t, steps, started_inside| March { outcome, t, steps, started_inside };

    let mut t = t_start;
    let mut d = field.distance(ray.at(t));
    let mut steps = 1u32;
    // A negative value at the box entry (rather than at the origin) is a
    // surface lying on the box face: an ordinary hit, handled below.
    let started_inside = d < 0.0 && box_in <= params.t_min;
    if started_inside {
        match params.inside {
            InsideStart::Hit => return stop(Outcome::Hit, t, steps, true),
            InsideStart::MarchOut => loop {
                // Inside, |D|/L is still a lower bound of the distance to the
                // exit surface; at least ε per step so that we get clear of
                // it instead of stopping on it.
                let eps = params.epsilon_at(t);
                if d >= eps {
                    break;
                }
                if steps >= params.max_steps {
                    return stop(Outcome::Exhausted, t, steps, true);
                }
                t += d.abs().max(eps);
                if t > t_end {
                    return stop(Outcome::Miss, t, steps, true);
                }
                d = field.distance(ray.at(t));
                steps += 1;
            },
        }
    }

    let mut prev = (f32::NAN, f32::NAN);
    let mut omega = if params.mode == MarchMode::Relaxed { RELAXATION } else { 1.0 };
    // Length of the step that led to `t`.
    let mut step = 0.0f32;
    loop {
        // Keinert et al.: the relaxed step was safe if the unbounding
        // spheres at the previous point and this one overlap (and this one
        // is outside); otherwise it may have jumped a surface, so go back
        // to the plain step from the previous point and stay plain. No
        // test is made at the rejected point.
        if omega > 1.0 && step > 0.0 && (d < 0.0 || d + prev.1 < step) {
            omega = 1.0;
            t = prev.0 + prev.1;
            d = field.distance(ray.at(t));
            steps += 1;
        }
        let eps = params.epsilon_at(t);
        if d < eps {
            let t = refine(field, ray, prev, (t, d));
            return stop(Outcome::Hit, t, steps, started_inside);
        }
        if steps >= params.max_steps {
            break;
        }
        prev = (t, d);
        // A relaxed step past the end of the segment could skip a surface
        // before it that the overlap test never sees: step plainly there.
        let relaxed = omega > 1.0 && t + omega * d <= t_end;
        step = if relaxed { omega * d } else { d };
        t += step;
        if t > t_end {
            return stop(Outcome::Miss, t, steps, started_inside);
        }
        d = field.distance(ray.at(t));
        steps += 1;
    }
    // Out of steps: a grazing ray. Near the surface it is on the silhouette
    // at pixel scale, so keep it (refinement finds the surface if the ray
    // does cross it, and otherwise keeps the closest point); far from it,
    // it is more honest to show the background than an arbitrary point.
    if d < GRAZING_FACTOR * params.epsilon_at(t) {
        let t = refine(field, ray, prev, (t, d));
        stop(Outcome::Hit, t, steps, started_inside)
    } else {
        stop(Outcome::Exhausted, t, steps, started_inside)
    }
}

/// Moves a hit found at `cur = (t, D/L)` onto the surface along the ray and
/// returns the refined `t`. `prev` is the previous sample of the march
/// (NaN when the hit came at the first one), used for the first secant
/// slope.
///
/// Secant steps `s = -f / f'` estimate the remaining distance to the
/// surface, with `f'` from the last two samples. Each step is at least a
/// sphere step `f` (which is safe and always progress) and at most
/// [`MAX_SECANT_STRETCH`] of them, a cap that grows while the field falls
/// as linearly as predicted (grazing rays over flat surfaces). A step that lands inside (`f < 0`)
/// brackets the surface, and false position (Illinois) narrows the bracket
/// to the tolerance; the outside end is returned, so the point never lies
/// past the surface. A step that does not reduce `f` means the ray passes
/// the surface without crossing it (a near miss within ε); the closest
/// point found is kept.
pub fn refine(field: &mut Field<'_>, ray: &Ray, prev: (f32, f32), cur: (f32, f32)) -> f32 {
    let (mut tp, mut fp) = prev;
    let (mut ta, mut fa) = cur;
    let tol = REFINE_TOLERANCE * ta.abs().max(1.0);
    if fa < 0.0 {
        // Only possible for a surface on the box face at the first sample,
        // or through rounding: there is no outside sample to bracket with.
        return ta;
    }
    let mut stretch = MAX_SECANT_STRETCH;
    for _ in 0..MAX_SECANT_STEPS {
        if fa == 0.0 {
            return ta;
        }
        let slope = (fa - fp) / (ta - tp);
        // NaN (no previous sample) or a rising field: plain sphere step.
        let s = if slope < 0.0 { -fa / slope } else { fa };
        let s = s.clamp(fa, stretch * fa);
        if s < tol {
            return ta;
        }
        let tn = ta + s;
        let fnew = field.distance(ray.at(tn));
        if fnew < 0.0 {
            return bracket(field, ray, (ta, fa), (tn, fnew), tol);
        }
        if fnew >= fa {
            return ta;
        }
        // Where the field fell along the ray as the slope predicted, it is
        // locally linear (a grazing ray over a flat surface) and a longer
        // step is as safe as the last one: let the cap grow. Otherwise
        // start again from the short cap.
        let predicted = -slope * s;
        let linear = slope < 0.0 && ((fa - fnew) - predicted).abs() <= 0.1 * predicted;
        stretch = if linear { (4.0 * stretch).min(1e4) } else { MAX_SECANT_STRETCH };
        (tp, fp) = (ta, fa);
        (ta, fa) = (tn, fnew);
    }
    ta
}

/// Illinois false position on `[a, b]` with `f(a) >= 0 > f(b)`, until the
/// bracket is narrower than `tol`; returns the outside end.
fn bracket(field: &mut Field<'_>, ray: &Ray, a: (f32, f32), b: (f32, f32), tol: f32) -> f32 {
    let ((mut ta, mut fa), (mut tb, mut fb)) = (a, b);
    let mut last_side = 0i8;
    for _ in 0..MAX_BRACKET_STEPS {
        if tb - ta <= tol {
            break;
        }
        let tm = (ta * fb - tb * fa) / (fb - fa);
        // Fall back to bisection when false position degenerates.
        let tm = if tm > ta && tm < tb { tm } else { 0.5 * (ta + tb) };
        let fm = field.distance(ray.at(tm));
        if fm < 0.0 {
            (tb, fb) = (tm, fm);
            if last_side == -1 {
                fa *= 0.5;
            }
            last_side = -1;
        } else {
            (ta, fa) = (tm, fm);
            if fm == 0.0 {
                break;
            }
            if last_side == 1 {
                fb *= 0.5;
            }
            last_side = 1;
        }
    }
    ta
}

#[cfg(test)]
mod tests {
    use super::*;
    use spheretrace_core::{plane, sphere};

    fn params(eps: f32) -> MarchParams {
        MarchParams {
            max_steps: 256,
            max_distance: 100.0,
            epsilon: Epsilon::Absolute(eps),
            footprint: Footprint::ZERO,
            t_min: 0.0,
            inside: InsideStart::MarchOut,
            mode: MarchMode::Hart,
        }
    }

    #[test]
    fn head_on_sphere_hit_is_refined() {
        let s = sphere(1.0);
        let mut f = Field::new(&s);
        let ray = Ray { origin: Vec3::new(0.0, 0.0, 5.0), dir: Vec3::NEG_Z };
        for eps in [1e-4, 1e-2, 0.1, 0.5] {
            let m = march(&mut f, &ray, &params(eps));
            assert!(m.is_hit());
            assert!((m.t - 4.0).abs() < 4e-5, "eps {eps}: t = {}", m.t);
            assert!(m.t <= 4.0 + 1e-6);
        }
    }

    #[test]
    fn inside_start_marches_out_or_hits() {
        let s = sphere(1.0) | sphere(1.0).translate(0.0, 0.0, -5.0);
        let mut f = Field::new(&s);
        let ray = Ray { origin: Vec3::ZERO, dir: Vec3::NEG_Z };
        let m = march(&mut f, &ray, &params(1e-4));
        assert!(m.is_hit() && m.started_inside);
        assert!((m.t - 4.0).abs() < 1e-4, "{}", m.t);
        let m = march(&mut f, &ray, &MarchParams { inside: InsideStart::Hit, ..params(1e-4) });
        assert!(m.is_hit() && m.t == 0.0);
    }

    #[test]
    fn box_miss_costs_nothing() {
        let s = sphere(1.0);
        let mut f = Field::new(&s);
        let ray = Ray { origin: Vec3::new(0.0, 3.0, 5.0), dir: Vec3::NEG_Z };
        let m = march(&mut f, &ray, &params(1e-4));
        assert_eq!((m.outcome, m.steps, f.evaluations()), (Outcome::Miss, 0, 0));
    }

    #[test]
    fn grazing_plane_terminates() {
        let s = plane(Vec3::Y, 0.0);
        let mut f = Field::new(&s);
        let ray = Ray { origin: Vec3::new(0.0, 1.0, 0.0), dir: Vec3::new(1.0, -1e-3, 0.0).normalize() };
        let m = march(&mut f, &ray, &MarchParams { max_distance: 1e4, ..params(1e-4) });
        // Analytic hit at t ≈ 1000 (|d| ≈ 1): a hit, exhausted or not.
        if m.is_hit() {
            assert!((m.t - 1000.0005).abs() < 0.02, "{}", m.t);
        }
        assert!(m.steps <= 256);
    }
}
