//! The culling test of one ray segment against eight children of the root
//! union at once.
//!
//! [`ChildLanes`] holds up to eight children's boxes and interval-bound
//! data in structure-of-arrays form, and [`ChildLanes::meeting`] gives the
//! lanes whose children pass [`child_meets_segment`] (or, for shadow rays,
//! the box test alone) with the same operations in the same order, so the
//! decisions are those of the scalar test bit for bit; the lane loops are
//! written for LLVM to vectorise. [`ChildLanes::rays_meeting`] is the
//! same test turned around, one child against up to eight rays
//! ([`RayLanes`]), which the packet marcher uses for a tile's rays.
//! Children whose bound has no lane form here (round boxes and the other
//! translated primitives) fall back to the scalar test, and only when
//! their box already passes.

use glam::Vec3;
use spheretrace_core::primitives::Primitive;

use crate::camera::Ray;
use crate::child::{child_meets_segment, Child, ChildBound};

/// Lanes per group of children.
pub(crate) const WIDTH: usize = 8;

type Lanes = [f32; WIDTH];

/// Up to [`WIDTH`] children in lanes. Unused lanes hold an empty box,
/// which no segment meets.
#[derive(Clone, Copy, Debug)]
pub(crate) struct ChildLanes {
    /// The children's indices.
    pub ids: [u32; WIDTH],
    min: [Lanes; 3],
    max: [Lanes; 3],
    /// Lanes by bound: the box test decides (`ChildBound::Box`), a
    /// translated sphere or box (the bound inline), anything else (the
    /// scalar test).
    boxed: u8,
    sphere: u8,
    cuboid: u8,
    other: u8,
    /// `prim(p + offset)` of the translated lanes; `size` is the sphere's
    /// radius (in `size[0]`) or the box's half extents.
    offset: [Lanes; 3],
    size: [Lanes; 3],
    inv_lipschitz: Lanes,
}

impl ChildLanes {
    /// The children `ids` (at most [`WIDTH`]) of `children`.
    pub(crate) fn new(children: &[Child], ids: &[u32]) -> ChildLanes {
        assert!(ids.len() <= WIDTH, "at most {WIDTH} children a group");
        let mut g = ChildLanes {
            ids: [u32::MAX; WIDTH],
            min: [[f32::INFINITY; WIDTH]; 3],
            max: [[f32::NEG_INFINITY; WIDTH]; 3],
            boxed: 0,
            sphere: 0,
            cuboid: 0,
            other: 0,
            offset: [[0.0; WIDTH]; 3],
            size: [[0.0; WIDTH]; 3],
            inv_lipschitz: [1.0; WIDTH],
        };
        for (l, &id) in ids.iter().enumerate() {
            let c = &children[id as usize];
            g.ids[l] = id;
            for a in 0..3 {
                (g.min[a][l], g.max[a][l]) = (c.min[a], c.max[a]);
            }
            g.inv_lipschitz[l] = c.inv_lipschitz;
            let bit = 1u8 << l;
            match &c.bound {
                ChildBound::Box => g.boxed |= bit,
                ChildBound::Translated(o, Primitive::Sphere(s)) => {
                    g.sphere |= bit;
                    g.set_offset(l, *o);
                    g.size[0][l] = s.radius;
                }
                ChildBound::Translated(o, Primitive::Cuboid(b)) => {
                    g.cuboid |= bit;
                    g.set_offset(l, *o);
                    for a in 0..3 {
                        g.size[a][l] = b.half[a];
                    }
                }
                ChildBound::Translated(..) => g.other |= bit,
            }
        }
        g
    }

    fn set_offset(&mut self, l: usize, o: Vec3) {
        for a in 0..3 {
            self.offset[a][l] = o[a];
        }
    }

