//! The children of the root union as the marchers cull them: each one's
//! box, Lipschitz bound, interval rule and fixed material, and the tests
//! of whether a child can matter along a stretch of ray. Both the
//! one-ray field ([`crate::march`]) and the tile culling
//! ([`crate::cull`]) build on this module; it depends on neither.

use glam::{Vec3, Vec3A};
use spheretrace_core::primitives::{Plane, Primitive};
use spheretrace_core::{Material, Node, Shape};

use crate::camera::Ray;

/// A child of the root union, for culling.
#[derive(Clone, Debug)]
pub(crate) struct Child {
    pub min: Vec3A,
    pub max: Vec3A,
    /// `1 / L` of this child alone: `min_i D_i/L_i` is a bound of the
    /// union, so a twisted or displaced object slows the march only near
    /// itself, not across the whole scene.
    pub inv_lipschitz: f32,
    pub shape: Shape,
    /// How [`child_meets_segment`] bounds this child over a stretch of ray.
    pub bound: ChildBound,
    /// The child is this plane primitive (under material tags).
    pub plane: Option<Plane>,
    /// The material of every point of the child, when it does not depend
    /// on the point ([`fixed_material`]).
    pub material: Option<Material>,
}

impl Child {
    /// A (translated) sphere: [`Field::distance`](crate::march::Field::distance) evaluates it wherever
    /// the best value so far is positive, without its box test, which
    /// costs about as much as the sphere and cannot lower the minimum of
    /// an exact child (its distance is at least its box distance).
    pub(crate) fn skips_box_test(&self) -> bool {
        matches!(self.bound, ChildBound::Translated(_, Primitive::Sphere(_)))
    }
}

/// The material [`PreparedField::material`](crate::march::PreparedField::material) gives every point of `child`
/// when that does not depend on the point: the child is one material tag
/// over a subtree without tags (the tag), or has no tag at all (the root's
/// innermost tag, or the default). `None` otherwise, and for trees too
/// large to look through.
pub(crate) fn fixed_material(child: &Shape, root_materials: &[Material]) -> Option<Material> {
    fn untagged(s: &Shape) -> bool {
        !matches!(s.node(), Node::Material { .. }) && s.children().into_iter().all(untagged)
    }
    if child.node_count() > 4096 {
        return None;
    }
    match child.node() {
        Node::Material { shape, material } => untagged(shape).then_some(*material),
        _ => untagged(child).then(|| root_materials.first().copied().unwrap_or_default()),
    }
}

/// The interval bound of a child used to cull it along rays.
#[derive(Clone, Debug)]
pub(crate) enum ChildBound {
    /// Its box only. [`Shape::interval`] over any other tree costs more
    /// than it saves: where the rules are tight it is several evaluations'
    /// work, and along perspective rays the box around a slanted segment
    /// is wide, so it seldom culls (8% of the tests on the default scene).
    /// Every example rendered faster without it, by up to 30%.
    Box,
    /// `prim(p + offset)`, a translated sphere, box or round box (the most
    /// common objects): `Shape::interval`'s rule, inline.
    Translated(Vec3, Primitive),
}

impl ChildBound {
    pub(crate) fn of(shape: &Shape) -> ChildBound {
        match translated_primitive(shape) {
            Some((o, p)) => ChildBound::Translated(o, p),
            None => ChildBound::Box,
        }
    }
}

/// `shape` without the material tags at its top.
fn under_tags(shape: &Shape) -> &Shape {
    let mut s = shape;
    while let Node::Material { shape, .. } = s.node() {
        s = shape;
    }
    s
}

/// `Some(plane)` when `shape` (under material tags) is a plane primitive.
pub(crate) fn as_plane(shape: &Shape) -> Option<Plane> {
    match under_tags(shape).node() {
        Node::Primitive(Primitive::Plane(plane)) => Some(*plane),
        _ => None,
    }
}

/// `Some((offset, prim))` when `shape` (under material tags) is
/// `prim(p + offset)` for a sphere, box or round box `prim`.
pub(crate) fn translated_primitive(shape: &Shape) -> Option<(Vec3, Primitive)> {
    let s = under_tags(shape);
    let (offset, s) = match s.node() {
        Node::Transform { shape, inverse, factor } if inverse.matrix3 == glam::Mat3A::IDENTITY && *factor == 1.0 => {
            (Vec3::from(inverse.translation), shape)
        }
        _ => (Vec3::ZERO, s),
    };
    match s.node() {
        Node::Primitive(p @ (Primitive::Sphere(_) | Primitive::Cuboid(_) | Primitive::RoundBox(_))) => {
            Some((offset, p.clone()))
        }
        _ => None,
    }
}

