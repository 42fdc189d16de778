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
//!   [`Aabb`] and gives up where it leaves it; rays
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
//!   more along a grazing ray). After a hit, the point moves onto the
//!   surface with safeguarded secant steps and, if one of them lands
//!   inside, a bracketed false-position search, so the reported depth is
//!   within `1e-5·max(1, t)` of the true surface for exact fields whatever ε
//!   was, and always on the outside of it ([`refine`]).
//!
//! The decisions live in one resumable state machine, [`Tracer`]: it asks
//! for the field at some `t` and is fed the value, until it is done.
//! [`march`] drives it one ray at a time; the packet marcher
//! ([`crate::packet`]) drives eight at once with SIMD evaluations. Both
//! therefore take the same steps wherever they see the same field values.

use std::borrow::Cow;

use glam::{Vec3, Vec3A};
use rayon::prelude::*;
use spheretrace_core::primitives::{Plane, Primitive};
use spheretrace_core::program::{Evaluator, Program};
use spheretrace_core::{Aabb, Material, Node, Shape};

use crate::bvh::Bvh;
use crate::camera::{Footprint, Ray};
use crate::child::{as_plane, child_meets_segment, fixed_material, segment_meets_box, Child, ChildBound};
use crate::cull::{self, ChildLanes};
use crate::scene::{Epsilon, MarchMode, NormalMethod};

/// A ray that runs out of steps within `GRAZING_FACTOR · ε` of a surface
/// counts as a hit. (Of the surfaces kept for its segment: a translated
/// primitive that an interval bound keeps at least ε from the whole
/// segment is left out of its march, see [`MarchParams::near`].)
pub const GRAZING_FACTOR: f32 = 4.0;

/// Relative tolerance of the refined hit distance: `REFINE_TOLERANCE ·
/// max(1, t)`.
pub const REFINE_TOLERANCE: f32 = 1e-5;

/// The over-relaxation factor ω of [`MarchMode::Relaxed`] (Keinert et al.
/// suggest 1.2 to 1.6). A rejected relaxed step falls back to the plain
/// step from the last safe point, and the excess `ω - 1` is multiplied by
/// [`RELAXATION_BACKOFF`]; below 1.05 the march steps plainly until the
/// field rises again (the ray has passed its closest approach to a
/// surface), when ω starts again from here. Every relaxed step is checked
/// on its own, so none of this affects safety.
///
/// Measured on the default scene (mean steps per primary ray, Hart 18.6 at
/// 480×270 and 23.2 at 1920×1080): ω = 1.7 with back-off 0.5 gave 14.1 and
/// 17.0 (27% fewer at 1080p); 1.6 with back-off 0.4–0.6 gave 14.2–14.3;
/// 2.0 gave 15.5 (rejections eat the gain). Without back-off (plain after
/// a rejection until the field rises), 1.3–1.4 was best at 14.9; staying
/// plain for the rest of the ray (Keinert's rule), 1.6 gave 16.2; and
/// auto-relaxation from the slope of the last steps (Bálint and Valasek
/// 2018, `ω = 0.9·2/(1 + slope)`) gave 15.6–16.4. A failed relaxed step
/// costs one evaluation, so scenes of mostly head-on rays (`spheres`) take
/// more steps than plain tracing.
pub const RELAXATION: f32 = 1.7;

/// The factor applied to `ω - 1` after a rejected relaxed step.
pub const RELAXATION_BACKOFF: f32 = 0.5;

/// Most secant steps of the refinement.
const MAX_SECANT_STEPS: u32 = 16;
/// Most false-position steps once the surface is bracketed.
const MAX_BRACKET_STEPS: u32 = 24;
/// A secant step is at first at most this many sphere steps long, so that
/// it cannot leap across a thin wall that the sphere steps would have
/// found; the cap grows while the field proves linear along the ray.
const MAX_SECANT_STRETCH: f32 = 8.0;

/// Root unions with more children than this are searched through a
/// bounding-volume hierarchy ([`crate::bvh`]) rather than child by child.
const BVH_MIN_CHILDREN: usize = 8;
/// A restriction to more children than this falls back to the hierarchy.
const RESTRICT_MAX: usize = 32;

/// What the marcher needs of a shape, prepared once per render and shared
/// by every thread: the root union's children with their boxes and
/// Lipschitz bounds, a hierarchy over them, and (for the compiled engines)
/// their programs.
#[derive(Clone, Debug)]
pub struct PreparedField {
    pub(crate) shape: Shape,
    pub(crate) inv_lipschitz: f32,
    pub(crate) bounds: Aabb,
    /// The root union's children; empty when the root is not a union of
    /// several.
    pub(crate) children: Vec<Child>,
    /// The children's boxes, for the hierarchy.
    pub(crate) boxes: Vec<(Vec3A, Vec3A)>,
    /// The children in order, eight to a group, for culling tests of a
    /// ray against eight at once.
    pub(crate) groups: Vec<ChildLanes>,
    /// Present when there are more than [`BVH_MIN_CHILDREN`] children.
    pub(crate) bvh: Option<Bvh>,
    /// Material tags above the root union, innermost first: the material
    /// of a child without its own.
    pub(crate) root_materials: Vec<Material>,
    /// Compiled programs: one per child, or one for the whole shape when
    /// there are no children to cull.
    pub(crate) programs: Option<Programs>,
    /// Every value is divided by 1 ([`PreparedField::inv_l_of`] is 1
    /// whatever decides it), so drivers may skip looking it up.
    pub(crate) unit_l: bool,
    /// [`PreparedField::step_scale`].
    step_scale: u32,
}

#[derive(Clone, Debug)]
pub(crate) struct Programs {
    pub root: Option<Program>,
    pub children: Vec<Program>,
}

/// `Shape::gradient_central` of the field `f`: the same formula.
#[inline(always)]
fn central_difference(f: impl Fn(Vec3) -> f32, p: Vec3, delta: f32) -> Vec3 {
    let dx = Vec3::new(delta, 0.0, 0.0);
    let dy = Vec3::new(0.0, delta, 0.0);
    let dz = Vec3::new(0.0, 0.0, delta);
    Vec3::new(f(p + dx) - f(p - dx), f(p + dy) - f(p - dy), f(p + dz) - f(p - dz)) / (2.0 * delta)
}

/// Most [`PreparedField::step_scale`].
const MAX_STEP_SCALE: u32 = 16;

/// `⌈L⌉` for the largest `L = 1/inv_l` of a field, at most
/// [`MAX_STEP_SCALE`].
fn step_scale(inv_l: f32) -> u32 {
    (1.0 / inv_l).ceil().clamp(1.0, MAX_STEP_SCALE as f32) as u32
}

fn inverse(l: f32) -> f32 {
    if l.is_finite() && l > 0.0 {
        1.0 / l
    } else {
        1.0
    }
}

impl PreparedField {
    /// Prepares `shape` for the reference evaluator (`compile == false`)
    /// or for compiled programs.
    pub fn new(shape: &Shape, compile: bool) -> PreparedField {
        let mut root = shape;
        let mut root_materials = Vec::new();
        while let Node::Material { shape, material } = root.node() {
            root_materials.push(*material);
            root = shape;
        }
        root_materials.reverse();
        // The children, their hierarchy and their programs, in parallel
        // (in the caller's thread pool): a union of thousands of objects
        // takes milliseconds to prepare.
        let children: Vec<Child> = match root.node() {
            Node::Union(v) if v.len() > 1 => v
                .par_iter()
                .map(|c| {
                    let b = c.bounds();
                    Child {
                        min: b.min.into(),
                        max: b.max.into(),
                        inv_lipschitz: inverse(c.lipschitz()),
                        shape: c.clone(),
                        bound: ChildBound::of(c),
                        plane: as_plane(c),
                        material: fixed_material(c, &root_materials),
                    }
                })
                .collect(),
            _ => Vec::new(),
        };
        let boxes: Vec<(Vec3A, Vec3A)> = children.iter().map(|c| (c.min, c.max)).collect();
        let ((bvh, groups), programs) = rayon::join(
            || {
                let bvh = (children.len() > BVH_MIN_CHILDREN).then(|| Bvh::build(&boxes));
                let mut groups = Vec::new();
                cull::group(&children, &(0..children.len() as u32).collect::<Vec<_>>(), &mut groups);
                (bvh, groups)
            },
            || {
                compile.then(|| {
                    let root = children.is_empty().then(|| Program::compile(shape));
                    let children: Vec<Program> = children.par_iter().map(|c| Program::compile(&c.shape)).collect();
                    Programs { root, children }
                })
            },
        );
        let inv_lipschitz = inverse(shape.lipschitz());
        let unit_l =
            if children.is_empty() { inv_lipschitz == 1.0 } else { children.iter().all(|c| c.inv_lipschitz == 1.0) };
        let least = children.iter().map(|c| c.inv_lipschitz).fold(inv_lipschitz, f32::min);
        PreparedField {
            step_scale: step_scale(least),
            shape: shape.clone(),
            inv_lipschitz,
            bounds: shape.bounds(),
            children,
            boxes,
            groups,
            bvh,
            root_materials,
            programs,
            unit_l,
        }
    }

