//! Packet marching: eight rays at a time, with SIMD evaluations of the
//! compiled programs and per-tile pruning of the objects.
//!
//! For each 32×32 tile of the image, [`PacketTracer::tile_candidates`]
//! collects from the bounding-volume hierarchy the children
//! of the root union whose boxes (grown by the widest ε) can meet the
//! tile's frustum: the four planes through the eye (or, orthographic, along
//! the view direction) and the tile's pixel corners; each 8×8 sub-tile then
//! keeps those of them that meet its own frustum
//! ([`PacketTracer::tile_candidates_within`]). Every ray through a tile
//! lies inside its frustum, supersamples included, so the objects left out
//! cannot matter to any of them. [`PacketTracer::trace`] then marches the
//! sub-tile's rays eight at a time:
//!
//! 1. Each ray is clipped to the shape's box and, from the tile's
//!    candidates, marks the children it can come near (box grown by the
//!    grazing pad, and interval bound below ε: a translated primitive
//!    the ray passes farther than ε from costs it nothing; each candidate
//!    against eight rays at a time by `cull::ChildLanes::rays_meeting`,
//!    which decides as `child::child_meets_segment` does): exactly the set
//!    [`Field::restrict_to_segment_list`](crate::march::Field::restrict_to_segment_list)
//!    would give the ray alone. Rays that meet none are misses.
//! 2. Eight lanes march eight rays; a lane whose ray is done takes the next
//!    ray of the tile at once, so a few slow grazing rays do not hold up
//!    the others.
//! 3. Each step evaluates the candidates' programs on all eight lanes at
//!    once ([`Evaluator::eval_chunk`], or inline for a lone sphere), with
//!    the single-ray culling rule applied lane by lane: in child order,
//!    each child whose box is nearer than the best value so far. A child
//!    no live lane needs is not evaluated.
//! 4. Each lane has its own [`Tracer`], the same state machine the
//!    single-ray marcher drives, so for exact fields a lane takes the very
//!    steps the single-ray marcher would, and the hit mask and depths
//!    match it (the engines tests check this on every built-in scene). The
//!    plain steps outside solids, nearly all of them, Hart or relaxed, are
//!    taken here in SIMD from a structure-of-arrays copy of the tracers'
//!    state (`march::Plain`, with the tracer's own rule
//!    `march::plain_step`), from each ray's first value on. A hit that a
//!    plain step finds is refined here too, by the tracer's own refiner
//!    (`march::Refiner`, started as `march::plain_refines` says the tracer
//!    would start it). A lane is handed back to its tracer for the rest (a
//!    start inside a solid, a rejected relaxed step, closest-approach
//!    searches, the step limit, the segment's end).
//! 5. Normals at hits on translated spheres and boxes, and on planes, are
//!    computed eight at a time (`PacketTracer::normals`) with the
//!    arithmetic of the single-ray code; the other normals and the
//!    materials come from that code
//!    ([`Field::surface`](crate::march::Field::surface)), so the packet
//!    engine's images are those of the single-ray engines bit for bit.
//!
//! Rays that miss the shape's box, and tiles whose frustum meets no object,
//! cost no evaluation. The whole marcher is compiled twice, for the
//! target's baseline and with AVX2 and FMA, and the second is chosen at run
//! time when the CPU has them.

use glam::{Vec3, Vec3A};
use spheretrace_core::aabb::Aabb;
use spheretrace_core::primitives::Primitive;
use spheretrace_core::program::{sphere_lanes, Backend, Evaluator, LANES};

use crate::camera::{Footprint, Ray, RayGenerator};
use crate::child::ChildBound;
use crate::cull::{self, ChildLanes, RayLanes, SegmentLanes};
use crate::march::Field;
use crate::march::{
    plain_refines, plain_step, store_whole, March, MarchParams, Next, Outcome, Plain, PreparedField, Refiner,
    SecantLanes, Step, Tracer,
};
use crate::scene::{Epsilon, MarchMode};
use crate::shade::{plane_keeps_lit, soft_shadow_start, ShadowRay, SoftShadow, SoftShadowLanes};

/// A candidate of the current packet: a child and the lanes it matters to
/// (`u32::MAX` in the lanes whose live ray needs it, 0 elsewhere: masks
/// the SIMD code can use as they are), with what a step needs of the child
/// at hand: its box, `1/L` and, for a lone sphere, its offset and radius
/// (evaluated without the program's dispatch).
#[derive(Clone, Copy, Debug)]
struct Candidate {
    child: u32,
    lanes: [u32; LANES],
    min: [f32; 3],
    max: [f32; 3],
    inv_lipschitz: f32,
    /// `Child::skips_box_test`: the culling rule takes this child wherever
    /// the best value is positive.
    boxless: bool,
    sphere: Option<(Vec3, f32)>,
    /// For a lone plane, its normal and offset (inline in the AVX2 code).
    plane: Option<(Vec3, f32)>,
}

impl Candidate {
    fn new(data: &PreparedField, child: u32, lanes: [u32; LANES]) -> Candidate {
        let c = &data.children[child as usize];
        let progs = data.programs.as_ref().expect("compiled");
        Candidate {
            child,
            lanes,
            min: c.min.to_array(),
            max: c.max.to_array(),
            inv_lipschitz: c.inv_lipschitz,
            boxless: c.skips_box_test(),
            sphere: progs.children[child as usize].single_sphere(),
            plane: progs.children[child as usize].single_plane(),
        }
    }
}

/// Per-thread packet marcher over shared [`PreparedField`] data, which
/// must have been compiled ([`PreparedField::new`] with `compile`).
pub struct PacketTracer<'a> {
    data: &'a PreparedField,
    evaluator: Evaluator,
    backend: Backend,
    /// The current tile's candidate children, in child order, and the same
    /// eight to a group.
    tile: Vec<u32>,
    tile_groups: Vec<ChildLanes>,
    packet: Vec<Candidate>,
    /// Scratch of [`PacketTracer::trace`]: per ray its candidate bits and
    /// segment (box entry, start and end; a shadow ray's start and end),
    /// the rays still to march, and the tile candidate of each packet
    /// candidate.
    masks: Vec<u64>,
    segments: Vec<(f32, f32, f32)>,
    queue: Vec<u32>,
    slots: Vec<u32>,
    /// Scratch: the candidates some ray of the tile needs, and the rays
    /// that hit.
    needed: Vec<u64>,
    hits: Vec<u32>,
    /// Scratch of [`PacketTracer::soft_shadows`]: the rays' restrictions.
    shadow_lists: Vec<u32>,
    /// Scratch of [`PacketTracer::soft_shadows`]: per child, its place
    /// among the candidates (`NONE` between calls).
    slot_of: Vec<u32>,
    evaluations: u64,
}