    /// The lanes (bit `l` for lane `l`) whose children can matter to
    /// `ray(t0..=t1)` with `pad`: those passing [`child_meets_segment`]
    /// with `near` when given, else those whose boxes grown by `pad` meet
    /// the segment (`child::segment_meets_box`). `inv` is the ray's
    /// reciprocal direction.
    #[inline(always)]
    // `!(a > b)` on purpose: NaN compares as the scalar test's does.
    #[allow(clippy::too_many_arguments, clippy::neg_cmp_op_on_partial_ord)]
    pub(crate) fn meeting(
        &self,
        children: &[Child],
        pad: f32,
        ray: &Ray,
        inv: &[f32; 3],
        t0: f32,
        t1: f32,
        near: Option<f32>,
    ) -> u8 {
        // `segment_in_box`, lane by lane.
        let grow = pad.max(0.0);
        let (o, d) = (ray.origin.to_array(), ray.dir.to_array());
        // One pass over the lanes, with no branches (the zero components
        // of the direction are the same in every lane), so it vectorises.
        let flat = d.map(|x| x == 0.0);
        let mut meets = [0u32; WIDTH];
        let (mut enter, mut exit) = ([0.0; WIDTH], [0.0; WIDTH]);
        for l in 0..WIDTH {
            let mut ok = true;
            let (mut n, mut f) = (f32::NEG_INFINITY, f32::INFINITY);
            for a in 0..3 {
                let (lo, hi) = (self.min[a][l] - grow, self.max[a][l] + grow);
                ok &= !(lo > hi);
                let x = (lo - o[a]) * inv[a];
                let y = (hi - o[a]) * inv[a];
                ok &= !(flat[a] & ((o[a] < lo) | (o[a] > hi)));
                n = if flat[a] { n } else { n.max(x.min(y)) };
                f = if flat[a] { f } else { f.min(x.max(y)) };
            }
            let yes = ok & (n <= f) & (n <= t1) & (f >= t0);
            (enter[l], exit[l]) = (n, f);
            meets[l] = (yes as u32) << l;
        }
        let meets = meets.iter().fold(0, |a, &b| a | b) as u8;
        let Some(near) = near else {
            return meets;
        };
        if meets & !self.boxed == 0 {
            return meets;
        }

        // The inline interval bounds of `child_meets_segment` over the box
        // around the part of the segment in each child's box.
        let mut bound = [0u32; WIDTH];
        if meets & (self.sphere | self.cuboid) != 0 {
            for l in 0..WIDTH {
                let (a, b) = (enter[l].max(t0), exit[l].min(t1));
                let mut q = [0.0; 3];
                for k in 0..3 {
                    // `ray.at(a)`, `ray.at(b)`, their box and the point of
                    // it (offset) nearest the origin, as glam computes them.
                    let (p0, p1) = (o[k] + d[k] * a, o[k] + d[k] * b);
                    let (mn, mx) = (if p0 < p1 { p0 } else { p1 }, if p0 > p1 { p0 } else { p1 });
                    let (mn, mx) = (mn + self.offset[k][l], mx + self.offset[k][l]);
                    let c = if 0.0 > mn { 0.0 } else { mn };
                    q[k] = (if c < mx { c } else { mx }).abs();
                }
                let size = [self.size[0][l], self.size[1][l], self.size[2][l]];
                let dist = sphere_or_box(q, size, (self.sphere >> l) & 1 != 0);
                let close = dist * self.inv_lipschitz[l] < near * (1.0 + 1e-4) + 1e-6;
                bound[l] = (close as u32) << l;
            }
        }
        let close = bound.iter().fold(0, |a, &b| a | b) as u8;
        let mut keep = meets & (self.boxed | (close & (self.sphere | self.cuboid)));
        let mut rest = meets & self.other;
        while rest != 0 {
            let l = rest.trailing_zeros() as usize;
            rest &= rest - 1;
            if child_meets_segment(&children[self.ids[l] as usize], pad, near, ray, inv, t0, t1) {
                keep |= 1 << l;
            }
        }
        keep
    }
}