    /// [`PreparedField::new`] without pruning: no children to cull, so
    /// every step evaluates the whole shape (its reference tree, or one
    /// program for it when `compile`).
    pub fn unpruned(shape: &Shape, compile: bool) -> PreparedField {
        let inv_lipschitz = inverse(shape.lipschitz());
        PreparedField {
            unit_l: inv_lipschitz == 1.0,
            step_scale: step_scale(inv_lipschitz),
            shape: shape.clone(),
            inv_lipschitz,
            bounds: shape.bounds(),
            children: Vec::new(),
            boxes: Vec::new(),
            groups: Vec::new(),
            bvh: None,
            root_materials: Vec::new(),
            programs: compile.then(|| Programs { root: Some(Program::compile(shape)), children: Vec::new() }),
        }
    }

    pub fn shape(&self) -> &Shape {
        &self.shape
    }

    /// The shape's bounding box.
    pub fn bounds(&self) -> Aabb {
        self.bounds
    }

    /// Whether programs were compiled.
    pub fn is_compiled(&self) -> bool {
        self.programs.is_some()
    }

    /// The factor on step limits: `⌈L⌉` of the field's largest Lipschitz
    /// bound (at most 16). Steps of `D/L` are `L` times shorter than those
    /// of the same shape with an exact field, so a ray takes about `L`
    /// times as many to cross the same space; limits counted in steps of
    /// an exact field keep grazing and shadow rays from giving up short of
    /// what they would reach with `L = 1`.
    pub fn step_scale(&self) -> u32 {
        self.step_scale
    }

    /// The `1/L` that divided a value of [`Field::distance`] whose deciding
    /// child is `winner` (`u32::MAX`: none): that child's own, or the whole
    /// shape's when the root is not culled. Multiplying the value back by
    /// `L` gives the field's own value `D` there, which is what shading
    /// compares with distances (ε, the shadow threshold, penumbrae, ambient
    /// occlusion): the marcher steps by `D/L`, a safe step, but the shape
    /// it sees must not depend on how large a bound `L` is.
    #[inline(always)]
    pub(crate) fn inv_l_of(&self, winner: u32) -> f32 {
        if self.children.is_empty() {
            self.inv_lipschitz
        } else if winner == u32::MAX {
            1.0
        } else {
            self.children[winner as usize].inv_lipschitz
        }
    }

    /// `D_i(p) / L_i` of child `i` by the reference evaluator or its
    /// program.
    #[inline]
    fn child_distance(&self, evaluator: &mut Evaluator, i: usize, p: Vec3) -> f32 {
        let c = &self.children[i];
        let d = match &self.programs {
            Some(progs) => evaluator.eval_point(&progs.children[i], p),
            None => c.shape.distance(p),
        };
        d * c.inv_lipschitz
    }

    /// The material of child `i` at `p` (its own tag, else the tags above
    /// the root union), or of the whole shape when `i` is `None`.
    pub(crate) fn material(&self, child: Option<usize>, p: Vec3) -> Material {
        match child {
            Some(i) => match self.children[i].material {
                Some(m) => m,
                None => {
                    let own = self.children[i].shape.sample(p).material;
                    own.or(self.root_materials.first().copied()).unwrap_or_default()
                }
            },
            None => self.shape.material_at(p),
        }
    }
}

/// The distance field as the marcher sees it: `D / L` (a lower bound of the
/// distance to the surface), with the bounding box and an evaluation
/// counter.
///
/// The [`PreparedField`] is shared by every thread; each thread owns its
/// `Field`, whose counter and lists are its scratch state.
///
/// # Culling the top-level union
///
/// Scenes are usually a union of objects, and a point is near only a few of
/// them. When the root is a union (possibly under a material tag),
/// [`Field::distance`] goes through the children in order and skips every
/// child whose box is at least as far as the best value so far: its true
/// distance is at least its box distance, so skipping it cannot raise the
/// result above the true distance to the union. (Spheres are not
/// box-tested: evaluating one costs as much.) For exact children the result
/// equals the reference `min` exactly; for bounds it may be larger than the reference value but is
/// still a bound. Each child's value is divided by its own Lipschitz bound
/// rather than the scene's, so one twisted or displaced object does not
/// shrink the steps everywhere. Unions of more than eight children are
/// searched nearest-first through a bounding-volume hierarchy, and
/// [`Field::restrict_to_segment`] collects the children along a ray from
/// it, so the cost per step grows with the logarithm of the object count,
/// not the count. Normals and materials use the child that decides the
/// distance.
///
/// # Engines
///
/// [`Field::new`] evaluates distances with the reference interpreter;
/// [`Field::prepared`] with whatever the [`PreparedField`] holds: the
/// reference interpreter or the children's compiled [`Program`]s, through
/// a per-thread [`Evaluator`] the field owns. Programs agree with the
/// reference within `1e-5·max(1, |d|)` (the conformance suite of
/// spheretrace-core checks it), and exactly for the primitives, CSG and
/// translations that make up most scenes.
#[derive(Debug)]
pub struct Field<'a> {
    data: Cow<'a, PreparedField>,
    /// Per-thread scratch of the programs.
    evaluator: Evaluator,
    /// Whether the root is a union worth culling.
    culling: bool,
    /// While restricted: the children [`Field::distance`] looks at, in
    /// child order.
    active: Vec<u32>,
    restricted: bool,
    /// The child that decided the last culled distance.
    winner: u32,
    /// The `1/L` that divided the last distance.
    inv_l: f32,
    evaluations: u64,
}