impl<'a> PacketTracer<'a> {
    /// # Panics
    /// If `data` holds no programs.
    pub fn new(data: &'a PreparedField) -> PacketTracer<'a> {
        PacketTracer::with_evaluator(data, Evaluator::new())
    }

    /// [`PacketTracer::new`] whose SIMD code is that of `evaluator`'s
    /// backend.
    fn with_evaluator(data: &'a PreparedField, evaluator: Evaluator) -> PacketTracer<'a> {
        assert!(data.is_compiled(), "the packet marcher needs compiled programs");
        PacketTracer {
            data,
            backend: evaluator.backend(),
            evaluator,
            tile: Vec::new(),
            tile_groups: Vec::new(),
            packet: Vec::new(),
            masks: Vec::new(),
            segments: Vec::new(),
            queue: Vec::new(),
            slots: Vec::new(),
            needed: Vec::new(),
            hits: Vec::new(),
            shadow_lists: Vec::new(),
            slot_of: Vec::new(),
            evaluations: 0,
        }
    }

    /// Whether the current tile's frustum meets no object
    /// ([`PacketTracer::tile_candidates`]): every ray through it misses
    /// without an evaluation.
    pub fn tile_meets_nothing(&self) -> bool {
        !self.data.children.is_empty() && self.tile.is_empty()
    }

    /// Field evaluations (points, one per live lane) so far.
    pub fn evaluations(&self) -> u64 {
        self.evaluations
    }

    /// Collects the children that rays through the pixel rectangle
    /// `[x0, x1] × [y0, y1]` (continuous pixel coordinates) can meet
    /// within `pad` of their boxes.
    pub fn tile_candidates(&mut self, camera: &RayGenerator, (x0, y0): (f32, f32), (x1, y1): (f32, f32), pad: f32) {
        self.tile_candidates_within(camera, (x0, y0), (x1, y1), pad, None);
    }

    /// The current tile's candidates ([`PacketTracer::tile_candidates`]), in
    /// child order.
    pub fn candidates(&self) -> &[u32] {
        &self.tile
    }

    /// [`PacketTracer::tile_candidates`] among `within` (in child order),
    /// the candidates of a rectangle containing this one, when given: the
    /// same set, without searching the hierarchy again.
    pub fn tile_candidates_within(
        &mut self,
        camera: &RayGenerator,
        (x0, y0): (f32, f32),
        (x1, y1): (f32, f32),
        pad: f32,
        within: Option<&[u32]>,
    ) {
        self.tile.clear();
        let data = self.data;
        if data.children.is_empty() {
            return;
        }
        let corners = [camera.ray(x0, y0), camera.ray(x1, y0), camera.ray(x1, y1), camera.ray(x0, y1)];
        let centre = camera.ray(0.5 * (x0 + x1), 0.5 * (y0 + y1));
        // Planes (n, o): inside where n·(p - o) >= 0.
        let mut planes = [(Vec3A::ZERO, Vec3A::ZERO); 4];
        for k in 0..4 {
            let (a, b) = (corners[k], corners[(k + 1) % 4]);
            let (n, o) = if camera.is_orthographic() {
                ((b.origin - a.origin).cross(a.dir), a.origin)
            } else {
                (a.dir.cross(b.dir), a.origin)
            };
            let n = n.normalize_or_zero();
            let probe = if camera.is_orthographic() { centre.origin - o } else { centre.dir };
            let n = if n.dot(probe) < 0.0 { -n } else { n };
            planes[k] = (n.into(), o.into());
        }
        // A little slack for rounding in the plane tests.
        let pad = Vec3A::splat(pad.max(0.0) * 1.001 + 1e-5);
        let test = |min: Vec3A, max: Vec3A| {
            let (min, max) = (min - pad, max + pad);
            planes.iter().all(|&(n, o)| {
                let far = Vec3A::select(n.cmpge(Vec3A::ZERO), max, min);
                let slack = 1e-5 * (1.0 + far.abs().max_element() + o.abs().max_element());
                n.dot(far - o) >= -slack
            })
        };
        let keep = |i: u32| {
            let (min, max) = data.boxes[i as usize];
            !(min.is_finite() && max.is_finite()) || test(min, max)
        };
        match (within, &data.bvh) {
            (Some(list), _) => self.tile.extend(list.iter().copied().filter(|&i| keep(i))),
            (None, Some(bvh)) => {
                self.tile.extend_from_slice(&bvh.unbounded);
                bvh.collect(&data.boxes, test, &mut self.tile);
                self.tile.sort_unstable();
            }
            (None, None) => self.tile.extend((0..data.boxes.len() as u32).filter(|&i| keep(i))),
        }
        self.tile_groups.clear();
        cull::group(&data.children, &self.tile, &mut self.tile_groups);
    }

    /// Marches `rays` (any number; a tile's worth is best) through the
    /// field with `params`, eight at a time, and writes their marches to
    /// `out` in order. The tile's candidates must have been collected for
    /// a rectangle containing the rays.
    pub fn trace(&mut self, rays: &[Ray], params: &MarchParams, out: &mut Vec<March>) {
        match self.backend {
            #[cfg(target_arch = "x86_64")]
            // SAFETY: the evaluator's backend is AVX2 only when the CPU has
            // AVX2 and FMA (`Backend::is_available`).
            Backend::Avx2 => unsafe { trace_avx2(self, rays, params, out) },
            _ => trace_impl::<false>(self, rays, params, &[], out),
        }
    }

    /// Marches rays that go anywhere, ray `i` with `params` but its own
    /// pixel footprint `footprints[i]` (mirror rays, each as wide as its
    /// pixel's cone where it leaves the surface): the marches of
    /// [`march`](crate::march::march) with those parameters, bit for bit.
    /// Every child is a candidate; the primary rays' candidates are kept.
    /// Returns `false`, leaving `out` empty, for a field searched through
    /// its hierarchy.
    ///
    /// # Panics
    /// If the slices differ in length.
    pub(crate) fn trace_anywhere(
        &mut self,
        rays: &[Ray],
        params: &MarchParams,
        footprints: &[Footprint],
        out: &mut Vec<March>,
    ) -> bool {
        assert_eq!(rays.len(), footprints.len(), "trace_anywhere: slices differ in length");
        out.clear();
        if self.data.bvh.is_some() {
            return false;
        }
        let saved = (std::mem::take(&mut self.tile), std::mem::take(&mut self.tile_groups));
        self.tile.extend(0..self.data.children.len() as u32);
        cull::group(&self.data.children, &self.tile, &mut self.tile_groups);
        match self.backend {
            #[cfg(target_arch = "x86_64")]
            // SAFETY: as in `trace`.
            Backend::Avx2 => unsafe { trace_anywhere_avx2(self, rays, params, footprints, out) },
            _ => trace_impl::<true>(self, rays, params, footprints, out),
        }
        (self.tile, self.tile_groups) = saved;
        true
    }
}

impl PacketTracer<'_> {
    /// The soft-shadow visibilities of `rays` (shadow ray and factor `k`),
    /// eight at a time with SIMD evaluations: the values of
    /// [`soft_shadow`](crate::shade::soft_shadow) bit for bit (the same
    /// segment and restriction, from `field`, the same culling rule lane by
    /// lane and the same state machine). Replaces `out`. Shadow rays whose
    /// restriction falls back to the whole hierarchy are traced one at a
    /// time.
    pub(crate) fn soft_shadows(
        &mut self,
        field: &mut Field<'_>,
        rays: &[(ShadowRay, f32)],
        improved: bool,
        out: &mut Vec<f32>,
    ) {
        match self.backend {
            #[cfg(target_arch = "x86_64")]
            // SAFETY: as in `trace`.
            Backend::Avx2 => unsafe { soft_shadows_avx2(self, field, rays, improved, out) },
            _ => soft_shadows_impl(self, field, rays, improved, out),
        }
    }
}

impl PacketTracer<'_> {
    /// The unit normals by central differences (step `delta`) at the hits
    /// of `marches` (of `rays`) whose deciding child is a translated sphere
    /// or box, or a plane, eight at a time: the values of
    /// [`Field::surface`](crate::march::Field::surface) bit for bit (the
    /// same arithmetic, lane by lane). The other entries of `out`, which it
    /// replaces, are NaN.
    pub(crate) fn normals(&mut self, rays: &[Ray], marches: &[March], delta: f32, out: &mut Vec<Vec3>) {
        match self.backend {
            #[cfg(target_arch = "x86_64")]
            // SAFETY: as in `trace`.
            Backend::Avx2 => unsafe { normals_avx2(self.data, rays, marches, delta, out) },
            _ => normals_impl(self.data, rays, marches, delta, out),
        }
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
fn normals_avx2(data: &PreparedField, rays: &[Ray], marches: &[March], delta: f32, out: &mut Vec<Vec3>) {
    normals_impl(data, rays, marches, delta, out)
}

/// Up to eight hits for [`normals_lanes`]: the point `q = p + offset` in
/// the primitive's frame, its size (the radius in `size[0]`, or the half
/// extents) and whether it is a sphere (`u32::MAX`) or a box (0).
#[derive(Clone, Copy, Default)]
struct NormalLanes {
    q: [Lanes; 3],
    size: [Lanes; 3],
    sphere: [u32; LANES],
    slot: [usize; LANES],
    n: usize,
}

#[inline(always)]
fn normals_impl(data: &PreparedField, rays: &[Ray], marches: &[March], delta: f32, out: &mut Vec<Vec3>) {
    out.clear();
    out.resize(marches.len(), Vec3::NAN);
    let mut g = NormalLanes::default();
    let mut planes = PlaneLanes::default();
    for (k, (ray, m)) in rays.iter().zip(marches).enumerate() {
        if !m.is_hit() || m.winner == NONE {
            continue;
        }
        let child = &data.children[m.winner as usize];
        if let Some(plane) = &child.plane {
            // As `Field::surface`: at the hit point itself.
            let (q, l) = (ray.at(m.t), planes.n);
            for a in 0..3 {
                (planes.q[a][l], planes.normal[a][l]) = (q[a], plane.normal[a]);
            }
            (planes.offset[l], planes.slot[l]) = (plane.offset, k);
            planes.n += 1;
            if planes.n == LANES {
                plane_normals_lanes(&planes, delta, out);
                planes.n = 0;
            }
            continue;
        }
        let (o, size, sphere) = match &child.bound {
            ChildBound::Translated(o, Primitive::Sphere(s)) => (*o, Vec3::new(s.radius, 0.0, 0.0), u32::MAX),
            ChildBound::Translated(o, Primitive::Cuboid(b)) => (*o, b.half, 0),
            _ => continue,
        };
        // As `Field::surface`: the hit point, then the primitive's frame.
        let q = ray.at(m.t) + o;
        let l = g.n;
        for a in 0..3 {
            (g.q[a][l], g.size[a][l]) = (q[a], size[a]);
        }
        (g.sphere[l], g.slot[l]) = (sphere, k);
        g.n += 1;
        if g.n == LANES {
            normals_lanes(&g, delta, out);
            g.n = 0;
        }
    }
    if g.n > 0 {
        normals_lanes(&g, delta, out);
    }
    if planes.n > 0 {
        plane_normals_lanes(&planes, delta, out);
    }
}

/// Up to eight hits on planes for [`plane_normals_lanes`]: the hit points
/// and the planes' normals and offsets.
#[derive(Clone, Copy, Default)]
struct PlaneLanes {
    q: [Lanes; 3],
    normal: [Lanes; 3],
    offset: Lanes,
    slot: [usize; LANES],
    n: usize,
}

/// `central_difference` of the planes' distances `dot(x, n) - h` at the
/// lanes' points, then `normalize_or_zero`, with glam's arithmetic: `x`
/// is `q + dx` and `q - dx` component by component (a plane's value, unlike
/// a sphere's, can see the sign of a zero component).
#[inline(always)]
#[allow(clippy::needless_range_loop)] // lane loops, as elsewhere
fn plane_normals_lanes(g: &PlaneLanes, delta: f32, out: &mut [Vec3]) {
    let mut grad = [[0.0; LANES]; 3];
    for (a, grad) in grad.iter_mut().enumerate() {
        let mut dx = [0.0; 3];
        dx[a] = delta;
        for l in 0..LANES {
            let (q, n) = ([g.q[0][l], g.q[1][l], g.q[2][l]], [g.normal[0][l], g.normal[1][l], g.normal[2][l]]);
            let plus = [q[0] + dx[0], q[1] + dx[1], q[2] + dx[2]];
            let minus = [q[0] - dx[0], q[1] - dx[1], q[2] - dx[2]];
            let f0 = (plus[0] * n[0]) + (plus[1] * n[1]) + (plus[2] * n[2]) - g.offset[l];
            let f1 = (minus[0] * n[0]) + (minus[1] * n[1]) + (minus[2] * n[2]) - g.offset[l];
            grad[l] = (f0 - f1) / (2.0 * delta);
        }
    }
    for l in 0..g.n {
        out[g.slot[l]] = Vec3::new(grad[0][l], grad[1][l], grad[2][l]).normalize_or_zero();
    }
}

/// `central_difference` of the sphere's or box's distance at the lanes'
/// points, then `normalize_or_zero`, with glam's arithmetic.
#[inline(always)]
#[allow(clippy::needless_range_loop)] // lane loops, as elsewhere
fn normals_lanes(g: &NormalLanes, delta: f32, out: &mut [Vec3]) {
    let mut grad = [[0.0; LANES]; 3];
    for a in 0..3 {
        let mut f = [[0.0; LANES]; 2];
        for (side, h) in [delta, -delta].into_iter().enumerate() {
            // `q ± dx` with `dx = delta·e_a`: the other components gain
            // +0.0 here where `q - dx` subtracts 0.0, which differ only in
            // the sign of a zero and so in no value below (squares and
            // absolute values).
            let mut dx = [0.0; 3];
            dx[a] = h;
            for l in 0..LANES {
                let x = [g.q[0][l] + dx[0], g.q[1][l] + dx[1], g.q[2][l] + dx[2]];
                f[side][l] = cull::sphere_or_box(x, [g.size[0][l], g.size[1][l], g.size[2][l]], g.sphere[l] != 0);
            }
        }
        for l in 0..LANES {
            grad[a][l] = (f[0][l] - f[1][l]) / (2.0 * delta);
        }
    }
    for l in 0..g.n {
        let v = Vec3::new(grad[0][l], grad[1][l], grad[2][l]);
        out[g.slot[l]] = v.normalize_or_zero();
    }
}

impl PacketTracer<'_> {
    /// The unrestricted field at `points`, eight at a time: the values of
    /// [`Field::value`] bit for bit (every child, in child order, by the
    /// same culling rule). Replaces `out`. Returns `false`, leaving `out`
    /// empty, for a field searched through its hierarchy, whose order this
    /// does not follow.
    pub(crate) fn eval_points(&mut self, points: &[Vec3], out: &mut Vec<f32>) -> bool {
        match self.backend {
            #[cfg(target_arch = "x86_64")]
            // SAFETY: as in `trace`.
            Backend::Avx2 => unsafe { eval_points_avx2(self, points, out) },
            _ => eval_points_impl(self, points, out),
        }
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
fn eval_points_avx2(pt: &mut PacketTracer<'_>, points: &[Vec3], out: &mut Vec<f32>) -> bool {
    eval_points_impl(pt, points, out)
}

#[inline(always)]
fn eval_points_impl(pt: &mut PacketTracer<'_>, points: &[Vec3], out: &mut Vec<f32>) -> bool {
    out.clear();
    if pt.data.bvh.is_some() {
        return false;
    }
    // Every child on every lane (the primary candidates are kept).
    let saved = std::mem::take(&mut pt.packet);
    let data = pt.data;
    pt.packet.extend((0..data.children.len() as u32).map(|c| Candidate::new(data, c, [u32::MAX; LANES])));
    for chunk in points.chunks(LANES) {
        let mut p = [[0.0; LANES]; 3];
        for l in 0..LANES {
            // A short last chunk repeats its last point.
            let q = chunk[l.min(chunk.len() - 1)];
            (p[0][l], p[1][l], p[2][l]) = (q.x, q.y, q.z);
        }
        pt.evaluations += chunk.len() as u64;
        let (mut d, winners) = eval_packet(pt, &p);
        if let Some(inv_l) = inv_l_lanes(data, &winners) {
            for l in 0..LANES {
                d[l] /= inv_l[l];
            }
        }
        out.extend_from_slice(&d[..chunk.len()]);
    }
    pt.packet = saved;
    true
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
fn soft_shadows_avx2(
    pt: &mut PacketTracer<'_>,
    field: &mut Field<'_>,
    rays: &[(ShadowRay, f32)],
    improved: bool,
    out: &mut Vec<f32>,
) {
    soft_shadows_impl(pt, field, rays, improved, out)
}

#[inline(always)]
fn soft_shadows_impl(
    pt: &mut PacketTracer<'_>,
    field: &mut Field<'_>,
    rays: &[(ShadowRay, f32)],
    improved: bool,
    out: &mut Vec<f32>,
) {
    out.clear();
    out.resize(rays.len(), 1.0);
    let culling = !pt.data.children.is_empty();
    // The primary rays' candidates are kept for the tile's next pass.
    let saved = (
        std::mem::take(&mut pt.tile),
        std::mem::take(&mut pt.packet),
        std::mem::take(&mut pt.slots),
        std::mem::take(&mut pt.masks),
    );

    // Each ray's segment and restriction, as `soft_shadow` finds them; the
    // lists go to `shadow_lists`, a range of it per queued ray.
    pt.queue.clear();
    pt.segments.clear();
    let mut lists = std::mem::take(&mut pt.shadow_lists);
    lists.clear();
    let mut ranges = Vec::with_capacity(rays.len());
    if culling && pt.data.bvh.is_none() && pt.data.children.len() <= cull::WIDTH {
        // Eight rays at a time.
        for (i, chunk) in rays.chunks(LANES).enumerate() {
            for (l, start) in shadow_starts(pt.data, chunk, improved).iter().take(chunk.len()).enumerate() {
                let Some((t, t1, mut keep)) = *start else {
                    pt.segments.push((0.0, 0.0, 0.0));
                    ranges.push(0..0);
                    continue;
                };
                pt.segments.push((t, t1, 0.0));
                let start = lists.len();
                while keep != 0 {
                    lists.push(keep.trailing_zeros());
                    keep &= keep - 1;
                }
                ranges.push(start..lists.len());
                pt.queue.push((i * LANES + l) as u32);
            }
        }
    }
    for (r, (sray, k)) in rays.iter().enumerate().skip(ranges.len()) {
        let Some((t, t1)) = soft_shadow_start(field, sray, *k, improved) else {
            pt.segments.push((0.0, 0.0, 0.0));
            ranges.push(0..0);
            continue;
        };
        pt.segments.push((t, t1, 0.0));
        match field.restriction() {
            Some(list) => {
                let start = lists.len();
                lists.extend_from_slice(list);
                ranges.push(start..lists.len());
                pt.queue.push(r as u32);
            }
            None if culling => {
                // The hierarchy's nearest-first search: one at a time.
                ranges.push(0..0);
                let mut m = SoftShadow::new(t);
                out[r] = loop {
                    let h = field.distance(sray.ray.at(m.t));
                    if let Some(v) = m.feed(h, field.last_inv_lipschitz(), sray, *k, improved, t1) {
                        break v;
                    }
                };
            }
            None => {
                ranges.push(0..0);
                pt.queue.push(r as u32);
            }
        }
        field.unrestrict();
    }
    // The candidates: every child some ray's list holds, in child order,
    // and per ray its bits over them.
    // (`slot_of` maps a child to its place among them while they are
    // collected, and is all `NONE` again afterwards.)
    let mut slot_of = std::mem::take(&mut pt.slot_of);
    slot_of.resize(pt.data.children.len(), NONE);
    for &c in &lists {
        if slot_of[c as usize] == NONE {
            slot_of[c as usize] = 0;
            pt.tile.push(c);
        }
    }
    pt.tile.sort_unstable();
    for (k, &c) in pt.tile.iter().enumerate() {
        slot_of[c as usize] = k as u32;
    }
    let nt = pt.tile.len();
    let words = nt.div_ceil(64).max(1);
    pt.masks.resize(rays.len() * words, 0);
    for &r in &pt.queue {
        for &c in &lists[ranges[r as usize].clone()] {
            let k = slot_of[c as usize] as usize;
            pt.masks[r as usize * words + k / 64] |= 1 << (k % 64);
        }
    }
    for &c in &pt.tile {
        slot_of[c as usize] = NONE;
    }
    pt.slot_of = slot_of;
    for (k, &c) in pt.tile.iter().enumerate() {
        pt.packet.push(Candidate::new(pt.data, c, [0; LANES]));
        pt.slots.push(k as u32);
    }
    pt.shadow_lists = lists;

    let mut lane_ray = [NONE; LANES];
    let mut marches = SoftShadowLanes::default();
    let mut lane_rays = LaneRays::default();
    let mut next_in_queue = 0;
    let mut live = 0u8;
    loop {
        let fresh = refill(&pt.queue, &mut next_in_queue, &mut live, &mut lane_ray, |l, r| {
            let (sray, k) = &rays[r as usize];
            let (t, t1, _) = pt.segments[r as usize];
            marches.start(l, sray, *k, t, t1);
            lane_rays.set(l, &sray.ray);
        });
        if live == 0 {
            break;
        }
        if fresh != 0 && culling {
            set_lanes(pt, &lane_ray, fresh, live, words);
        }
        let p = lane_rays.at(&marches.t);
        pt.evaluations += live.count_ones() as u64;
        let (h, winners) = eval_packet(pt, &p);
        let mut vis = [0.0; LANES];
        let mut done = marches.feed(live, &h, inv_l_lanes(pt.data, &winners).as_ref(), improved, &mut vis);
        while done != 0 {
            let l = done.trailing_zeros() as usize;
            done &= done - 1;
            out[lane_ray[l] as usize] = vis[l];
            live &= !(1 << l);
            lane_ray[l] = NONE;
            free_lane(pt, l);
        }
    }
    (pt.tile, pt.packet, pt.slots, pt.masks) = saved;
}

/// [`soft_shadow_start`] for up to eight shadow rays at once, the rays in
/// lanes, for a field of at most eight children without a hierarchy: per
/// ray its segment `(t, t1)` and its restriction (bit `k` for child `k`),
/// or `None` for a ray that stays lit without a march. The scene box's
/// intervals (`shadow_interval`, `Aabb::ray_interval`) and the box tests
/// of the restriction (`ChildLanes::meeting` without the interval bounds)
/// are the scalar ones, operation for operation, so the decisions are
/// theirs bit for bit.
#[inline(always)]
#[allow(clippy::needless_range_loop)] // lane loops, as elsewhere
fn shadow_starts(data: &PreparedField, rays: &[(ShadowRay, f32)], improved: bool) -> [Option<(f32, f32, u8)>; LANES] {
    let mut out = [None; LANES];
    let bounds = data.bounds;
    if bounds.is_empty() || rays.is_empty() {
        return out;
    }
    let lanes = RayLanes::new(rays.len(), |l| &rays[l].0.ray);
    let (mut t_max, mut k) = ([0.0; LANES], [0.0; LANES]);
    for l in 0..LANES {
        let (sray, kl) = &rays[l.min(rays.len() - 1)];
        (t_max[l], k[l]) = (sray.t_max, *kl);
    }
    let (_, exit, ok_box) = lanes.shadow_interval(&bounds, &[0.0; LANES], &t_max);
    let mut pad = [0.0; LANES];
    for l in 0..LANES {
        pad[l] = (exit[l] / k[l]).min(1e6);
    }
    let (t, t1, ok_pad) = lanes.shadow_interval(&bounds, &pad, &t_max);
    // The restriction's box tests, child by child.
    // (The pad of `restrict_to_segment`, grown as `meeting` grows it.)
    let mut grow = [0.0; LANES];
    for l in 0..LANES {
        let pad = (t1[l] / k[l]).min(1e6);
        grow[l] = pad.max(0.0);
    }
    let mut keep = [0u8; LANES];
    for (bit, c) in data.children.iter().enumerate() {
        let (n, f, ok) = lanes.slabs(c.min.to_array(), c.max.to_array(), Some(&grow));
        for l in 0..LANES {
            let yes = (ok[l] != 0) & (n[l] <= f[l]) & (n[l] <= t1[l]) & (f[l] >= t[l]);
            keep[l] |= (yes as u8) << bit;
        }
    }
    for (l, (sray, kl)) in rays.iter().enumerate() {
        if ok_box[l] & ok_pad[l] == 0 || sray.max_steps == 0 || keep[l] == 0 {
            continue;
        }
        if keep[l].count_ones() == 1 {
            let c = &data.children[keep[l].trailing_zeros() as usize];
            if c.plane.is_some_and(|plane| plane_keeps_lit(&plane, c.inv_lipschitz, sray, *kl, improved, t[l])) {
                continue;
            }
        }
        out[l] = Some((t[l], t1[l], keep[l]));
    }
    out
}

/// [`MarchParams::segment`] of the first `n` rays of `lanes`, with
/// `Aabb::ray_interval`'s operations, so the same segments bit for bit:
/// `(box_in, t_start, t_end)` in each lane, and the lanes that have one
/// (the others' values are meaningless).
#[inline(always)]
fn segments_lanes(bounds: &Aabb, params: &MarchParams, lanes: &RayLanes, n: usize) -> (Lanes, Lanes, Lanes, u8) {
    let (mut t_start, mut t_end) = ([0.0; LANES], [0.0; LANES]);
    if bounds.is_empty() || params.max_steps == 0 {
        return ([0.0; LANES], t_start, t_end, 0);
    }
    let (near, far, ok) = lanes.slabs(bounds.min.to_array(), bounds.max.to_array(), None);
    let mut bits = [0u32; LANES];
    for l in 0..LANES {
        (t_start[l], t_end[l]) = (near[l].max(params.t_min), far[l].min(params.max_distance));
        let yes = (ok[l] != 0) & (near[l] <= far[l]) & (t_start[l] <= t_end[l]);
        bits[l] = (yes as u32) << l;
    }
    let live = bits.iter().fold(0, |a, &b| a | b) as u8 & (u8::MAX >> (LANES - n));
    (near, t_start, t_end, live)
}

/// Slab tests of the rays in a [`RayLanes`] (the shadow set-up's and the
/// primary segments').
impl RayLanes {
    /// `shadow_interval` with `pad` in every lane: `bounds` padded as
    /// `Aabb::pad` pads it, its `ray_interval`, clamped to `[0, t_max]`;
    /// all ones where that is not empty. (A function rather than a
    /// closure, which the compiler did not inline.)
    #[inline(always)]
    #[allow(clippy::needless_range_loop)] // lane loops, as elsewhere
    fn shadow_interval(&self, bounds: &Aabb, pad: &Lanes, t_max: &Lanes) -> (Lanes, Lanes, [u32; LANES]) {
        let (n, f, mut ok) = self.slabs(bounds.min.to_array(), bounds.max.to_array(), Some(pad));
        let (mut t0, mut t1) = ([0.0; LANES], [0.0; LANES]);
        for l in 0..LANES {
            (t0[l], t1[l]) = (n[l].max(0.0), f[l].min(t_max[l]));
            ok[l] &= ((n[l] <= f[l]) & (t0[l] <= t1[l])) as u32;
        }
        (t0, t1, ok)
    }

    /// The slabs of the box `[min - grow, max + grow]` (`[min, max]`
    /// without `grow`) along the rays, as `Aabb::ray_interval` and
    /// `ChildLanes::meeting` take them: the entry and exit, and all ones
    /// where the box is not empty and no flat component lies outside it
    /// (the entry may still exceed the exit).
    #[inline(always)]
    #[allow(clippy::neg_cmp_op_on_partial_ord)] // `!(a > b)`: NaN as the scalar tests
    fn slabs(&self, min: [f32; 3], max: [f32; 3], grow: Option<&Lanes>) -> (Lanes, Lanes, [u32; LANES]) {
        let (o, inv) = (&self.o, &self.inv);
        let (mut near, mut far, mut ok) = ([f32::NEG_INFINITY; LANES], [f32::INFINITY; LANES], [1u32; LANES]);
        for a in 0..3 {
            for l in 0..LANES {
                let (lo, hi) = match grow {
                    Some(g) => (min[a] - g[l], max[a] + g[l]),
                    None => (min[a], max[a]),
                };
                let x = (lo - o[a][l]) * inv[a][l];
                let y = (hi - o[a][l]) * inv[a][l];
                let flat = self.flat[a][l] != 0;
                ok[l] &= (!(lo > hi) & !(flat & ((o[a][l] < lo) | (o[a][l] > hi)))) as u32;
                // (A flat axis leaves them alone: `max` with -inf and `min`
                // with inf, which, unlike a select, is not made a masked
                // store. They are never NaN.)
                near[l] = near[l].max(if flat { f32::NEG_INFINITY } else { x.min(y) });
                far[l] = far[l].min(if flat { f32::INFINITY } else { x.max(y) });
            }
        }
        (near, far, ok)
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
fn trace_avx2(pt: &mut PacketTracer<'_>, rays: &[Ray], params: &MarchParams, out: &mut Vec<March>) {
    trace_impl::<false>(pt, rays, params, &[], out)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
fn trace_anywhere_avx2(
    pt: &mut PacketTracer<'_>,
    rays: &[Ray],
    params: &MarchParams,
    footprints: &[Footprint],
    out: &mut Vec<March>,
) {
    trace_impl::<true>(pt, rays, params, footprints, out)
}

type Lanes = [f32; LANES];

const NONE: u32 = u32::MAX;

/// The march of [`PacketTracer::trace`]; with `OWN_FOOTPRINT`, ray `r`
/// marches with `params` but footprint `footprints[r]`
/// ([`PacketTracer::trace_anywhere`]).
#[inline(always)]
fn trace_impl<const OWN_FOOTPRINT: bool>(
    pt: &mut PacketTracer<'_>,
    rays: &[Ray],
    params: &MarchParams,
    footprints: &[Footprint],
    out: &mut Vec<March>,
) {
    // The parameters of ray `r`.
    let params_of =
        |r: usize| if OWN_FOOTPRINT { MarchParams { footprint: footprints[r], ..*params } } else { *params };
    let data = pt.data;
    let culling = !data.children.is_empty();
    out.clear();
    out.resize(rays.len(), March::MISS);
    if culling && pt.tile.is_empty() {
        return;
    }

    // Each ray's segment and, over the tile's candidates, the children
    // whose grown boxes it meets (the test of `Field::restrict_to_segment`):
    // a bit set per ray, `words` 64-bit words each. The packet's candidates
    // are those some ray needs.
    let nt = pt.tile.len();
    let words = nt.div_ceil(64).max(1);
    pt.masks.clear();
    pt.masks.resize(rays.len() * words, 0);
    pt.queue.clear();
    pt.segments.clear();
    let mut needed = std::mem::take(&mut pt.needed);
    needed.clear();
    needed.resize(words, 0);
    for (c0, chunk) in rays.chunks(LANES).enumerate() {
        let r0 = c0 * LANES;
        let lanes = RayLanes::new(chunk.len(), |l| &chunk[l]);
        let mut seg = SegmentLanes::default();
        let (box_in, live);
        (box_in, seg.t0, seg.t1, live) = segments_lanes(&data.bounds, params, &lanes, chunk.len());
        if OWN_FOOTPRINT {
            for l in 0..chunk.len() {
                let p = params_of(r0 + l);
                (seg.pad[l], seg.near[l]) = (p.pad(seg.t1[l]), p.near(seg.t1[l]));
            }
        } else {
            (seg.near, seg.pad) = params.near_and_pad_lanes(&seg.t1);
        }
        pt.segments.extend((0..chunk.len()).map(|l| {
            if live & (1 << l) != 0 {
                (box_in[l], seg.t0[l], seg.t1[l])
            } else {
                (0.0, 0.0, 0.0)
            }
        }));
        if !culling {
            pt.queue.extend((0..chunk.len()).filter(|&l| live & (1 << l) != 0).map(|l| (r0 + l) as u32));
            continue;
        }
        // Tile candidate k is lane k % 8 of group k / 8; each against the
        // chunk's rays at once, the eight results of a group (byte k: the
        // rays candidate k meets) turned into the rays' bits (byte l: the
        // candidates ray l meets) by a bit transpose. A ray whose segment
        // meets no object misses without an evaluation, as in `march`.
        let mut meets = 0u8;
        // (Most tiles: at most 64 candidates, one word a ray.)
        let mut m = [0u64; LANES];
        for (g, group) in pt.tile_groups.iter().enumerate() {
            let mut used = group.used();
            let mut rows = 0u64;
            while used != 0 {
                let k = used.trailing_zeros() as usize;
                used &= used - 1;
                let bits = group.rays_meeting(k, &data.children, &lanes, &seg, live, |l| &chunk[l]);
                rows |= (bits as u64) << (8 * k);
            }
            if rows == 0 {
                continue;
            }
            let cols = transpose_bits(rows);
            let (word, shift) = (g / 8, 8 * (g % 8));
            for (l, ml) in m.iter_mut().enumerate() {
                let byte = (cols >> (8 * l)) & 0xFF;
                meets |= ((byte != 0) as u8) << l;
                if words == 1 {
                    *ml |= byte << shift;
                } else if l < chunk.len() {
                    pt.masks[(r0 + l) * words + word] |= byte << shift;
                }
            }
        }
        if words == 1 {
            pt.masks[r0..r0 + chunk.len()].copy_from_slice(&m[..chunk.len()]);
            needed[0] |= m.iter().fold(0, |a, &b| a | b);
        } else {
            for (w, n) in needed.iter_mut().enumerate() {
                for l in 0..chunk.len() {
                    *n |= pt.masks[(r0 + l) * words + w];
                }
            }
        }
        while meets != 0 {
            pt.queue.push((r0 + meets.trailing_zeros() as usize) as u32);
            meets &= meets - 1;
        }
    }
    // Candidate k of the packet is tile candidate `slot[k]`.
    pt.packet.clear();
    pt.slots.clear();
    if culling {
        for (k, &c) in pt.tile.iter().enumerate() {
            if needed[k / 64] & (1 << (k % 64)) != 0 {
                pt.packet.push(Candidate::new(data, c, [0; LANES]));
                pt.slots.push(k as u32);
            }
        }
    }
    pt.needed = needed;

    // Eight lanes, each marching one ray of the queue; a lane whose ray is
    // done takes the next one. Each lane's `Tracer` decides its steps, but
    // the plain steps outside solids (nearly all of them), lanes in `plain`
    // take here in SIMD from the `Plain` state in `st`; the other cases go
    // back to the tracer (see `Plain`).
    let mut lane_ray = [NONE; LANES];
    // Each lane's tracer, built only when the lane goes back to it (the
    // lanes of `built`): until then it is `Tracer::start_plain`'s, whose
    // plain state is in `st`.
    let mut tracers = [Tracer::start(0.0, 0.0, 0.0).0; LANES];
    let mut built = 0u8;
    let mut st = PlainLanes::default();
    let mut plain = 0u8;
    // Lanes at their first value whose origin may be inside a solid.
    let mut first = 0u8;
    let mut lane_rays = LaneRays::default();
    let mut lane_footprints = [Footprint::ZERO; LANES];
    let mut next_in_queue = 0;
    let mut live = 0u8;
    // Lanes refining a hit found by a plain step, with their refiners
    // (the tracer's own refinement, driven here).
    let mut refining = 0u8;
    let mut refiners = [Refiner::start((0.0, 0.0), (0.0, 0.0)).0; LANES];
    // Lanes refining in the secant phase, in SIMD: nearly every hit, from
    // its start to its end.
    let mut secant = 0u8;
    let mut secants = SecantLanes::default();
    let mut hits = std::mem::take(&mut pt.hits);
    hits.clear();
    // A lane's ray is done with march `m`; `w` is the deciding child at
    // the point just evaluated, which is the hit's when the hit is that
    // point (the culled union there, as the pass below computes it).
    macro_rules! finish {
        ($l:expr, $m:expr, $w:expr) => {{
            let (l, mut m, w): (usize, March, u32) = ($l, $m.within(params.max_distance), $w);
            let r = lane_ray[l];
            if built & (1 << l) == 0 {
                debug_assert!(!m.started_inside);
            }
            if m.is_hit() && culling {
                if m.t.to_bits() == st.t[l].to_bits() {
                    m.winner = w;
                } else {
                    hits.push(r);
                }
            }
            out[r as usize] = m;
            live &= !(1 << l);
            refining &= !(1 << l);
            secant &= !(1 << l);
            lane_ray[l] = NONE;
            free_lane(pt, l);
        }};
    }
    loop {
        // Refill the free lanes.
        let fresh = refill(&pt.queue, &mut next_in_queue, &mut live, &mut lane_ray, |l, r| {
            let ray = &rays[r as usize];
            let (box_in, t_start, t_end) = pt.segments[r as usize];
            // Plain steps from the first value on; a negative first value
            // at the origin goes back to `Tracer::start`.
            st.set(l, &Plain::start(t_start, t_end, &params_of(r as usize)));
            built &= !(1 << l);
            if OWN_FOOTPRINT {
                lane_footprints[l] = footprints[r as usize];
            }
            plain |= 1 << l;
            if box_in <= params.t_min {
                first |= 1 << l;
            }
            lane_rays.set(l, ray);
        });
        if live == 0 {
            break;
        }
        if fresh != 0 && culling {
            set_lanes(pt, &lane_ray, fresh, live, words);
        }
        let p = lane_rays.at(&st.t);
        pt.evaluations += live.count_ones() as u64;
        let (best, winners) = eval_packet(pt, &p);
        let inv_l = inv_l_lanes(data, &winners);
        let stepped = if plain & live != 0 {
            st.step(plain & live, &best, inv_l.as_ref(), params, OWN_FOOTPRINT.then_some(&lane_footprints))
        } else {
            0
        };
        // The secant steps of the refinements under way.
        let (ask, ended, t_ended) = if secant & live != 0 {
            // The lanes inside a solid go on in their scalar refiners
            // (the bracket phase), taken before the feed.
            for l in 0..LANES {
                if secant & (1 << l) != 0 && best[l] < 0.0 {
                    refiners[l] = secants.get(l);
                }
            }
            secants.feed(secant & live, &best)
        } else {
            (0, 0, [0.0; LANES])
        };
        if ask != 0 {
            for l in 0..LANES {
                st.t[l] = if ask & (1 << l) != 0 { secants.next_t(l) } else { st.t[l] };
            }
        }
        // The rest, one lane at a time.
        let mut rest = live & !stepped & !ask;
        let firsts = std::mem::take(&mut first);
        while rest != 0 {
            let l = rest.trailing_zeros() as usize;
            rest &= rest - 1;
            let bit = 1u8 << l;
            // The refinement of a hit that a plain step found, without the
            // tracer's state machine: the steps its `feed` would take, in
            // SIMD above (`secant`) or here.
            if secant & bit != 0 {
                let inside = built & bit != 0 && tracers[l].started_inside();
                if ended & bit != 0 {
                    finish!(l, hit_march(t_ended[l], st.steps[l], inside), winners[l]);
                } else {
                    // Inside a solid: the bracket phase, here.
                    secant &= !bit;
                    match refiners[l].feed(best[l]) {
                        Step::Eval(t) => {
                            st.t[l] = t;
                            refining |= bit;
                        }
                        Step::Done(t) => finish!(l, hit_march(t, st.steps[l], inside), winners[l]),
                    }
                }
                continue;
            }
            if refining & bit != 0 {
                match refiners[l].feed(best[l]) {
                    Step::Eval(t) => st.t[l] = t,
                    Step::Done(t) => finish!(
                        l,
                        hit_march(t, st.steps[l], built & bit != 0 && tracers[l].started_inside()),
                        winners[l]
                    ),
                }
                continue;
            }
            if plain & bit != 0 && !(firsts & bit != 0 && best[l] < 0.0) {
                let s = st.get(l);
                let eps = params_of(lane_ray[l] as usize).epsilon_at(s.t) * inv_l.map_or(1.0, |v| v[l]);
                if plain_refines(&s, best[l], eps) {
                    plain &= !bit;
                    let (refiner, step) = Refiner::start(s.prev, (s.t, best[l]));
                    match step {
                        Step::Eval(t) => {
                            st.t[l] = t;
                            if secants.set(l, &refiner) {
                                secant |= bit;
                            } else {
                                refiners[l] = refiner;
                                refining |= bit;
                            }
                        }
                        Step::Done(t) => finish!(
                            l,
                            hit_march(t, s.steps, built & bit != 0 && tracers[l].started_inside()),
                            winners[l]
                        ),
                    }
                    continue;
                }
            }
            if firsts & (1 << l) != 0 && best[l] < 0.0 {
                // Inside a solid at the origin: `Tracer::start`'s march.
                let (box_in, t_start, t_end) = pt.segments[lane_ray[l] as usize];
                tracers[l] = Tracer::start(box_in, t_start, t_end).0;
                built |= bit;
                plain &= !(1 << l);
            }
            if plain & (1 << l) != 0 {
                if built & bit == 0 {
                    let r = lane_ray[l] as usize;
                    let (box_in, t_start, t_end) = pt.segments[r];
                    tracers[l] = Tracer::start_plain(box_in, t_start, t_end, &params_of(r)).0;
                    built |= bit;
                }
                tracers[l].set_plain(&st.get(l));
                plain &= !(1 << l);
            }
            match tracers[l].feed(best[l], inv_l.map_or(1.0, |v| v[l]), &params_of(lane_ray[l] as usize)) {
                Next::Eval(t) => {
                    st.t[l] = t;
                    if let Some(s) = tracers[l].plain() {
                        st.set(l, &s);
                        plain |= 1 << l;
                    }
                }
                Next::Done(m) => finish!(l, m, winners[l]),
            }
        }
    }

    // The deciding child at the other hits, for their normals and
    // materials: the culled union once more at the hit point, eight hits
    // at a time.
    for chunk in hits.chunks(LANES) {
        let mut p = [[0.0; LANES]; 3];
        let mut lanes = [NONE; LANES];
        let mut live = 0u8;
        for (l, &r) in chunk.iter().enumerate() {
            let ray = &rays[r as usize];
            let q = ray.at(out[r as usize].t);
            (p[0][l], p[1][l], p[2][l]) = (q.x, q.y, q.z);
            lanes[l] = r;
            live |= 1 << l;
        }
        set_lanes(pt, &lanes, u8::MAX, live, words);
        pt.evaluations += live.count_ones() as u64;
        let (_, w) = eval_packet(pt, &p);
        for (l, &r) in chunk.iter().enumerate() {
            out[r as usize].winner = w[l];
        }
    }
    pt.hits = hits;
}

/// The 8×8 bit matrix `x` (row `r` in byte `r`, column `c` in bit `c`)
/// transposed: bit `c` of byte `r` goes to bit `r` of byte `c`.
#[inline(always)]
fn transpose_bits(mut x: u64) -> u64 {
    let t = (x ^ (x >> 7)) & 0x00AA_00AA_00AA_00AA;
    x ^= t ^ (t << 7);
    let t = (x ^ (x >> 14)) & 0x0000_CCCC_0000_CCCC;
    x ^= t ^ (t << 14);
    let t = (x ^ (x >> 28)) & 0x0000_0000_F0F0_F0F0;
    x ^ t ^ (t << 28)
}

/// The march of a hit refined to `t` after `steps` steps, as the lane's
/// tracer would end it (`started_inside` being the tracer's).
#[inline(always)]
fn hit_march(t: f32, steps: u32, started_inside: bool) -> March {
    March { outcome: Outcome::Hit, t, steps, started_inside, winner: NONE }
}

/// The [`Plain`] states of the eight lanes, structure of arrays; `t` is
/// every lane's next evaluation.
#[derive(Clone, Copy, Debug, Default)]
struct PlainLanes {
    t: Lanes,
    prev_t: Lanes,
    prev_d: Lanes,
    pp_t: Lanes,
    pp_d: Lanes,
    steps: [u32; LANES],
    t_end: Lanes,
    omega: Lanes,
    step: Lanes,
    check: [bool; LANES],
}

impl PlainLanes {
    fn get(&self, l: usize) -> Plain {
        Plain {
            t: self.t[l],
            prev: (self.prev_t[l], self.prev_d[l]),
            pp: (self.pp_t[l], self.pp_d[l]),
            steps: self.steps[l],
            t_end: self.t_end[l],
            omega: self.omega[l],
            step: self.step[l],
            check: self.check[l],
        }
    }

    fn set(&mut self, l: usize, s: &Plain) {
        self.t[l] = s.t;
        (self.prev_t[l], self.prev_d[l]) = s.prev;
        (self.pp_t[l], self.pp_d[l]) = s.pp;
        self.steps[l] = s.steps;
        self.t_end[l] = s.t_end;
        (self.omega[l], self.step[l], self.check[l]) = (s.omega, s.step, s.check);
    }

    /// Takes the plain steps ([`plain_step`]) of the lanes of `lanes` from
    /// the values `d`, without branches; returns the lanes that stepped.
    #[inline(always)]
    /// With `footprints`, lane `l`'s ε is that of footprint
    /// `footprints[l]`.
    /// `inv_l`, when given, holds the `1/L` that divided each lane's
    /// value (none: 1), which scales its ε ([`Tracer::feed`]).
    fn step(
        &mut self,
        lanes: u8,
        d: &Lanes,
        inv_l: Option<&Lanes>,
        params: &MarchParams,
        footprints: Option<&[Footprint; LANES]>,
    ) -> u8 {
        let mut eps = [0.0; LANES];
        match params.epsilon {
            Epsilon::Absolute(e) => eps = [e; LANES],
            Epsilon::PixelFootprint { .. } => {
                let fp = footprints.copied().unwrap_or([params.footprint; LANES]);
                for l in 0..LANES {
                    eps[l] = MarchParams { footprint: fp[l], ..*params }.epsilon_at(self.t[l]);
                }
            }
        }
        if let Some(inv_l) = inv_l {
            for l in 0..LANES {
                eps[l] *= inv_l[l];
            }
        }
        match params.mode {
            MarchMode::Hart => self.step_in::<false>(lanes, d, &eps, params.max_steps),
            MarchMode::Relaxed => self.step_in::<true>(lanes, d, &eps, params.max_steps),
        }
    }

    /// [`PlainLanes::step`] for relaxed marching or not, with selects
    /// rather than branches so that the lane loop vectorises.
    #[inline(always)]
    fn step_in<const RELAXED: bool>(&mut self, lanes: u8, d: &Lanes, eps: &Lanes, max_steps: u32) -> u8 {
        let mut bits = [0u32; LANES];
        let mut new = *self;
        for l in 0..LANES {
            let (ok, n) = plain_step(&self.get(l), d[l], eps[l], max_steps, RELAXED);
            let yes = ((lanes >> l) & 1 != 0) & ok;
            new.t[l] = if yes { n.t } else { self.t[l] };
            new.prev_t[l] = if yes { n.prev.0 } else { self.prev_t[l] };
            new.prev_d[l] = if yes { n.prev.1 } else { self.prev_d[l] };
            new.pp_t[l] = if yes { n.pp.0 } else { self.pp_t[l] };
            new.pp_d[l] = if yes { n.pp.1 } else { self.pp_d[l] };
            new.steps[l] = self.steps[l] + yes as u32;
            if RELAXED {
                new.omega[l] = if yes { n.omega } else { self.omega[l] };
                new.step[l] = if yes { n.step } else { self.step[l] };
                new.check[l] = self.check[l] | yes;
            }
            bits[l] = (yes as u32) << l;
        }
        store_whole(self, new);
        bits.iter().fold(0, |a, &b| a | b) as u8
    }
}

/// The rays in the eight lanes, structure of arrays.
#[derive(Clone, Copy, Debug, Default)]
struct LaneRays {
    origin: [Lanes; 3],
    dir: [Lanes; 3],
}

impl LaneRays {
    fn set(&mut self, l: usize, ray: &Ray) {
        for a in 0..3 {
            (self.origin[a][l], self.dir[a][l]) = (ray.origin[a], ray.dir[a]);
        }
    }

    /// `ray(t)` in every lane: `origin + dir·t`, as [`Ray::at`] computes it.
    #[inline(always)]
    fn at(&self, t: &Lanes) -> [Lanes; 3] {
        let mut p = [[0.0; LANES]; 3];
        for ((p, o), d) in p.iter_mut().zip(&self.origin).zip(&self.dir) {
            for l in 0..LANES {
                p[l] = o[l] + d[l] * t[l];
            }
        }
        p
    }
}

/// Hands the next rays of `queue` (from `*next`) to the free lanes of
/// `live`, lowest lane first, calling `start(lane, ray)` for each and
/// recording them in `live` and `lane_ray`; returns the lanes filled.
#[inline(always)]
fn refill(
    queue: &[u32],
    next: &mut usize,
    live: &mut u8,
    lane_ray: &mut [u32; LANES],
    mut start: impl FnMut(usize, u32),
) -> u8 {
    let mut fresh = 0u8;
    let mut free = !*live;
    while free != 0 && *next < queue.len() {
        let l = free.trailing_zeros() as usize;
        free &= free - 1;
        let r = queue[*next];
        *next += 1;
        start(l, r);
        lane_ray[l] = r;
        fresh |= 1 << l;
    }
    *live |= fresh;
    fresh
}

/// Takes lane `l` off every packet candidate (its ray is done).
#[inline(always)]
fn free_lane(pt: &mut PacketTracer<'_>, l: usize) {
    for c in pt.packet.iter_mut() {
        c.lanes[l] = 0;
    }
}

/// Sets each packet candidate's lane mask in the lanes of `update` from
/// the candidate bits of the rays in the live lanes (zero in the others).
#[inline(always)]
fn set_lanes(pt: &mut PacketTracer<'_>, lane_ray: &[u32; LANES], update: u8, live: u8, words: usize) {
    let mut rest = update;
    while rest != 0 {
        let l = rest.trailing_zeros() as usize;
        rest &= rest - 1;
        if live & (1 << l) == 0 {
            free_lane(pt, l);
            continue;
        }
        let r = lane_ray[l] as usize;
        if words == 1 {
            // (Most tiles: at most 64 candidates, one word.)
            let m = pt.masks[r];
            for (c, &k) in pt.packet.iter_mut().zip(&pt.slots) {
                c.lanes[l] = ((m >> (k % 64)) as u32 & 1).wrapping_neg();
            }
            continue;
        }
        let masks = &pt.masks[r * words..(r + 1) * words];
        for (c, &k) in pt.packet.iter_mut().zip(&pt.slots) {
            let bit = (masks[(k / 64) as usize] >> (k % 64)) & 1 != 0;
            c.lanes[l] = if bit { u32::MAX } else { 0 };
        }
    }
}

/// The `1/L` that divided each lane's value of [`eval_packet`] whose
/// deciding children are `winners` ([`PreparedField::inv_l_of`]); `None`
/// when it is 1 on every lane whatever decides.
#[inline(always)]
fn inv_l_lanes(data: &PreparedField, winners: &[u32; LANES]) -> Option<Lanes> {
    (!data.unit_l).then(|| winners.map(|w| data.inv_l_of(w)))
}

/// The culled union at the lanes of the packet's masks (the rules of
/// `Field::distance`, lane by lane): `D/L`, and the deciding child of
/// each lane.
#[inline(always)]
fn eval_packet(pt: &mut PacketTracer<'_>, p: &[Lanes; 3]) -> (Lanes, [u32; LANES]) {
    #[cfg(target_arch = "x86_64")]
    if pt.backend == Backend::Avx2 && !pt.data.children.is_empty() {
        // SAFETY: the evaluator's backend is AVX2 only when the CPU has
        // AVX2 and FMA (`Backend::is_available`).
        return unsafe { eval_packet_avx2(pt, p) };
    }
    let data = pt.data;
    let progs = data.programs.as_ref().expect("compiled");
    let mut best = [f32::INFINITY; LANES];
    let mut winner = [NONE; LANES];
    if data.children.is_empty() {
        let root = progs.root.as_ref().expect("a root program when there are no children");
        let d = pt.evaluator.eval_chunk(root, *p);
        for l in 0..LANES {
            best[l] = d[l] * data.inv_lipschitz;
        }
        return (best, winner);
    }
    // In child order, every child whose box is nearer than the best value
    // so far. The masks are lane-wise `u32`s combined with `&` and `|`,
    // with no branches, so the loops vectorise.
    let PacketTracer { evaluator, packet, .. } = pt;
    for c in packet.iter() {
        let (min, max) = (c.min, c.max);
        let mut need = [0u32; LANES];
        for l in 0..LANES {
            let ex = (min[0] - p[0][l]).max(p[0][l] - max[0]).max(0.0);
            let ey = (min[1] - p[1][l]).max(p[1][l] - max[1]).max(0.0);
            let ez = (min[2] - p[2][l]).max(p[2][l] - max[2]).max(0.0);
            let d2 = ex * ex + ey * ey + ez * ez;
            let want = (best[l] > 0.0) & (c.boxless | (d2 < best[l] * best[l]));
            need[l] = c.lanes[l] & (want as u32).wrapping_neg();
        }
        // A lone sphere costs less than a mispredicted branch: evaluate it
        // on every lane, and let `need` pick.
        let d = match c.sphere {
            Some((offset, radius)) => sphere_lanes(offset, radius, p).map(|d| d * c.inv_lipschitz),
            None if need.iter().fold(0, |a, &x| a | x) != 0 => eval_child(evaluator, data, c.child as usize, p),
            None => continue,
        };
        for l in 0..LANES {
            let better = (need[l] != 0) & (d[l] < best[l]);
            best[l] = if better { d[l] } else { best[l] };
            winner[l] = if better { c.child } else { winner[l] };
        }
    }
    (best, winner)
}

/// [`eval_packet`] for a union, in AVX2 registers: the same operations in
/// the same order, lane by lane (the box distance with `_mm256_max_ps`, the
/// instruction `Vec3A::max` is in `Field::distance`), so the same values
/// bit for bit, with the best values and winners kept in registers from
/// one candidate to the next.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
#[inline]
fn eval_packet_avx2(pt: &mut PacketTracer<'_>, p: &[Lanes; 3]) -> (Lanes, [u32; LANES]) {
    use std::arch::x86_64::*;
    let data = pt.data;
    // SAFETY: each of `p[0]`, `p[1]` and `p[2]` is eight `f32`s, which
    // the unaligned loads read.
    let (px, py, pz) =
        unsafe { (_mm256_loadu_ps(p[0].as_ptr()), _mm256_loadu_ps(p[1].as_ptr()), _mm256_loadu_ps(p[2].as_ptr())) };
    let zero = _mm256_setzero_ps();
    let mut best = _mm256_set1_ps(f32::INFINITY);
    let mut winner = _mm256_set1_epi32(NONE as i32);
    let PacketTracer { evaluator, packet, .. } = pt;
    for c in packet.iter() {
        // SAFETY: `c.lanes` is eight `u32`s (256 bits), which the
        // unaligned load reads.
        let lanes = unsafe { _mm256_loadu_si256(c.lanes.as_ptr().cast()) };
        let positive = _mm256_cmp_ps::<_CMP_GT_OQ>(best, zero);
        // `sphere_lanes`: `|p + offset| - r`, then `1/L`.
        let sphere = |(o, r): (Vec3, f32)| {
            let (x, y, z) = (
                _mm256_add_ps(px, _mm256_set1_ps(o.x)),
                _mm256_add_ps(py, _mm256_set1_ps(o.y)),
                _mm256_add_ps(pz, _mm256_set1_ps(o.z)),
            );
            let s = _mm256_add_ps(_mm256_add_ps(_mm256_mul_ps(x, x), _mm256_mul_ps(y, y)), _mm256_mul_ps(z, z));
            let d = _mm256_sub_ps(_mm256_sqrt_ps(s), _mm256_set1_ps(r));
            _mm256_mul_ps(d, _mm256_set1_ps(c.inv_lipschitz))
        };
        // The lanes of `need` where `d` is below the best value take it.
        let take = |best: &mut __m256, winner: &mut __m256i, d: __m256, need: __m256| {
            let better = _mm256_and_ps(need, _mm256_cmp_ps::<_CMP_LT_OQ>(d, *best));
            *best = _mm256_blendv_ps(*best, d, better);
            let child = _mm256_castsi256_ps(_mm256_set1_epi32(c.child as i32));
            *winner = _mm256_castps_si256(_mm256_blendv_ps(_mm256_castsi256_ps(*winner), child, better));
        };
        if let (true, Some(s)) = (c.boxless, c.sphere) {
            // The common case on its own: a sphere, no box test.
            take(&mut best, &mut winner, sphere(s), _mm256_and_ps(_mm256_castsi256_ps(lanes), positive));
            continue;
        }
        let want = if c.boxless {
            positive
        } else {
            // `(min - q).max(q - max).max(0)`, then its squared length.
            let axis = |q: __m256, min: f32, max: f32| {
                let e = _mm256_max_ps(_mm256_sub_ps(_mm256_set1_ps(min), q), _mm256_sub_ps(q, _mm256_set1_ps(max)));
                _mm256_max_ps(e, zero)
            };
            let (ex, ey, ez) =
                (axis(px, c.min[0], c.max[0]), axis(py, c.min[1], c.max[1]), axis(pz, c.min[2], c.max[2]));
            let d2 = _mm256_add_ps(_mm256_add_ps(_mm256_mul_ps(ex, ex), _mm256_mul_ps(ey, ey)), _mm256_mul_ps(ez, ez));
            _mm256_and_ps(positive, _mm256_cmp_ps::<_CMP_LT_OQ>(d2, _mm256_mul_ps(best, best)))
        };
        let need = _mm256_and_ps(_mm256_castsi256_ps(lanes), want);
        let d = match (c.sphere, c.plane) {
            (Some(s), _) => sphere(s),
            // `Evaluator::eval_chunk` of a plane program: `p·n - offset`.
            (None, Some((n, offset))) => {
                let dot = _mm256_add_ps(
                    _mm256_add_ps(_mm256_mul_ps(px, _mm256_set1_ps(n.x)), _mm256_mul_ps(py, _mm256_set1_ps(n.y))),
                    _mm256_mul_ps(pz, _mm256_set1_ps(n.z)),
                );
                _mm256_mul_ps(_mm256_sub_ps(dot, _mm256_set1_ps(offset)), _mm256_set1_ps(c.inv_lipschitz))
            }
            // (The masks are all ones or all zeros, so their sign bits tell.)
            (None, None) if _mm256_testz_ps(need, need) == 0 => {
                let d = eval_child_avx2(evaluator, data, c.child as usize, p);
                // SAFETY: `d` is eight `f32`s, which the unaligned load
                // reads.
                unsafe { _mm256_loadu_ps(d.as_ptr()) }
            }
            (None, None) => continue,
        };
        take(&mut best, &mut winner, d, need);
    }
    let (mut b, mut w) = ([0.0; LANES], [0u32; LANES]);
    // SAFETY: `b` and `w` are eight `f32`s and eight `u32`s (256 bits
    // each), which the unaligned stores write.
    unsafe {
        _mm256_storeu_ps(b.as_mut_ptr(), best);
        _mm256_storeu_si256(w.as_mut_ptr().cast(), winner);
    }
    (b, w)
}

/// [`eval_child`] out of line: inlined, its primitives' formulas at the
/// packet's points were hoisted out of the candidate loop, computed for
/// every call whatever the children are.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
#[inline(never)]
fn eval_child_avx2(ev: &mut Evaluator, data: &PreparedField, c: usize, p: &[Lanes; 3]) -> Lanes {
    eval_child(ev, data, c, p)
}

/// `D_c/L_c` of child `c` at the eight points.
#[inline(always)]
fn eval_child(ev: &mut Evaluator, data: &PreparedField, c: usize, p: &[Lanes; 3]) -> Lanes {
    let progs = data.programs.as_ref().expect("compiled");
    let inv = data.children[c].inv_lipschitz;
    let d = ev.eval_chunk(&progs.children[c], *p);
    let mut r = [0.0; LANES];
    for l in 0..LANES {
        r[l] = d[l] * inv;
    }
    r
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::march::march;
    use crate::test_rng::Rng;
    use spheretrace_core::{cuboid, plane, sphere, torus, union, Shape};

    /// The marcher compiled for AVX2 (with its own union evaluation in
    /// intrinsics) and the portable one give the same marches, soft shadows
    /// and point values bit for bit, on scenes of spheres, boxes, planes and
    /// complex children.
    #[test]
    fn backends_agree() {
        let Some(avx2) = Evaluator::with_backend(Backend::Avx2) else {
            return;
        };
        let portable = Evaluator::with_backend(Backend::Portable).expect("always available");
        for name in ["default", "many", "spheres", "csg_piece"] {
            let scene = crate::scenes::builtin(name).expect("a built-in scene");
            let data = PreparedField::new(&scene.shape, true);
            let camera = RayGenerator::new(&scene.camera, 64, 36).expect("a camera");
            let params = MarchParams {
                max_steps: 200,
                max_distance: 100.0,
                epsilon: Epsilon::Absolute(1e-4),
                footprint: crate::camera::Footprint::ZERO,
                t_min: 0.0,
                inside: crate::march::InsideStart::MarchOut,
                mode: MarchMode::Hart,
            };
            let mut tracers = [
                PacketTracer::with_evaluator(&data, avx2.clone()),
                PacketTracer::with_evaluator(&data, portable.clone()),
            ];
            let mut field = Field::prepared(&data);
            let mut hits = 0;
            for y0 in (0..36).step_by(8) {
                for x0 in (0..64).step_by(8) {
                    let (x1, y1) = ((x0 + 8).min(64), (y0 + 8).min(36));
                    let mut rays = Vec::new();
                    for j in y0..y1 {
                        rays.extend((x0..x1).map(|i| camera.pixel_ray(i, j)));
                    }
                    let mut out = [Vec::new(), Vec::new()];
                    let (mut shadows, mut values) = ([Vec::new(), Vec::new()], [Vec::new(), Vec::new()]);
                    for (k, t) in tracers.iter_mut().enumerate() {
                        t.tile_candidates(&camera, (x0 as f32, y0 as f32), (x1 as f32, y1 as f32), 0.01);
                        t.trace(&rays, &params, &mut out[k]);
                        let srays: Vec<(ShadowRay, f32)> = rays
                            .iter()
                            .zip(&out[0])
                            .filter(|(_, m)| m.is_hit())
                            .map(|(r, m)| {
                                let ray = Ray { origin: r.at(m.t * 0.999), dir: Vec3::new(0.4, 0.8, 0.2).normalize() };
                                (ShadowRay { ray, t_max: f32::INFINITY, max_steps: 64, threshold: 1e-4 }, 12.0)
                            })
                            .collect();
                        t.soft_shadows(&mut field, &srays, x0 % 16 == 0, &mut shadows[k]);
                        let points: Vec<Vec3> = srays.iter().map(|(s, _)| s.ray.at(0.1)).collect();
                        t.eval_points(&points, &mut values[k]);
                    }
                    let key = |m: &March| (m.outcome, m.t.to_bits(), m.steps, m.winner);
                    assert_eq!(out[0].iter().map(key).collect::<Vec<_>>(), out[1].iter().map(key).collect::<Vec<_>>());
                    let bits = |v: &Vec<f32>| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
                    assert_eq!(bits(&shadows[0]), bits(&shadows[1]), "{name}");
                    assert_eq!(bits(&values[0]), bits(&values[1]), "{name}");
                    hits += out[0].iter().filter(|m| m.is_hit()).count();
                }
            }
            assert!(hits > 100, "{name}: {hits} hits");
        }
    }

    /// Rays from anywhere in any direction, each with a footprint of its
    /// own (mirror rays), march as `march` marches them one at a time with
    /// that footprint, bit for bit, on both backends; and the primary
    /// candidates survive the call.
    #[test]
    fn rays_anywhere_march_as_one_ray_marches() {
        for name in ["default", "csg_piece", "spheres", "ball_on_plane"] {
            let scene = crate::scenes::builtin(name).expect("a built-in scene");
            let data = PreparedField::new(&scene.shape, true);
            let mut field = Field::prepared(&data);
            let params = MarchParams {
                max_steps: 200,
                max_distance: 60.0,
                epsilon: Epsilon::PixelFootprint { factor: 0.5, min: 1e-5 },
                footprint: crate::camera::Footprint::ZERO,
                t_min: 0.0,
                inside: crate::march::InsideStart::MarchOut,
                mode: MarchMode::Hart,
            };
            let mut rng = Rng(31);
            let mut rays = Vec::new();
            let mut footprints = Vec::new();
            for i in 0..300 {
                let origin = rng.v(4.0) + Vec3::new(0.0, 1.0, 0.0);
                // Half of them aimed near the objects.
                let aim = if i % 2 == 0 { rng.v(1.2) - origin } else { rng.v(1.0) };
                let dir = aim.try_normalize().unwrap_or(Vec3::Y);
                rays.push(Ray { origin, dir });
                let fp = crate::camera::Footprint { base: rng.f(0.0, 0.02), slope: rng.f(0.0, 0.003) };
                footprints.push(fp);
            }
            let mut backends = vec![Evaluator::with_backend(Backend::Portable).expect("always available")];
            backends.extend(Evaluator::with_backend(Backend::Avx2));
            for ev in backends {
                let mut t = PacketTracer::with_evaluator(&data, ev);
                t.tile.push(0);
                let mut out = Vec::new();
                assert!(t.trace_anywhere(&rays, &params, &footprints, &mut out), "{name}");
                assert_eq!(t.tile, [0], "{name}: the primary candidates are kept");
                let mut hits = 0;
                for ((ray, fp), got) in rays.iter().zip(&footprints).zip(&out) {
                    let want = march(&mut field, ray, &MarchParams { footprint: *fp, ..params });
                    let key = |m: &March| (m.outcome, m.t.to_bits(), m.steps, m.started_inside, m.winner);
                    assert_eq!(key(got), key(&want), "{name}: {ray:?}, {fp:?}");
                    hits += got.is_hit() as usize;
                }
                assert!(hits > 30, "{name}: {hits} hits");
            }
        }
    }

    /// The batched primary segments are `MarchParams::segment`'s, bit for
    /// bit: rays with zero direction components, origins inside and
    /// outside, finite and unbounded boxes, `t_min` and `max_distance`
    /// cutting the box.
    #[test]
    fn transpose_bits_transposes() {
        let mut rng = Rng(5);
        for _ in 0..1000 {
            let x = ((rng.f(0.0, 1.0) as f64 * 2f64.powi(32)) as u64) << 32
                | (rng.f(0.0, 1.0) as f64 * 2f64.powi(32)) as u64;
            let y = transpose_bits(x);
            for r in 0..8 {
                for c in 0..8 {
                    assert_eq!((x >> (8 * r + c)) & 1, (y >> (8 * c + r)) & 1, "{x:#x}");
                }
            }
        }
        assert_eq!(transpose_bits(0xFF), 0x0101_0101_0101_0101);
    }

    #[test]
    fn segments_lanes_are_march_params_segment() {
        let mut rng = Rng(5);
        let boxes = [
            Aabb::new(Vec3::new(-1.0, -0.5, -2.0), Vec3::new(1.5, 0.5, 0.0)),
            Aabb::new(
                Vec3::new(f32::NEG_INFINITY, -1.0, f32::NEG_INFINITY),
                Vec3::new(f32::INFINITY, 0.0, f32::INFINITY),
            ),
            Aabb::new(Vec3::splat(-0.0), Vec3::splat(0.0)),
        ];
        let mut some = 0;
        for (b, bounds) in boxes.iter().enumerate() {
            for (t_min, max_distance) in [(0.0, 100.0), (1.5, 100.0), (0.0, 2.0)] {
                let params = MarchParams {
                    max_steps: 64,
                    max_distance,
                    epsilon: Epsilon::Absolute(1e-3),
                    footprint: crate::camera::Footprint::ZERO,
                    t_min,
                    inside: crate::march::InsideStart::MarchOut,
                    mode: MarchMode::Hart,
                };
                let rays: Vec<Ray> = (0..203)
                    .map(|i| {
                        let mut dir = rng.v(1.0).normalize_or(Vec3::Z);
                        for a in 0..3 {
                            if (i >> a) % 4 == 0 {
                                dir[a] = 0.0;
                            }
                        }
                        let origin = if i % 5 == 0 { Vec3::ZERO } else { rng.v(4.0) };
                        Ray { origin, dir }
                    })
                    .collect();
                for chunk in rays.chunks(LANES) {
                    let (box_in, t0, t1, live) =
                        segments_lanes(bounds, &params, &RayLanes::new(chunk.len(), |l| &chunk[l]), chunk.len());
                    assert_eq!((live as u32) >> chunk.len(), 0);
                    for (l, ray) in chunk.iter().enumerate() {
                        let got = (live & (1 << l) != 0).then_some((box_in[l], t0[l], t1[l]));
                        let bits = |s: Option<(f32, f32, f32)>| s.map(|(a, b, c)| [a, b, c].map(f32::to_bits));
                        assert_eq!(bits(got), bits(params.segment(bounds, ray)), "box {b}, {ray:?}, {params:?}");
                        some += got.is_some() as u32;
                    }
                }
            }
        }
        assert!(some > 300, "{some}");
    }

    /// The batched soft-shadow set-up decides as `soft_shadow_start` does
    /// ray by ray: the same segment, bit for bit, and the same
    /// restriction, on rays from random points in random directions
    /// (some with zero components), some leaving the ground toward the
    /// sky.
    #[test]
    fn shadow_starts_are_soft_shadow_start() {
        let mut rng = Rng(11);
        for scene in 0..6 {
            let mut v: Vec<Shape> = vec![plane(Vec3::Y, 0.0)];
            for i in 0..(2 + scene) {
                let at = rng.v(3.0) + Vec3::new(0.0, 3.2, 0.0);
                let s = rng.f(0.2, 0.9);
                v.push(match i % 3 {
                    0 => sphere(s).translate(at.x, at.y, at.z),
                    1 => cuboid(Vec3::splat(s)).translate(at.x, at.y, at.z),
                    _ => torus(s, 0.3 * s).rotate_x(40.0).translate(at.x, at.y, at.z),
                });
            }
            let data = PreparedField::new(&union(v), true);
            let mut field = Field::prepared(&data);
            let mut rays = Vec::new();
            for i in 0..203 {
                let origin = if i % 3 == 0 { Vec3::new(rng.f(-6.0, 6.0), 1e-3, rng.f(-6.0, 6.0)) } else { rng.v(6.0) };
                let mut dir = rng.v(1.0).normalize_or(Vec3::Y);
                if i % 7 == 0 {
                    dir.x = 0.0;
                }
                if i % 11 == 0 {
                    dir = Vec3::Y;
                }
                let t_max = if i % 2 == 0 { f32::INFINITY } else { rng.f(0.5, 20.0) };
                let sray = ShadowRay { ray: Ray { origin, dir }, t_max, max_steps: 64, threshold: 1e-3 };
                rays.push((sray, rng.f(2.0, 40.0)));
            }
            let mut marched = 0;
            for improved in [false, true] {
                for (i, chunk) in rays.chunks(LANES).enumerate() {
                    let got = shadow_starts(&data, chunk, improved);
                    for (l, (sray, k)) in chunk.iter().enumerate() {
                        let want = soft_shadow_start(&mut field, sray, *k, improved).map(|(t, t1)| {
                            let list = field.restriction().expect("a list").to_vec();
                            (t.to_bits(), t1.to_bits(), list)
                        });
                        field.unrestrict();
                        let got = got[l].map(|(t, t1, mut keep)| {
                            let mut list = Vec::new();
                            while keep != 0 {
                                list.push(keep.trailing_zeros());
                                keep &= keep - 1;
                            }
                            (t.to_bits(), t1.to_bits(), list)
                        });
                        assert_eq!(got, want, "scene {scene}, ray {}: {sray:?}, k {k}", i * LANES + l);
                        marched += want.is_some() as u32;
                    }
                }
            }
            assert!(marched > 20, "scene {scene}: only {marched} rays march");
        }
    }
}