/// Up to [`WIDTH`] rays in lanes, for [`ChildLanes::rays_meeting`]: their
/// origins and directions, reciprocal directions (`1/d`, as the scalar
/// tests take them) and, all ones, the components of the direction that
/// are zero.
#[derive(Clone, Copy, Debug)]
pub(crate) struct RayLanes {
    pub o: [Lanes; 3],
    pub d: [Lanes; 3],
    pub inv: [Lanes; 3],
    pub flat: [[u32; WIDTH]; 3],
}

impl RayLanes {
    /// The rays `ray(0..n)`; a short chunk repeats its last ray.
    #[inline(always)]
    pub(crate) fn new<'r>(n: usize, ray: impl Fn(usize) -> &'r Ray) -> RayLanes {
        let mut s =
            RayLanes { o: [[0.0; WIDTH]; 3], d: [[0.0; WIDTH]; 3], inv: [[0.0; WIDTH]; 3], flat: [[0; WIDTH]; 3] };
        for l in 0..WIDTH {
            let ray = ray(l.min(n - 1));
            for a in 0..3 {
                s.o[a][l] = ray.origin[a];
                s.d[a][l] = ray.dir[a];
            }
        }
        // (In lanes, once the directions are.)
        for a in 0..3 {
            for l in 0..WIDTH {
                s.inv[a][l] = 1.0 / s.d[a][l];
                s.flat[a][l] = ((s.d[a][l] == 0.0) as u32).wrapping_neg();
            }
        }
        s
    }

    /// The reciprocal direction of the ray in lane `l`.
    pub(crate) fn inv(&self, l: usize) -> [f32; 3] {
        [self.inv[0][l], self.inv[1][l], self.inv[2][l]]
    }
}

/// A ray segment in each lane of a [`RayLanes`], with the distances of
/// the culling test: `pad` for the grown box, `near` for the interval
/// bound (see [`child_meets_segment`]).
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct SegmentLanes {
    pub t0: Lanes,
    pub t1: Lanes,
    pub pad: Lanes,
    pub near: Lanes,
}