impl<'a> Field<'a> {
    /// Wraps `shape` for the reference evaluator. A Lipschitz bound that is
    /// not finite and positive is treated as 1 (the renderer rejects such
    /// shapes before getting here).
    pub fn new(shape: &Shape) -> Field<'a> {
        Field::build(Cow::Owned(PreparedField::new(shape, false)))
    }

    /// A field over shared prepared data (one per thread).
    pub fn prepared(data: &'a PreparedField) -> Field<'a> {
        Field::build(Cow::Borrowed(data))
    }

    fn build(data: Cow<'a, PreparedField>) -> Field<'a> {
        let n = data.children.len();
        Field {
            inv_l: data.inv_lipschitz,
            culling: n > 0,
            data,
            evaluator: Evaluator::new(),
            active: Vec::new(),
            restricted: false,
            winner: u32::MAX,
            evaluations: 0,
        }
    }

    pub fn shape(&self) -> &Shape {
        &self.data.shape
    }

    /// [`PreparedField::step_scale`].
    pub fn step_scale(&self) -> u32 {
        self.data.step_scale
    }

    /// The shape's bounding box.
    pub fn bounds(&self) -> Aabb {
        self.data.bounds
    }

    /// `D(p) / L`: never larger than the distance from `p` to the surface
    /// (with the top-level union culled, see the type's docs), or, while
    /// [restricted](Field::restrict_to_segment), to the surface of the
    /// children that the segment can reach.
    #[inline]
    pub fn distance(&mut self, p: Vec3) -> f32 {
        self.evaluations += 1;
        let data: &PreparedField = &self.data;
        if !self.culling {
            let d = match data.programs.as_ref().and_then(|progs| progs.root.as_ref()) {
                Some(root) => self.evaluator.eval_point(root, p),
                None => data.shape.distance(p),
            };
            return d * data.inv_lipschitz;
        }
        let q = Vec3A::from(p);
        if !self.restricted {
            if let Some(bvh) = &data.bvh {
                let ev = &mut self.evaluator;
                let (best, winner) = bvh.nearest(&data.boxes, q, |i| data.child_distance(ev, i as usize, p));
                self.winner = winner;
                self.inv_l = data.inv_l_of(winner);
                return best;
            }
        }
        // In child order, each child whose box is nearer than the best
        // value so far: box distances are true distances, so a farther
        // child cannot lower the minimum (compared squared, to save the
        // square roots); spheres without the test
        // (`Child::skips_box_test`). Once inside an object (best <= 0) the
        // value is a safe bound already.
        let n = if self.restricted { self.active.len() } else { data.children.len() };
        let mut best = f32::INFINITY;
        let mut winner = u32::MAX;
        for k in 0..n {
            let i = if self.restricted { self.active[k] as usize } else { k };
            let c = &data.children[i];
            let near = c.skips_box_test() || {
                let d2 = (c.min - q).max(q - c.max).max(Vec3A::ZERO).length_squared();
                d2 < best * best
            };
            if best > 0.0 && near {
                let d = data.child_distance(&mut self.evaluator, i, p);
                if d < best {
                    (best, winner) = (d, i as u32);
                }
            }
        }
        self.winner = winner;
        self.inv_l = data.inv_l_of(winner);
        best
    }

    /// The `1/L` that divided the last value of [`Field::distance`]
    /// ([`PreparedField::inv_l_of`]): that value over this is the field's
    /// own value `D`.
    #[inline(always)]
    pub fn last_inv_lipschitz(&self) -> f32 {
        self.inv_l
    }

    /// The field's own value `D` at `p` (the deciding child's, culled as
    /// [`Field::distance`]): [`Field::distance`] times `L`. Not a safe
    /// step; what shading compares with distances.
    #[inline]
    pub fn value(&mut self, p: Vec3) -> f32 {
        let h = self.distance(p);
        h / self.inv_l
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
    ///
    /// When more than a few dozen children qualify (a soft shadow's wide
    /// penumbra pad), the field searches the whole hierarchy instead, which
    /// is cheaper per step and just as safe.
    #[inline(always)]
    pub fn restrict_to_segment(&mut self, ray: &Ray, t0: f32, t1: f32, pad: f32) {
        self.restrict(ray, t0, t1, pad, None);
    }

    /// [`Field::restrict_to_segment`] that always keeps the list, however
    /// long: the march of primary and reflected rays, so that the packet
    /// marcher, which keeps its lists, sees the same values. It also drops
    /// the children whose interval bound over the part of the segment in
    /// their box stays at or above `near` (`child_meets_segment`; a march
    /// passes [`MarchParams::near`], the widest ε of the segment), which
    /// keeps both properties above for the hit test at ε.
    pub fn restrict_to_segment_list(&mut self, ray: &Ray, t0: f32, t1: f32, pad: f32, near: f32) {
        self.restrict(ray, t0, t1, pad, Some(near));
    }

    /// The restriction to the children near `ray(t0..=t1)`: their boxes
    /// grown by `pad` and, with `near`, their interval bounds below it
    /// (`None`: shadow rays, boxes only, with the fallback to the
    /// hierarchy).
    #[inline(always)]
    fn restrict(&mut self, ray: &Ray, t0: f32, t1: f32, pad: f32, near: Option<f32>) {
        let fallback = near.is_none();
        if !self.culling {
            return;
        }
        let data: &PreparedField = &self.data;
        self.active.clear();
        self.restricted = true;
        let inv = [1.0 / ray.dir.x, 1.0 / ray.dir.y, 1.0 / ray.dir.z];
        let meets = |min: Vec3A, max: Vec3A| segment_meets_box(min, max, pad, ray, &inv, t0, t1);
        // Shadow rays (`fallback`), whose pads are wide, test boxes only;
        // list restrictions add the interval bound.
        let keep = |i: u32| {
            let c = &data.children[i as usize];
            match near {
                None => meets(c.min, c.max),
                Some(near) => child_meets_segment(c, pad, near, ray, &inv, t0, t1),
            }
        };
        match &data.bvh {
            Some(bvh) => {
                self.active.extend(bvh.unbounded.iter().copied().filter(|&i| keep(i)));
                bvh.collect_by(meets, keep, &mut self.active);
                // Along a long list (a soft shadow's wide penumbra pad), the
                // nearest-first search of the whole hierarchy is cheaper per
                // step than the list, and its value (the full field) is
                // just as safe.
                if fallback && self.active.len() > RESTRICT_MAX {
                    self.restricted = false;
                }
                self.active.sort_unstable();
            }
            None => {
                // Eight children at a time, in order.
                for g in &data.groups {
                    let mut bits = g.meeting(&data.children, pad, ray, &inv, t0, t1, near);
                    while bits != 0 {
                        self.active.push(g.ids[bits.trailing_zeros() as usize]);
                        bits &= bits - 1;
                    }
                }
            }
        }
    }

    /// The children [`Field::distance`] looks at under the current
    /// restriction, in child order; `None` when it looks at all of them
    /// (no restriction, or its fallback to the hierarchy).
    pub(crate) fn restriction(&self) -> Option<&[u32]> {
        (self.culling && self.restricted).then_some(&self.active[..])
    }

    /// The half-space the current restriction is left with, when it is its
    /// only object: a plane primitive (under material tags) and its `1/L`,
    /// so that [`Field::distance`] is `plane.distance(p)·(1/L)` there.
    pub(crate) fn lone_plane(&self) -> Option<(Plane, f32)> {
        let &[c] = self.restriction()? else {
            return None;
        };
        let child = &self.data.children[c as usize];
        child.plane.map(|plane| (plane, child.inv_lipschitz))
    }

    /// Whether the current restriction left no object at all: the segment
    /// meets nothing.
    pub fn restricted_to_nothing(&self) -> bool {
        self.restricted && self.active.is_empty()
    }

    /// Lifts [`Field::restrict_to_segment`].
    pub fn unrestrict(&mut self) {
        self.restricted = false;
    }

    /// The material at `p`: that of the child of the root union that
    /// decides the distance there (evaluating only that child), or the
    /// whole shape's when the root is not a union.
    pub fn material(&mut self, p: Vec3) -> Material {
        self.material_of(p, None)
    }

    /// [`Field::material`], with the deciding child already known.
    pub(crate) fn material_of(&mut self, p: Vec3, winner: Option<u32>) -> Material {
        self.evaluations += 1;
        if !self.culling {
            return self.data.material(None, p);
        }
        let w = match winner {
            Some(w) => w,
            None => {
                self.distance(p);
                self.winner
            }
        };
        let w = (w != u32::MAX).then_some(w as usize);
        self.data.material(w, p)
    }

    /// The unit normal and the material at a surface point `p`, for
    /// shading: [`Field::normal`] and [`Field::material`], finding the
    /// deciding child once for both.
    ///
    /// `winner`, when known, is the deciding child ([`March::winner`]);
    /// otherwise it is found here among all children.
    pub fn surface(&mut self, p: Vec3, method: NormalMethod, material: bool, winner: u32) -> (Vec3, Material) {
        if !self.culling {
            let m = if material { self.material_of(p, None) } else { Material::DEFAULT };
            return (self.normal(p, method), m);
        }
        let winner = if winner == u32::MAX {
            self.distance(p);
            self.winner
        } else {
            winner
        };
        let m = if material { self.material_of(p, Some(winner)) } else { Material::DEFAULT };
        let n = match method {
            NormalMethod::Central { delta } => {
                self.evaluations += 6;
                let g = match winner {
                    u32::MAX => self.data.shape.gradient(p, delta),
                    w => {
                        let c = &self.data.children[w as usize];
                        match (&c.plane, &c.bound) {
                            // What `Shape::gradient` computes for a plane
                            // under material tags (its central differences)
                            // and for a translated primitive (identity
                            // matrices change nothing), without the tree
                            // walk.
                            (Some(plane), _) => central_difference(|x| plane.distance(x), p, delta),
                            (None, ChildBound::Translated(o, prim)) => {
                                let q = p + *o;
                                // The match outside the six evaluations.
                                match prim {
                                    Primitive::Sphere(s) => central_difference(|x| s.distance(x), q, delta),
                                    Primitive::Cuboid(b) => central_difference(|x| b.distance(x), q, delta),
                                    _ => central_difference(|x| prim.distance(x), q, delta),
                                }
                            }
                            _ => c.shape.gradient(p, delta),
                        }
                    }
                };
                g.normalize_or_zero()
            }
            NormalMethod::Tetrahedron { .. } => self.normal(p, method),
        };
        (n, m)
    }

    /// [`Field::surface`] at a hit whose unit normal by central
    /// differences was found elsewhere (eight at a time by the packet
    /// marcher, with this function's arithmetic); `winner` is the deciding
    /// child.
    pub(crate) fn surface_given(&mut self, p: Vec3, normal: Vec3, material: bool, winner: u32) -> (Vec3, Material) {
        let m = if material { self.material_of(p, Some(winner)) } else { Material::DEFAULT };
        self.evaluations += 6;
        (normal, m)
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
                let mut winner = None;
                if self.culling {
                    self.distance(p);
                    winner = (self.winner != u32::MAX).then_some(self.winner as usize);
                }
                self.evaluations += 6;
                match winner {
                    Some(w) => self.data.children[w].shape.gradient(p, delta),
                    None => self.data.shape.gradient(p, delta),
                }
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

    /// Adds `n` to the evaluation counter (evaluations made elsewhere on
    /// this field's behalf, such as by the packet marcher).
    pub(crate) fn count(&mut self, n: u64) {
        self.evaluations += n;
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

    /// The segment of `ray` to march, `(box_in, t_start, t_end)`, where
    /// `bounds` is the shape's box: `None` for a ray that misses it.
    #[inline]
    pub fn segment(&self, bounds: &Aabb, ray: &Ray) -> Option<(f32, f32, f32)> {
        let (box_in, box_out) = bounds.ray_interval(ray.origin, ray.dir)?;
        let t_start = box_in.max(self.t_min);
        let t_end = box_out.min(self.max_distance);
        // (NaN bounds fail the comparison and count as a miss too.)
        if t_start.partial_cmp(&t_end).is_none_or(|o| o.is_gt()) || self.max_steps == 0 {
            return None;
        }
        Some((box_in, t_start, t_end))
    }

    /// How far from a ray's segment objects still matter to it: the widest
    /// ε on it, that of a grazing ray's final test (`GRAZING_FACTOR·ε`).
    #[inline]
    pub fn pad(&self, t_end: f32) -> f32 {
        GRAZING_FACTOR * self.near(t_end)
    }

    /// [`MarchParams::near`] and [`MarchParams::pad`] of eight segment
    /// ends at once, with the same arithmetic (so the same values).
    #[inline(always)]
    pub(crate) fn near_and_pad_lanes(&self, t_end: &[f32; 8]) -> ([f32; 8], [f32; 8]) {
        let (mut near, mut pad) = ([0.0; 8], [0.0; 8]);
        for l in 0..8 {
            near[l] = self.near(t_end[l]);
            pad[l] = GRAZING_FACTOR * near[l];
        }
        (near, pad)
    }

    /// The widest ε on a ray's segment ending at `t_end` (ε grows with
    /// `t`): an object that an interval bound keeps at least this far from
    /// the whole segment can be neither hit nor found by the
    /// closest-approach search, and is left out of the march
    /// ([`Field::restrict_to_segment_list`]).
    #[inline]
    pub fn near(&self, t_end: f32) -> f32 {
        self.epsilon_at(t_end).min(1e6)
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
    /// For a hit on a root union: the child deciding the distance at the
    /// hit point (among those along the ray), whose normal and material
    /// the surface has; `u32::MAX` otherwise.
    pub winner: u32,
}

impl March {
    pub fn is_hit(&self) -> bool {
        self.outcome == Outcome::Hit
    }

    /// This march, with a hit refined beyond `max_distance` turned into a
    /// miss there: no hit lies past the limit, whatever the refinement
    /// found after an ε test short of it.
    #[inline]
    pub fn within(self, max_distance: f32) -> March {
        if self.is_hit() && self.t.partial_cmp(&max_distance).is_none_or(|o| o.is_gt()) {
            March { outcome: Outcome::Miss, t: f32::INFINITY, winner: u32::MAX, ..self }
        } else {
            self
        }
    }

    /// A ray that misses the shape's box.
    pub const MISS: March =
        March { outcome: Outcome::Miss, t: f32::INFINITY, steps: 0, started_inside: false, winner: u32::MAX };
}

/// Sphere-traces `ray` through `field`. See the module docs for the
/// decisions taken at the box, inside the solid, at the step limit and
/// after the hit.
pub fn march(field: &mut Field<'_>, ray: &Ray, params: &MarchParams) -> March {
    let Some((box_in, t_start, t_end)) = params.segment(&field.bounds(), ray) else {
        return March::MISS;
    };
    // Only the objects within the widest ε of the ray matter to it.
    field.restrict_to_segment_list(ray, t_start, t_end, params.pad(t_end), params.near(t_end));
    if field.restricted_to_nothing() {
        field.unrestrict();
        return March::MISS;
    }
    let (mut tracer, mut next) = Tracer::start(box_in, t_start, t_end);
    let m = loop {
        match next {
            Next::Eval(t) => {
                let d = field.distance(ray.at(t));
                next = tracer.feed(d, field.last_inv_lipschitz(), params);
            }
            Next::Done(m) => break m,
        }
    };
    let mut m = m.within(params.max_distance);
    if m.is_hit() && field.culling {
        field.distance(ray.at(m.t));
        m.winner = field.winner;
    }
    field.unrestrict();
    m
}

/// What a [`Tracer`] wants next.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Next {
    /// The field `D/L` at `ray(t)`.
    Eval(f32),
    /// The march is over.
    Done(March),
}

/// The march of one ray as a state machine: [`Tracer::start`] asks for the
/// field at the start of the segment, and each [`Tracer::feed`] of the
/// value asked for returns the next request or the result. The steps, the
/// inside start, the relaxation and its fallback, the step limit and the
/// refinement are all decided here, so every driver (one ray at a time, or
/// a SIMD packet) takes the same decisions.
#[derive(Clone, Copy, Debug)]
pub struct Tracer {
    t: f32,
    d: f32,
    t_end: f32,
    /// The previous safe sample `(t, D/L)` of the march outside solids.
    prev: (f32, f32),
    /// The one before it.
    pp: (f32, f32),
    omega: f32,
    /// Length of the step that led to `t`.
    step: f32,
    steps: u32,
    started_inside: bool,
    /// The end of the segment has been sampled.
    at_end: bool,
    /// `1/L` of the part of the field that decided the value last fed
    /// ([`Field::last_inv_lipschitz`]): ε is compared with `D`, not `D/L`.
    inv_l: f32,
    phase: Phase,
}

#[derive(Clone, Copy, Debug)]
enum Phase {
    /// Waiting for the value at the start; `box_in` is the entry of the
    /// shape's box, possibly before `t_min`.
    First { box_in: f32 },
    /// Walking out of a solid.
    MarchOut,
    /// Marching outside solids.
    Outside,
    /// Waiting for the value after a rejected relaxed step.
    Rejected,
    /// Looking for the closest approach between samples.
    Closest(Closest),
    /// Moving the hit onto the surface.
    Refine(Refiner),
}

/// The state of a [`Tracer`] marching outside solids, for a SIMD driver to
/// take the common steps itself ([`Tracer::plain`]).
///
/// Fed the value `d` at `t`, such a tracer steps to `t + step`, with
/// `step = ω·d` while relaxed steps stay inside the segment (ω is 1 for
/// Hart marching) and `d` otherwise, and shifts `(t, d)` into `prev` and
/// `prev` into `pp`, unless one of the rare cases applies: a relaxed step
/// rejected (`check`, and the unbounding spheres at `prev` and `t` do not
/// overlap), `d < ε(t)` (a hit, to refine), the field rose after a dip that
/// may have come within ε (`d > prev.1` and the Lipschitz bound of
/// [`Closest`] below `ε(t)`), the step limit, or the step leaving the
/// segment. [`plain_step`] is that rule, written so that it vectorises; a
/// driver hands the rare cases back to [`Tracer::feed`] after
/// [`Tracer::set_plain`].
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct Plain {
    pub t: f32,
    pub prev: (f32, f32),
    pub pp: (f32, f32),
    pub steps: u32,
    pub t_end: f32,
    pub omega: f32,
    /// The length of the step that led to `t`.
    pub step: f32,
    /// Whether the value at `t` is checked for a rejected relaxed step
    /// (not after a fallback step, nor at the first value).
    pub check: bool,
}

impl Plain {
    /// The [`Plain`] state of [`Tracer::start_plain`], without the tracer:
    /// a driver that takes plain steps can build that tracer only when it
    /// hands the lane back, as `start_plain` and then
    /// [`Tracer::set_plain`].
    #[inline(always)]
    pub(crate) fn start(t_start: f32, t_end: f32, params: &MarchParams) -> Plain {
        Plain {
            t: t_start,
            prev: (f32::NAN, f32::NAN),
            pp: (f32::NAN, f32::NAN),
            steps: 1,
            t_end,
            omega: if params.mode == MarchMode::Relaxed { RELAXATION } else { 1.0 },
            step: 0.0,
            check: true,
        }
    }

    /// Equality bit for bit (NaN equal to NaN).
    fn same(&self, o: &Plain) -> bool {
        let b = |x: f32| x.to_bits();
        (b(self.t), b(self.prev.0), b(self.prev.1), b(self.pp.0), b(self.pp.1), self.steps, b(self.t_end))
            == (b(o.t), b(o.prev.0), b(o.prev.1), b(o.pp.0), b(o.pp.1), o.steps, b(o.t_end))
            && (b(self.omega), b(self.step), self.check) == (b(o.omega), b(o.step), o.check)
    }
}

/// The plain step that the value `d` at `s.t` makes from [`Plain`] `s`,
/// and whether it is one; `eps` is `ε(s.t)` and `relaxed` whether the
/// march is [`MarchMode::Relaxed`]. The same comparisons, with the same
/// arithmetic, as [`Tracer::outside`] and [`Tracer::advance`], so a driver
/// that takes the plain steps itself takes the steps of the scalar tracer
/// bit for bit.
// `!(a < b)` is not `a >= b` for NaN, and the scalar tracer's tests are
// written as `a < b`.
#[allow(clippy::neg_cmp_op_on_partial_ord)]
#[inline(always)]
pub(crate) fn plain_step(s: &Plain, d: f32, eps: f32, max_steps: u32, relaxed: bool) -> (bool, Plain) {
    let (t, b) = (s.t, s.prev);
    // (Hart marching keeps ω = 1: no rejections, steps of `d`.)
    let reject = relaxed & s.check & (s.omega > 1.0) & (s.step > 0.0) & ((d < 0.0) | (d + b.1 < s.step));
    let a = if s.pp.0.is_finite() { s.pp } else { b };
    let rising = d > b.1;
    let closest = rising & (closest_lower_bound(a, b, (t, d)) < eps);
    // Past a closest approach relaxed marching relaxes anew.
    let omega = if rising & relaxed { RELAXATION } else { s.omega };
    let step = if relaxed & (omega > 1.0) & (t + omega * d <= s.t_end) { omega * d } else { d };
    let next = t + step;
    let yes = !reject & !(d < eps) & !closest & (s.steps < max_steps) & !(next > s.t_end);
    (yes, Plain { t: next, prev: (t, d), pp: b, steps: s.steps + 1, t_end: s.t_end, omega, step, check: true })
}

/// Whether a tracer in [`Plain`] state `s` fed the value `d` at `s.t`
/// begins the refinement of a hit there ([`Tracer::outside`]: no rejected
/// relaxed step, and `d < ε`, `eps` being `ε(s.t)`): its next requests are
/// then those of [`Refiner::start`] from `(s.prev, (s.t, d))`, and its
/// result a hit with `s.steps` steps. A SIMD driver can run that
/// refinement itself.
#[inline(always)]
pub(crate) fn plain_refines(s: &Plain, d: f32, eps: f32) -> bool {
    let reject = s.check && s.omega > 1.0 && s.step > 0.0 && (d < 0.0 || d + s.prev.1 < s.step);
    !reject && d < eps
}

impl Tracer {
    /// The marching steps taken so far, counting the one whose value is
    /// asked for now ([`March::steps`] at the end); the evaluations of the
    /// closest-approach search and of the refinement are not steps.
    #[inline]
    pub fn steps(&self) -> u32 {
        self.steps
    }

    /// Whether the march started inside a solid.
    #[inline]
    pub(crate) fn started_inside(&self) -> bool {
        self.started_inside
    }

    /// The state to take plain steps from, when the value fed next will be
    /// taken outside solids ([`Plain`]).
    #[inline]
    pub(crate) fn plain(&self) -> Option<Plain> {
        let check = match self.phase {
            Phase::Outside => true,
            Phase::Rejected => false,
            _ => return None,
        };
        Some(Plain {
            t: self.t,
            prev: self.prev,
            pp: self.pp,
            steps: self.steps,
            t_end: self.t_end,
            omega: self.omega,
            step: self.step,
            check,
        })
    }

    /// [`Tracer::start`] for a driver that takes plain steps from the first
    /// value on: the tracer as it stands after the first value when that
    /// value does not put the ray's origin inside a solid, and its
    /// [`Plain`] state (its `step` is 0, so the first value passes the
    /// relaxed-step check, as `start`'s unchecked first value does). Such a
    /// tracer is fed every value as the one from `start` would be,
    /// except a negative first value when `box_in <= t_min`: that march
    /// needs the tracer from `start`.
    pub(crate) fn start_plain(box_in: f32, t_start: f32, t_end: f32, params: &MarchParams) -> (Tracer, Plain) {
        let (mut tracer, _) = Tracer::start(box_in, t_start, t_end);
        tracer.begin_outside(params);
        let plain = tracer.plain().expect("marching outside");
        debug_assert!(plain.same(&Plain::start(t_start, t_end, params)));
        (tracer, plain)
    }

    /// Takes back the state of [`Tracer::plain`] after plain steps taken by
    /// the driver, before feeding the value at `s.t`.
    #[inline]
    pub(crate) fn set_plain(&mut self, s: &Plain) {
        self.t = s.t;
        self.prev = s.prev;
        self.pp = s.pp;
        self.steps = s.steps;
        self.omega = s.omega;
        self.step = s.step;
        self.phase = if s.check { Phase::Outside } else { Phase::Rejected };
    }

    /// A march of `[t_start, t_end]` (see [`MarchParams::segment`]).
    pub fn start(box_in: f32, t_start: f32, t_end: f32) -> (Tracer, Next) {
        let tracer = Tracer {
            t: t_start,
            d: f32::NAN,
            t_end,
            prev: (f32::NAN, f32::NAN),
            pp: (f32::NAN, f32::NAN),
            omega: 1.0,
            step: 0.0,
            steps: 1,
            started_inside: false,
            at_end: false,
            inv_l: 1.0,
            phase: Phase::First { box_in },
        };
        (tracer, Next::Eval(t_start))
    }

    fn done(&self, outcome: Outcome, t: f32) -> Next {
        Next::Done(March { outcome, t, steps: self.steps, started_inside: self.started_inside, winner: u32::MAX })
    }

    /// Takes the value `d = D/L` at the `t` last asked for, where `inv_l`
    /// is the `1/L` that divided it ([`Field::last_inv_lipschitz`]).
    ///
    /// The steps are `D/L`, which never cross a surface; the tests against
    /// ε are made on `D` itself (`D/L < ε/L`), so that where the field's
    /// value is a distance the hits and silhouettes do not depend on how
    /// large a Lipschitz bound it was given.
    #[inline(always)]
    pub fn feed(&mut self, d: f32, inv_l: f32, params: &MarchParams) -> Next {
        self.inv_l = inv_l;
        match self.phase {
            Phase::First { box_in } => {
                self.d = d;
                // A negative value at the box entry (rather than at the
                // origin) is a surface lying on the box face: an ordinary
                // hit, handled by the march outside.
                self.started_inside = d < 0.0 && box_in <= params.t_min;
                if self.started_inside {
                    match params.inside {
                        InsideStart::Hit => return self.done(Outcome::Hit, self.t),
                        InsideStart::MarchOut => {
                            self.phase = Phase::MarchOut;
                            return self.march_out(params);
                        }
                    }
                }
                self.begin_outside(params);
                self.outside(false, params)
            }
            Phase::MarchOut => {
                self.d = d;
                self.march_out(params)
            }
            Phase::Outside => {
                self.d = d;
                self.outside(true, params)
            }
            Phase::Rejected => {
                self.d = d;
                self.outside(false, params)
            }
            Phase::Closest(ref mut c) => {
                let eps = params.epsilon_at(c.x) * inv_l;
                if d < eps {
                    // The ray passes within ε of the surface here.
                    let x = c.x;
                    (self.t, self.d) = (x, d);
                    self.prev = (f32::NAN, f32::NAN);
                    return self.refine();
                }
                match c.feed(d, params.epsilon_at(c.c.0) * inv_l) {
                    Some(x) => Next::Eval(x),
                    None => {
                        // No closer than ε: march on from where we were.
                        (self.t, self.d) = c.resume;
                        self.phase = Phase::Outside;
                        self.advance(self.eps(params, self.t), params)
                    }
                }
            }
            Phase::Refine(ref mut r) => match r.feed(d) {
                Step::Eval(t) => Next::Eval(t),
                Step::Done(t) => self.done(Outcome::Hit, t),
            },
        }
    }

    /// ε at `t` in the units of the values fed: `ε·(1/L)`.
    #[inline(always)]
    fn eps(&self, params: &MarchParams, t: f32) -> f32 {
        params.epsilon_at(t) * self.inv_l
    }

    /// Inside, |D|/L is still a lower bound of the distance to the exit
    /// surface; at least ε per step so that we get clear of it instead of
    /// stopping on it.
    #[inline]
    fn march_out(&mut self, params: &MarchParams) -> Next {
        let eps = params.epsilon_at(self.t);
        if self.d >= eps {
            self.begin_outside(params);
            return self.outside(false, params);
        }
        if self.steps >= params.max_steps {
            return self.done(Outcome::Exhausted, self.t);
        }
        self.t += self.d.abs().max(eps);
        if self.t > self.t_end {
            return self.done(Outcome::Miss, self.t);
        }
        self.steps += 1;
        Next::Eval(self.t)
    }

    fn begin_outside(&mut self, params: &MarchParams) {
        self.prev = (f32::NAN, f32::NAN);
        self.pp = (f32::NAN, f32::NAN);
        self.omega = if params.mode == MarchMode::Relaxed { RELAXATION } else { 1.0 };
        self.step = 0.0;
        self.phase = Phase::Outside;
    }

    /// One step outside solids, from the value `self.d` at `self.t`;
    /// `check` asks for the relaxation test (not after a fallback step).
    #[inline(always)]
    fn outside(&mut self, check: bool, params: &MarchParams) -> Next {
        let (t, d) = (self.t, self.d);
        // Keinert et al.: the relaxed step was safe if the unbounding
        // spheres at the previous point and this one overlap (and this one
        // is outside); otherwise it may have jumped a surface, so go back
        // to the plain step from the previous point. No test is made at
        // the rejected point.
        if check && self.omega > 1.0 && self.step > 0.0 && (d < 0.0 || d + self.prev.1 < self.step) {
            // Back off: halve the over-relaxation, and step plainly once it
            // is small, until the field rises again.
            self.omega = 1.0 + (self.omega - 1.0) * RELAXATION_BACKOFF;
            if self.omega < 1.05 {
                self.omega = 1.0;
            }
            self.t = self.prev.0 + self.prev.1;
            self.steps += 1;
            self.phase = Phase::Rejected;
            return Next::Eval(self.t);
        }
        let eps = self.eps(params, t);
        if d < eps {
            return self.refine();
        }
        // The field rose again: the ray has passed a closest approach to
        // some surface between the last samples. If it may have come within
        // ε there, look (the ε test alone would depend on where the samples
        // happened to land, and plain and relaxed marching would disagree
        // about such grazing rays).
        if d > self.prev.1 {
            // Past a closest approach the field rises and relaxed steps
            // pass the overlap test again: relax anew (each relaxed step
            // is still checked on its own).
            if params.mode == MarchMode::Relaxed {
                self.omega = RELAXATION;
            }
            let a = if self.pp.0.is_finite() { self.pp } else { self.prev };
            let c = Closest { a, b: self.prev, c: (t, d), x: f32::NAN, iter: 0, resume: (t, d) };
            if c.lower_bound() < eps {
                let mut c = c;
                if let Some(x) = c.next() {
                    self.phase = Phase::Closest(c);
                    return Next::Eval(x);
                }
            }
        }
        self.advance(eps, params)
    }

    /// The step from `(self.t, self.d)`, an outside sample above ε.
    #[inline(always)]
    /// `eps` is ε at `self.t`.
    fn advance(&mut self, eps: f32, params: &MarchParams) -> Next {
        let (t, d) = (self.t, self.d);
        if self.steps >= params.max_steps {
            // Out of steps: a grazing ray. Near the surface it is on the
            // silhouette at pixel scale, so keep it (refinement finds the
            // surface if the ray does cross it, and otherwise keeps the
            // closest point); far from it, it is more honest to show the
            // background than an arbitrary point.
            return if d < GRAZING_FACTOR * eps { self.refine() } else { self.done(Outcome::Exhausted, t) };
        }
        self.pp = self.prev;
        self.prev = (t, d);
        // A relaxed step past the end of the segment could skip a surface
        // before it that the overlap test never sees: step plainly there.
        let relaxed = self.omega > 1.0 && t + self.omega * d <= self.t_end;
        self.step = if relaxed { self.omega * d } else { d };
        self.t = t + self.step;
        if self.t > self.t_end {
            // Leaving the segment while the field may still fall below ε
            // before its end: look at the end once, so that a closest
            // approach there is seen like one anywhere else.
            if !self.at_end && self.t_end > t && d - (self.t_end - t) < self.eps(params, self.t_end) {
                self.at_end = true;
                self.t = self.t_end;
                self.step = self.t_end - t;
                self.steps += 1;
                self.phase = Phase::Outside;
                return Next::Eval(self.t);
            }
            return self.done(Outcome::Miss, self.t);
        }
        self.steps += 1;
        self.phase = Phase::Outside;
        Next::Eval(self.t)
    }

    fn refine(&mut self) -> Next {
        let (r, s) = Refiner::start(self.prev, (self.t, self.d));
        match s {
            Step::Eval(t) => {
                self.phase = Phase::Refine(r);
                Next::Eval(t)
            }
            Step::Done(t) => self.done(Outcome::Hit, t),
        }
    }
}

/// The search for the closest approach of a ray to a surface between
/// samples `a`, `b`, `c` (`t` increasing, `f(b)` the least): golden-section
/// steps until a point within ε turns up or the Lipschitz bound shows
/// there is none, `f >= (f_a + f_b - (t_b - t_a)) / 2` on `[a, b]` and
/// likewise on `[b, c]`.
#[derive(Clone, Copy, Debug)]
struct Closest {
    a: (f32, f32),
    b: (f32, f32),
    c: (f32, f32),
    /// The point being evaluated.
    x: f32,
    iter: u32,
    /// The sample to march on from if nothing is found.
    resume: (f32, f32),
}

/// Most evaluations of a closest-approach search.
const MAX_CLOSEST_STEPS: u32 = 24;

/// The Lipschitz lower bound of the field between samples `a`, `b`, `c`
/// (`(t, f)`, `t` increasing): `f >= (f_a + f_b - (t_b - t_a)) / 2` on
/// `[a, b]` and likewise on `[b, c]`; `f_b` on the left when `a` is `b`.
#[inline(always)]
fn closest_lower_bound(a: (f32, f32), b: (f32, f32), c: (f32, f32)) -> f32 {
    let left = if b.0 > a.0 { 0.5 * (a.1 + b.1 - (b.0 - a.0)) } else { b.1 };
    let right = 0.5 * (b.1 + c.1 - (c.0 - b.0));
    left.min(right)
}

impl Closest {
    fn lower_bound(&self) -> f32 {
        closest_lower_bound(self.a, self.b, self.c)
    }

    /// The next point to evaluate, in the larger side of the bracket.
    fn next(&mut self) -> Option<f32> {
        if self.iter >= MAX_CLOSEST_STEPS {
            return None;
        }
        const G: f32 = 0.381_966;
        let (a, b, c) = (self.a.0, self.b.0, self.c.0);
        let x = if c - b >= b - a { b + G * (c - b) } else { b - G * (b - a) };
        if !(x > a && x < c) || x == b {
            return None;
        }
        self.iter += 1;
        self.x = x;
        Some(x)
    }

    /// Takes `f(x)` (at least ε there); `eps` is the widest ε of the
    /// bracket. Returns the next point, or `None` when no point of the
    /// bracket can come within ε.
    fn feed(&mut self, f: f32, eps: f32) -> Option<f32> {
        let x = (self.x, f);
        if f < self.b.1 {
            if x.0 > self.b.0 {
                self.a = self.b;
            } else {
                self.c = self.b;
            }
            self.b = x;
        } else if x.0 > self.b.0 {
            self.c = x;
        } else {
            self.a = x;
        }
        if self.lower_bound() >= eps {
            return None;
        }
        self.next()
    }
}

/// What the refinement wants next.
#[derive(Clone, Copy, Debug)]
pub(crate) enum Step {
    Eval(f32),
    Done(f32),
}

/// The refinement of a hit as a state machine; see [`refine`].
#[derive(Clone, Copy, Debug)]
pub(crate) enum Refiner {
    Secant { tp: f32, fp: f32, ta: f32, fa: f32, stretch: f32, tol: f32, iter: u32, tn: f32, s: f32, slope: f32 },
    Bracket { ta: f32, fa: f32, tb: f32, fb: f32, tol: f32, iter: u32, tm: f32, last_side: i8 },
}

impl Refiner {
    pub(crate) fn start(prev: (f32, f32), cur: (f32, f32)) -> (Refiner, Step) {
        let (tp, fp) = prev;
        let (ta, fa) = cur;
        let tol = REFINE_TOLERANCE * ta.abs().max(1.0);
        let mut r = Refiner::Secant {
            tp,
            fp,
            ta,
            fa,
            stretch: MAX_SECANT_STRETCH,
            tol,
            iter: 0,
            tn: f32::NAN,
            s: f32::NAN,
            slope: f32::NAN,
        };
        if fa < 0.0 {
            // Only possible for a surface on the box face at the first
            // sample, or through rounding: there is no outside sample to
            // bracket with.
            return (r, Step::Done(ta));
        }
        let s = r.secant_next();
        (r, s)
    }

    fn secant_next(&mut self) -> Step {
        let Refiner::Secant { tp, fp, ta, fa, stretch, tol, iter, tn, s, slope } = self else { unreachable!() };
        if *iter >= MAX_SECANT_STEPS || *fa == 0.0 {
            return Step::Done(*ta);
        }
        *slope = (*fa - *fp) / (*ta - *tp);
        // NaN (no previous sample) or a rising field: plain sphere step.
        let step = if *slope < 0.0 { -*fa / *slope } else { *fa };
        *s = step.clamp(*fa, *stretch * *fa);
        if *s < *tol {
            return Step::Done(*ta);
        }
        *tn = *ta + *s;
        *iter += 1;
        Step::Eval(*tn)
    }

    fn bracket_next(&mut self) -> Step {
        let Refiner::Bracket { ta, fa, tb, fb, tol, iter, tm, .. } = self else { unreachable!() };
        if *iter >= MAX_BRACKET_STEPS || *tb - *ta <= *tol {
            return Step::Done(*ta);
        }
        let m = (*ta * *fb - *tb * *fa) / (*fb - *fa);
        // Fall back to bisection when false position degenerates.
        *tm = if m > *ta && m < *tb { m } else { 0.5 * (*ta + *tb) };
        *iter += 1;
        Step::Eval(*tm)
    }

    pub(crate) fn feed(&mut self, f: f32) -> Step {
        match self {
            Refiner::Secant { tp, fp, ta, fa, stretch, tol, tn, s, slope, .. } => {
                if f < 0.0 {
                    *self = Refiner::Bracket {
                        ta: *ta,
                        fa: *fa,
                        tb: *tn,
                        fb: f,
                        tol: *tol,
                        iter: 0,
                        tm: f32::NAN,
                        last_side: 0,
                    };
                    return self.bracket_next();
                }
                // No fall (or NaN, which would stop `secant_next`'s clamp):
                // the closest point found is kept.
                if f >= *fa || f.is_nan() {
                    return Step::Done(*ta);
                }
                // Where the field fell along the ray as the slope predicted,
                // it is locally linear (a grazing ray over a flat surface)
                // and a longer step is as safe as the last one: let the cap
                // grow. Otherwise start again from the short cap.
                let predicted = -*slope * *s;
                let linear = *slope < 0.0 && ((*fa - f) - predicted).abs() <= 0.1 * predicted;
                *stretch = if linear { (4.0 * *stretch).min(1e4) } else { MAX_SECANT_STRETCH };
                (*tp, *fp) = (*ta, *fa);
                (*ta, *fa) = (*tn, f);
                self.secant_next()
            }
            Refiner::Bracket { ta, fa, tb, fb, tm, last_side, .. } => {
                if f < 0.0 {
                    (*tb, *fb) = (*tm, f);
                    if *last_side == -1 {
                        *fa *= 0.5;
                    }
                    *last_side = -1;
                } else {
                    (*ta, *fa) = (*tm, f);
                    if f == 0.0 {
                        return Step::Done(*ta);
                    }
                    if *last_side == 1 {
                        *fb *= 0.5;
                    }
                    *last_side = 1;
                }
                self.bracket_next()
            }
        }
    }
}

/// Stores `new` over `*dst` whole, for lane loops that select each lane's
/// new state or keep its old one: x86 compilers turn a select stored back
/// where its other value was loaded (`x[l] = if c { new } else { x[l] }`)
/// into a masked store, which AMD processors take slowly, and the fence
/// between the selects and the store keeps them from it (see "Where the
/// time goes" in docs/benchmarks.md).
#[inline(always)]
pub(crate) fn store_whole<T: Copy>(dst: &mut T, new: T) {
    std::sync::atomic::compiler_fence(std::sync::atomic::Ordering::SeqCst);
    *dst = new;
}

/// Eight [`Refiner`]s in their secant phase, structure of arrays, for a
/// SIMD driver: [`SecantLanes::feed`] is the `Secant` arm of
/// [`Refiner::feed`] (with [`Refiner`]'s `secant_next`) lane by lane, with
/// the same arithmetic in the same order and selects for branches, so the
/// lanes ask for the points and end at the `t` of the scalar refiner bit
/// for bit. A lane fed a value below zero, which starts the bracket
/// phase, goes to its scalar refiner ([`SecantLanes::get`], taken before
/// the feed).
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct SecantLanes {
    tp: [f32; 8],
    fp: [f32; 8],
    ta: [f32; 8],
    fa: [f32; 8],
    stretch: [f32; 8],
    tol: [f32; 8],
    iter: [u32; 8],
    tn: [f32; 8],
    s: [f32; 8],
    slope: [f32; 8],
}

impl SecantLanes {
    /// Puts refiner `r`, in its secant phase, in lane `l`; false (and
    /// nothing changed) for a refiner in its bracket phase.
    #[inline(always)]
    pub(crate) fn set(&mut self, l: usize, r: &Refiner) -> bool {
        let Refiner::Secant { tp, fp, ta, fa, stretch, tol, iter, tn, s, slope } = *r else {
            return false;
        };
        (self.tp[l], self.fp[l], self.ta[l], self.fa[l], self.stretch[l]) = (tp, fp, ta, fa, stretch);
        (self.tol[l], self.iter[l], self.tn[l], self.s[l], self.slope[l]) = (tol, iter, tn, s, slope);
        true
    }

    /// The refiner of lane `l`.
    pub(crate) fn get(&self, l: usize) -> Refiner {
        Refiner::Secant {
            tp: self.tp[l],
            fp: self.fp[l],
            ta: self.ta[l],
            fa: self.fa[l],
            stretch: self.stretch[l],
            tol: self.tol[l],
            iter: self.iter[l],
            tn: self.tn[l],
            s: self.s[l],
            slope: self.slope[l],
        }
    }

    /// The point lane `l` asks for next (`Step::Eval`).
    #[inline(always)]
    pub(crate) fn next_t(&self, l: usize) -> f32 {
        self.tn[l]
    }

    /// Feeds the lanes of `lanes` the values `f` at the points they asked
    /// for. Returns `(go, done, t)`: the lanes that ask for another point
    /// (at [`SecantLanes::next_t`]), those whose refinement is done, and
    /// the refined `t` of those. The other lanes of `lanes`, those fed a
    /// value below zero, go to their scalar refiners, which the driver
    /// must take ([`SecantLanes::get`]) before this call: it leaves their
    /// state, as that of the lanes done, unspecified.
    ///
    /// Every lane's state is stored whole: x86 compilers turn a select
    /// stored back where its other value was loaded into a masked store,
    /// which AMD processors take slowly.
    #[inline(always)]
    pub(crate) fn feed(&mut self, lanes: u8, f: &[f32; 8]) -> (u8, u8, [f32; 8]) {
        let (mut go, mut done, mut t_done) = ([0u32; 8], [0u32; 8], [0.0f32; 8]);
        for l in 0..8 {
            let on = (lanes >> l) & 1 != 0;
            let f = f[l];
            let (ta, fa) = (self.ta[l], self.fa[l]);
            let (stretch, tol, iter, tn, s, slope) =
                (self.stretch[l], self.tol[l], self.iter[l], self.tn[l], self.s[l], self.slope[l]);
            // `Refiner::feed`: below zero is not for these lanes; no fall
            // (or NaN) ends the refinement where it was.
            let scalar = f < 0.0;
            let stays = (f >= fa) | f.is_nan();
            let predicted = -slope * s;
            let linear = (slope < 0.0) & (((fa - f) - predicted).abs() <= 0.1 * predicted);
            let stretch2 = if linear { (4.0 * stretch).min(1e4) } else { MAX_SECANT_STRETCH };
            let (tp2, fp2, ta2, fa2) = (ta, fa, tn, f);
            // `secant_next` from there.
            let capped = (iter >= MAX_SECANT_STEPS) | (fa2 == 0.0);
            let slope2 = (fa2 - fp2) / (ta2 - tp2);
            let step = if slope2 < 0.0 { -fa2 / slope2 } else { fa2 };
            // `f32::clamp(fa2, stretch2·fa2)`, without its assertion
            // (fa2 >= 0 here, so the bounds are in order).
            let hi = stretch2 * fa2;
            let mut s2 = if step < fa2 { fa2 } else { step };
            s2 = if s2 > hi { hi } else { s2 };
            let short = s2 < tol;
            let moved = on & !scalar & !stays;
            let asks = moved & !capped & !short;
            // The state of the lanes that go on (what `feed` and then
            // `secant_next` leave in the refiner), in every lane.
            (self.tp[l], self.fp[l], self.ta[l], self.fa[l]) = (tp2, fp2, ta2, fa2);
            (self.stretch[l], self.slope[l], self.s[l]) = (stretch2, slope2, s2);
            (self.tn[l], self.iter[l]) = (ta2 + s2, iter + 1);
            t_done[l] = if moved { ta2 } else { ta };
            go[l] = (asks as u32) << l;
            done[l] = ((on & !scalar & (stays | capped | short)) as u32) << l;
        }
        (go.iter().fold(0, |a, &b| a | b) as u8, done.iter().fold(0, |a, &b| a | b) as u8, t_done)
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
/// `MAX_SECANT_STRETCH` (8) of them, a cap that grows while the field falls
/// as linearly as predicted (grazing rays over flat surfaces). A step that lands inside (`f < 0`)
/// brackets the surface, and false position (Illinois) narrows the bracket
/// to the tolerance; the outside end is returned, so the point never lies
/// past the surface. A step that does not reduce `f` means the ray passes
/// the surface without crossing it (a near miss within ε); the closest
/// point found is kept.
pub fn refine(field: &mut Field<'_>, ray: &Ray, prev: (f32, f32), cur: (f32, f32)) -> f32 {
    let (mut r, mut s) = Refiner::start(prev, cur);
    loop {
        match s {
            Step::Eval(t) => s = r.feed(field.distance(ray.at(t))),
            Step::Done(t) => return t,
        }
    }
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

    /// The normals `Field::surface` computes without the tree walk (planes
    /// under material tags, translated spheres and boxes) are the tree's
    /// (`Shape::gradient`) bit for bit.
    #[test]
    fn shortcut_normals_are_the_trees() {
        use crate::test_rng::Rng;
        use spheretrace_core::{cuboid, Material};
        let ground = plane(Vec3::new(0.3, 1.0, -0.2), 0.4).material(Material::DEFAULT);
        let shape = ground.clone()
            | sphere(0.7).translate(1.0, 2.0, 0.5)
            | cuboid(Vec3::new(0.4, 0.6, 0.3)).translate(-1.5, 1.0, 0.0)
            | plane(Vec3::Y, 0.0);
        let mut f = Field::new(&shape);
        let children: Vec<Shape> = match shape.node() {
            Node::Union(v) => v.clone(),
            _ => unreachable!("a union"),
        };
        let mut rng = Rng(5);
        let delta = 1e-3;
        for i in 0..2000 {
            let w = i % children.len();
            // Points near the child's surface, and some with zero components.
            let mut p = rng.v(3.0);
            if i % 7 == 0 {
                p.x = if i % 2 == 0 { 0.0 } else { -0.0 };
            }
            let (n, _) = f.surface(p, NormalMethod::Central { delta }, false, w as u32);
            let tree = children[w].gradient(p, delta).normalize_or_zero();
            assert_eq!(n.to_array().map(f32::to_bits), tree.to_array().map(f32::to_bits), "child {w} at {p}");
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

    /// `SecantLanes` asks for the scalar refiner's points, with its state,
    /// and ends at its `t`, bit for bit, on random refinements fed a field
    /// that falls to the surface, bent, overshooting or NaN now and then;
    /// the lanes fed a value below zero go back to the refiner as it was.
    #[test]
    fn secant_lanes_refine_as_the_refiner() {
        use crate::test_rng::Rng;
        let mut rng = Rng(17);
        let (mut ended, mut handed_back, mut asked) = (0, 0, 0);
        for _ in 0..4000 {
            // Eight refiners from random hits, each fed until done, the
            // lanes beside the scalar refiners.
            let mut scalar = Vec::new();
            let mut lanes = SecantLanes::default();
            let mut on = 0u8;
            let mut surfaces = [0.0f32; 8];
            for (l, surface) in surfaces.iter_mut().enumerate() {
                let t = rng.f(0.5, 50.0);
                let d = rng.f(0.0, 2e-3);
                let prev = if rng.f(0.0, 1.0) < 0.2 {
                    (f32::NAN, f32::NAN)
                } else {
                    (t - rng.f(0.0, 0.1), d + rng.f(-1e-3, 0.1))
                };
                *surface = t + d * rng.f(0.5, 3.0);
                let (r, step) = Refiner::start(prev, (t, d));
                if let Step::Eval(x) = step {
                    assert!(lanes.set(l, &r));
                    assert_eq!(lanes.next_t(l).to_bits(), x.to_bits());
                    on |= 1 << l;
                }
                scalar.push(r);
            }
            while on != 0 {
                let mut f = [0.0f32; 8];
                for (l, v) in f.iter_mut().enumerate() {
                    // A field that falls to the surface, bent or noisy now
                    // and then, sometimes NaN.
                    let x = lanes.next_t(l) - surfaces[l];
                    *v = match rng.f(0.0, 1.0) {
                        u if u < 0.02 => f32::NAN,
                        u if u < 0.3 => -x * rng.f(0.5, 1.5),
                        _ => -x,
                    };
                }
                // The lanes fed a value below zero go back to their
                // scalar refiners, taken before the feed.
                let taken: Vec<String> = (0..8).map(|l| format!("{:?}", lanes.get(l))).collect();
                let (go, done, t_done) = lanes.feed(on, &f);
                assert_eq!(go & done, 0);
                for l in 0..8 {
                    if on & (1 << l) == 0 {
                        continue;
                    }
                    let before = scalar[l];
                    match scalar[l].feed(f[l]) {
                        Step::Eval(x) if matches!(scalar[l], Refiner::Secant { .. }) => {
                            assert!(go & (1 << l) != 0, "lane {l}: {before:?} fed {}", f[l]);
                            assert_eq!(lanes.next_t(l).to_bits(), x.to_bits());
                            assert_eq!(format!("{:?}", lanes.get(l)), format!("{:?}", scalar[l]));
                            asked += 1;
                        }
                        Step::Done(t) if done & (1 << l) != 0 => {
                            assert_eq!(t_done[l].to_bits(), t.to_bits(), "lane {l}: {before:?} fed {}", f[l]);
                            on &= !(1 << l);
                            ended += 1;
                        }
                        other => {
                            // The bracket phase: the lane goes back to the
                            // refiner taken before the feed.
                            assert!((go | done) & (1 << l) == 0, "lane {l}: {before:?} fed {}: {other:?}", f[l]);
                            assert!(f[l] < 0.0);
                            assert_eq!(taken[l], format!("{before:?}"));
                            on &= !(1 << l);
                            handed_back += 1;
                        }
                    }
                }
            }
        }
        assert!(ended > 5000 && handed_back > 1000 && asked > 5000, "{ended} {handed_back} {asked}");
        // A NaN from the field ends the refinement at the last point
        // (it used to reach `f32::clamp` and panic).
        let (mut r, step) = Refiner::start((0.9, 0.1), (1.0, 1e-3));
        assert!(matches!(step, Step::Eval(_)));
        assert!(matches!(r.feed(f32::NAN), Step::Done(t) if t == 1.0));
    }

    /// `plain_refines` is the tracer's own decision to refine, and the
    /// refinement a driver then runs from `Refiner::start` asks for the
    /// tracer's points and ends in its result, on random plain states of
    /// Hart and relaxed marching (rejected relaxed steps, values at and
    /// around ε, negative values, the first value).
    #[test]
    fn plain_refines_is_the_tracers_decision() {
        use crate::test_rng::Rng;
        let mut rng = Rng(9);
        let mut refined = 0;
        for i in 0..20_000 {
            let eps = 1e-3;
            let mode = if i % 2 == 0 { MarchMode::Hart } else { MarchMode::Relaxed };
            let p = MarchParams { mode, ..params(eps) };
            let (mut tracer, mut s) = Tracer::start_plain(0.0, 0.5, 20.0, &p);
            s.t = rng.f(1.0, 10.0);
            if i % 5 != 0 {
                let d_prev = rng.f(0.0, 0.05);
                s.prev = (s.t - rng.f(0.0, 0.05), d_prev);
                s.step = if mode == MarchMode::Relaxed { rng.f(0.0, 0.08) } else { d_prev };
                s.omega = if mode == MarchMode::Relaxed { [1.0, 1.35, RELAXATION][i % 3] } else { 1.0 };
                s.check = i % 7 != 0;
                s.steps = 1 + (i % 40) as u32;
            }
            let d = match i % 4 {
                0 => eps * rng.f(0.0, 1.0),
                1 if i % 3 == 0 => eps,
                1 => eps * rng.f(0.9, 1.1),
                2 => rng.f(-0.01, 0.002),
                _ => rng.f(0.0, 0.05),
            };
            tracer.set_plain(&s);
            let next = tracer.feed(d, 1.0, &p);
            let refines = plain_refines(&s, d, p.epsilon_at(s.t));
            assert_eq!(
                refines,
                matches!(tracer.phase, Phase::Refine(_)) || matches!(next, Next::Done(m) if m.is_hit()),
                "{s:?}, d {d}"
            );
            if !refines {
                continue;
            }
            refined += 1;
            // The driver's refinement, step by step against the tracer's,
            // on a field that falls linearly to a surface just beyond.
            let surface = s.t + d.max(0.0) + rng.f(0.0, 2e-3);
            let f = |t: f32| surface - t;
            let (mut r, mut step) = Refiner::start(s.prev, (s.t, d));
            let mut next = next;
            loop {
                match (step, next) {
                    (Step::Eval(a), Next::Eval(b)) => {
                        assert_eq!(a.to_bits(), b.to_bits());
                        step = r.feed(f(a));
                        next = tracer.feed(f(b), 1.0, &p);
                    }
                    (Step::Done(t), Next::Done(m)) => {
                        assert!(m.is_hit() && m.t.to_bits() == t.to_bits() && m.steps == s.steps, "{m:?} vs {t}");
                        break;
                    }
                    (a, b) => panic!("driver {a:?}, tracer {b:?}"),
                }
            }
        }
        assert!(refined > 3000, "{refined}");
    }

    /// A ray that passes a translated sphere farther than ε (but within the
    /// grazing pad of 4ε) can neither hit it nor find it by the
    /// closest-approach search: its interval bound leaves the sphere out,
    /// and the ray misses without an evaluation. Nearer than ε it hits.
    #[test]
    fn grazing_miss_past_a_sphere_costs_nothing() {
        let s = sphere(1.0).translate(0.0, 0.0, -1.0) | sphere(0.5).translate(6.0, 0.0, 0.0);
        let eps = 1e-3;
        for (gap, hit) in [(1.5 * eps, false), (3.0 * eps, false), (0.5 * eps, true), (-0.1, true)] {
            let mut f = Field::new(&s);
            let ray = Ray { origin: Vec3::new(1.0 + gap, 0.0, 5.0), dir: Vec3::NEG_Z };
            let m = march(&mut f, &ray, &params(eps));
            assert_eq!(m.is_hit(), hit, "gap {gap}: {m:?}");
            if !hit {
                assert_eq!((m.outcome, m.steps, f.evaluations()), (Outcome::Miss, 0, 0), "gap {gap}");
            }
        }
        // Within the pad the box test alone keeps a child without a
        // primitive bound (here a torus): such a ray is marched.
        let t = spheretrace_core::torus(1.0, 0.2).translate(0.0, 0.0, -1.0) | sphere(0.5).translate(6.0, 0.0, 0.0);
        let mut f = Field::new(&t);
        let ray = Ray { origin: Vec3::new(0.0, 0.2 + 3.0 * eps, 5.0), dir: Vec3::NEG_Z };
        let m = march(&mut f, &ray, &params(eps));
        assert!(!m.is_hit() && f.evaluations() > 0, "{m:?}");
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