/// Whether the box `[min, max]` grown by `pad` meets `ray(t0..=t1)`: the
/// slab test of [`Aabb::ray_interval`], the same operations in the same
/// order, with the ray's reciprocal direction `inv` computed once.
#[inline(always)]
pub(crate) fn segment_meets_box(min: Vec3A, max: Vec3A, pad: f32, ray: &Ray, inv: &[f32; 3], t0: f32, t1: f32) -> bool {
    segment_in_box(min, max, pad, ray, inv, t0, t1).is_some()
}

/// The part `[a, b]` of `ray(t0..=t1)` inside the box `[min, max]` grown
/// by `pad` (see [`segment_meets_box`]), if any.
#[inline(always)]
fn segment_in_box(min: Vec3A, max: Vec3A, pad: f32, ray: &Ray, inv: &[f32; 3], t0: f32, t1: f32) -> Option<(f32, f32)> {
    let pad = pad.max(0.0);
    let (lo, hi) = (min - Vec3A::splat(pad), max + Vec3A::splat(pad));
    if lo.cmpgt(hi).any() {
        return None;
    }
    // Arrays, not `Vec3` indexing (a match per access).
    let (lo, hi) = (lo.to_array(), hi.to_array());
    let (o, d) = (ray.origin.to_array(), ray.dir.to_array());
    let (mut near, mut far) = (f32::NEG_INFINITY, f32::INFINITY);
    for i in 0..3 {
        if d[i] == 0.0 {
            if o[i] < lo[i] || o[i] > hi[i] {
                return None;
            }
            continue;
        }
        let a = (lo[i] - o[i]) * inv[i];
        let b = (hi[i] - o[i]) * inv[i];
        near = near.max(a.min(b));
        far = far.min(a.max(b));
    }
    (near <= far && near <= t1 && far >= t0).then(|| (near.max(t0), far.min(t1)))
}

/// Whether child `c` can matter to `ray(t0..=t1)`: its box grown by `pad`
/// meets the segment, and over the box around the part of the segment
/// inside it, the lower bound of `D_c/L_c` by interval arithmetic
/// ([`Shape::interval`]'s rule, for a translated primitive; see
/// [`ChildBound`]) is below `near`. A child that fails the box test stays
/// at least `pad` from every point of the segment; one that fails the
/// bound stays at least `near` from it. Leaving either out changes
/// neither where the union is below that distance nor the safety of a
/// step (see [`Field::restrict_to_segment`](crate::march::Field::restrict_to_segment)).
///
/// A march passes `near = ε(t_end)` ([`MarchParams::near`](crate::march::MarchParams::near)), the widest ε
/// of its segment: a child kept at least that far from every point of the
/// segment can be neither hit (`D/L < ε`) nor found by the
/// closest-approach search, so the ray need not step around it. The box
/// test keeps the wider `pad` ([`MarchParams::pad`](crate::march::MarchParams::pad)), within which a ray
/// that runs out of steps counts as a hit ([`GRAZING_FACTOR`](crate::march::GRAZING_FACTOR)).
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub(crate) fn child_meets_segment(c: &Child, pad: f32, near: f32, ray: &Ray, inv: &[f32; 3], t0: f32, t1: f32) -> bool {
    let Some((a, b)) = segment_in_box(c.min, c.max, pad, ray, inv, t0, t1) else {
        return false;
    };
    let ChildBound::Translated(o, prim) = &c.bound else {
        return true;
    };
    // `Shape::interval`'s rule for a translated primitive, inline: the
    // primitive at the point of the segment's box nearest its centre.
    let (p, q) = (ray.at(a), ray.at(b));
    let (min, max) = (p.min(q), p.max(q));
    let closest = Vec3::ZERO.clamp(min + *o, max + *o).abs();
    let lo = match prim {
        Primitive::Sphere(s) => s.distance(closest),
        Primitive::Cuboid(b) => b.distance(closest),
        _ => prim.distance(closest),
    };
    // Slack for the rounding of the bound.
    lo * c.inv_lipschitz < near * (1.0 + 1e-4) + 1e-6
}