impl ChildLanes {
    /// [`ChildLanes::meeting`] turned around: for the child in lane `k`,
    /// the lanes of `rays` among `live` (bit `l` for ray `l`) whose
    /// segments it can matter to, with the interval bound, deciding for
    /// each ray as `meeting` (and so [`child_meets_segment`]) decides, bit
    /// for bit.
    /// Eight rays against one child cost about what one ray against eight
    /// children does, so a tile with fewer candidates than a group holds
    /// pays for those only. `ray(l)` is the ray in lane `l`, for the
    /// scalar fallback of round boxes and other translated primitives.
    #[inline(always)]
    #[allow(clippy::neg_cmp_op_on_partial_ord, clippy::needless_range_loop)]
    pub(crate) fn rays_meeting<'r>(
        &self,
        k: usize,
        children: &[Child],
        rays: &RayLanes,
        seg: &SegmentLanes,
        live: u8,
        ray: impl Fn(usize) -> &'r Ray,
    ) -> u8 {
        let (o, d, inv, flat) = (&rays.o, &rays.d, &rays.inv, &rays.flat);
        let (min, max) =
            ([self.min[0][k], self.min[1][k], self.min[2][k]], [self.max[0][k], self.max[1][k], self.max[2][k]]);
        // `segment_in_box`, ray by ray, as `meeting` computes it.
        let mut meets = [0u32; WIDTH];
        let (mut enter, mut exit) = ([0.0; WIDTH], [0.0; WIDTH]);
        for l in 0..WIDTH {
            let grow = seg.pad[l].max(0.0);
            let mut ok = true;
            let (mut n, mut f) = (f32::NEG_INFINITY, f32::INFINITY);
            for a in 0..3 {
                let (lo, hi) = (min[a] - grow, max[a] + grow);
                ok &= !(lo > hi);
                let x = (lo - o[a][l]) * inv[a][l];
                let y = (hi - o[a][l]) * inv[a][l];
                let fl = flat[a][l] != 0;
                ok &= !(fl & ((o[a][l] < lo) | (o[a][l] > hi)));
                n = if fl { n } else { n.max(x.min(y)) };
                f = if fl { f } else { f.min(x.max(y)) };
            }
            let yes = ok & (n <= f) & (n <= seg.t1[l]) & (f >= seg.t0[l]);
            (enter[l], exit[l]) = (n, f);
            meets[l] = (yes as u32) << l;
        }
        let meets = meets.iter().fold(0, |a, &b| a | b) as u8 & live;
        let bit = 1u8 << k;
        if meets == 0 || self.boxed & bit != 0 {
            return meets;
        }
        if self.other & bit != 0 {
            let mut keep = 0;
            let mut rest = meets;
            let c = &children[self.ids[k] as usize];
            while rest != 0 {
                let l = rest.trailing_zeros() as usize;
                rest &= rest - 1;
                if child_meets_segment(c, seg.pad[l], seg.near[l], ray(l), &rays.inv(l), seg.t0[l], seg.t1[l]) {
                    keep |= 1 << l;
                }
            }
            return keep;
        }
        // The interval bound of a translated sphere or box, ray by ray.
        let (offset, size) = (
            [self.offset[0][k], self.offset[1][k], self.offset[2][k]],
            [self.size[0][k], self.size[1][k], self.size[2][k]],
        );
        let is_sphere = self.sphere & bit != 0;
        let mut close = [0u32; WIDTH];
        for l in 0..WIDTH {
            let (a, b) = (enter[l].max(seg.t0[l]), exit[l].min(seg.t1[l]));
            let mut q = [0.0; 3];
            for c in 0..3 {
                let (p0, p1) = (o[c][l] + d[c][l] * a, o[c][l] + d[c][l] * b);
                let (mn, mx) = (if p0 < p1 { p0 } else { p1 }, if p0 > p1 { p0 } else { p1 });
                let (mn, mx) = (mn + offset[c], mx + offset[c]);
                let z = if 0.0 > mn { 0.0 } else { mn };
                q[c] = (if z < mx { z } else { mx }).abs();
            }
            let dist = sphere_or_box(q, size, is_sphere);
            let yes = dist * self.inv_lipschitz[k] < seg.near[l] * (1.0 + 1e-4) + 1e-6;
            close[l] = (yes as u32) << l;
        }
        meets & close.iter().fold(0, |a, &b| a | b) as u8
    }

    /// The lanes holding a child.
    pub(crate) fn used(&self) -> u8 {
        self.boxed | self.sphere | self.cuboid | self.other
    }
}

/// The distance at `p` of a sphere of radius `size[0]` (`sphere`) or of a
/// box of half extents `size`, both centred at the origin:
/// `Sphere::distance` or `Cuboid::distance` with glam's arithmetic, written
/// for the lane loops to vectorise, with the square root of the shape asked
/// for only.
#[inline(always)]
pub(crate) fn sphere_or_box(p: [f32; 3], size: [f32; 3], sphere: bool) -> f32 {
    let e = [p[0].abs() - size[0], p[1].abs() - size[1], p[2].abs() - size[2]];
    let pos = e.map(|x| if x > 0.0 { x } else { 0.0 });
    let top = if e[0] > e[1] { e[0] } else { e[1] };
    let top = if top > e[2] { top } else { e[2] };
    let q = if sphere { p } else { pos };
    let r = ((q[0] * q[0]) + (q[1] * q[1]) + (q[2] * q[2])).sqrt();
    if sphere {
        r - size[0]
    } else {
        r + top.min(0.0)
    }
}

/// `ids` in groups of [`WIDTH`], appended to `out`.
pub(crate) fn group(children: &[Child], ids: &[u32], out: &mut Vec<ChildLanes>) {
    out.extend(ids.chunks(WIDTH).map(|c| ChildLanes::new(children, c)));
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::child::segment_meets_box;
    use crate::march::PreparedField;
    use crate::test_rng::Rng;
    use spheretrace_core::{cuboid, plane, round_box, sphere, torus, union, Shape};

    /// The distances at `p` of both shapes of `sphere_or_box`, each with
    /// its own square root (what the lane loops computed before).
    fn sphere_and_box(p: [f32; 3], size: [f32; 3]) -> (f32, f32) {
        let sphere = ((p[0] * p[0]) + (p[1] * p[1]) + (p[2] * p[2])).sqrt() - size[0];
        let e = [p[0].abs() - size[0], p[1].abs() - size[1], p[2].abs() - size[2]];
        let pos = e.map(|x| if x > 0.0 { x } else { 0.0 });
        let top = if e[0] > e[1] { e[0] } else { e[1] };
        let top = if top > e[2] { top } else { e[2] };
        let cuboid = ((pos[0] * pos[0]) + (pos[1] * pos[1]) + (pos[2] * pos[2])).sqrt() + top.min(0.0);
        (sphere, cuboid)
    }

    /// `sphere_or_box` is `sphere_and_box`'s value of the shape asked for,
    /// bit for bit.
    #[test]
    fn sphere_or_box_is_sphere_and_box() {
        let mut rng = Rng(23);
        for _ in 0..20_000 {
            let p = [rng.f(-2.0, 2.0), rng.f(-2.0, 2.0), rng.f(-2.0, 2.0)];
            let size = [rng.f(0.0, 1.0), rng.f(0.0, 1.0), rng.f(0.0, 1.0)];
            let (sphere, cuboid) = sphere_and_box(p, size);
            assert_eq!(sphere_or_box(p, size, true).to_bits(), sphere.to_bits());
            assert_eq!(sphere_or_box(p, size, false).to_bits(), cuboid.to_bits());
        }
    }

    /// Children of every bound kind: translated spheres and boxes (lanes),
    /// round boxes and tight trees (the scalar fallback), boxes only
    /// (a torus) and an unbounded plane.
    fn children(rng: &mut Rng, n: usize) -> PreparedField {
        let mut v: Vec<Shape> = Vec::new();
        for i in 0..n {
            let at = rng.v(3.0);
            let s = rng.f(0.1, 0.8);
            let c = match i % 6 {
                0 | 1 => sphere(s),
                2 => cuboid(Vec3::new(s, 0.5 * s, 0.8 * s)),
                3 => round_box(Vec3::splat(s), 0.1 * s),
                4 => sphere(s).union(&cuboid(Vec3::splat(0.7 * s))),
                _ => torus(s, 0.3 * s),
            };
            v.push(c.translate(at.x, at.y, at.z));
        }
        v.push(plane(Vec3::Y, -4.0));
        // A list, not a hierarchy, is what the groups test.
        PreparedField::new(&union(v), true)
    }

    /// Every child of `data`, and the same in groups.
    fn all_groups(data: &PreparedField) -> (Vec<u32>, Vec<ChildLanes>) {
        let all: Vec<u32> = (0..data.children.len() as u32).collect();
        let mut groups = Vec::new();
        group(&data.children, &all, &mut groups);
        (all, groups)
    }

    /// The lanes give exactly the scalar tests' decisions, on rays with
    /// zero direction components (orthographic views) and grazing pads.
    #[test]
    fn lanes_decide_as_the_scalar_tests() {
        let mut rng = Rng(7);
        let mut kept = [0usize; 2];
        for round in 0..40 {
            let data = children(&mut rng, 5 + round % 19);
            let (all, groups) = all_groups(&data);
            for _ in 0..200 {
                let origin = rng.v(6.0);
                let mut dir = rng.v(1.0).normalize_or(Vec3::Z);
                for a in 0..3 {
                    if rng.next().is_multiple_of(4) {
                        dir[a] = 0.0;
                    }
                }
                let dir = dir.normalize_or(Vec3::NEG_Z);
                let ray = Ray { origin, dir };
                let inv = [1.0 / dir.x, 1.0 / dir.y, 1.0 / dir.z];
                let (t0, t1) = (rng.f(0.0, 2.0), rng.f(2.0, 14.0));
                let pad = if rng.next().is_multiple_of(3) { rng.f(-0.1, 0.0) } else { rng.f(0.0, 1.0) };
                // The interval bound's distance, at most the box's pad (as
                // in a march) or beyond it.
                let near = if rng.next().is_multiple_of(5) { rng.f(0.0, 1.0) } else { pad * rng.f(0.1, 1.0) };
                for intervals in [false, true] {
                    let mut got = Vec::new();
                    for g in &groups {
                        let mut bits = g.meeting(&data.children, pad, &ray, &inv, t0, t1, intervals.then_some(near));
                        while bits != 0 {
                            got.push(g.ids[bits.trailing_zeros() as usize]);
                            bits &= bits - 1;
                        }
                    }
                    let want: Vec<u32> = all
                        .iter()
                        .copied()
                        .filter(|&i| {
                            let c = &data.children[i as usize];
                            if intervals {
                                child_meets_segment(c, pad, near, &ray, &inv, t0, t1)
                            } else {
                                segment_meets_box(c.min, c.max, pad, &ray, &inv, t0, t1)
                            }
                        })
                        .collect();
                    assert_eq!(got, want, "ray {ray:?}, t {t0}..{t1}, pad {pad}, near {near}, intervals {intervals}");
                    kept[intervals as usize] += got.len();
                }
            }
        }
        // Both tests kept children, and the interval bounds dropped some
        // that the boxes kept.
        assert!(kept[1] > 1000 && kept[0] > kept[1], "{kept:?}");
    }

    /// Eight rays against one child (`rays_meeting`) decide as the scalar
    /// test does, ray by ray, on chunks of up to eight rays with their own
    /// segments and distances, some with zero direction components.
    #[test]
    fn ray_lanes_decide_as_the_scalar_test() {
        let mut rng = Rng(11);
        let mut kept = 0usize;
        for round in 0..40 {
            let data = children(&mut rng, 5 + round % 19);
            let (_, groups) = all_groups(&data);
            for _ in 0..30 {
                let n = 1 + (rng.next() % WIDTH as u64) as usize;
                let flat_axis = (rng.next() % 4) as usize;
                let rays: Vec<Ray> = (0..n)
                    .map(|_| {
                        let mut dir = rng.v(1.0).normalize_or(Vec3::Z);
                        if flat_axis < 3 {
                            dir[flat_axis] = 0.0;
                        }
                        Ray { origin: rng.v(6.0), dir: dir.normalize_or(Vec3::NEG_Z) }
                    })
                    .collect();
                let lanes = RayLanes::new(n, |l| &rays[l]);
                let mut seg = SegmentLanes::default();
                for l in 0..n {
                    let (t0, t1) = (rng.f(0.0, 2.0), rng.f(2.0, 14.0));
                    let pad = if rng.next().is_multiple_of(3) { rng.f(-0.1, 0.0) } else { rng.f(0.0, 1.0) };
                    let near = if rng.next().is_multiple_of(5) { rng.f(0.0, 1.0) } else { pad * rng.f(0.1, 1.0) };
                    (seg.t0[l], seg.t1[l], seg.pad[l], seg.near[l]) = (t0, t1, pad, near);
                }
                for g in &groups {
                    for k in 0..WIDTH {
                        if g.used() & (1 << k) == 0 {
                            continue;
                        }
                        let live = (1u16 << n).wrapping_sub(1) as u8;
                        let got = g.rays_meeting(k, &data.children, &lanes, &seg, live, |l| &rays[l]);
                        for (l, ray) in rays.iter().enumerate() {
                            let inv = [1.0 / ray.dir.x, 1.0 / ray.dir.y, 1.0 / ray.dir.z];
                            let c = &data.children[g.ids[k] as usize];
                            let want = child_meets_segment(c, seg.pad[l], seg.near[l], ray, &inv, seg.t0[l], seg.t1[l]);
                            assert_eq!(got & (1 << l) != 0, want, "child {}, ray {ray:?}, lane {l}", g.ids[k]);
                            kept += want as usize;
                        }
                    }
                }
            }
        }
        assert!(kept > 500, "{kept}");
    }
}
