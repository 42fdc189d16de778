//! Shading (§2.2–2.3 of the paper): normals from the field's gradient,
//! Blinn-Phong lighting from point and directional lights, hard and soft
//! shadows, ambient occlusion, mirror reflections, fog and the background.
//! Everything is linear RGB; the sRGB encoding happens when images are
//! written.
//!
//! The per-ray function is [`Shader::primary`]; the image loop that calls it
//! lives in [`crate::render`](mod@crate::render).
//!
//! # Shadows
//!
//! A shadow ray leaves the hit point offset along the normal by
//! [`shadow_bias`] (so that it does not find the surface it starts on) and
//! runs toward the light: up to the light for a point light, out of the
//! scene for a directional one. It is clipped to the shape's bounding box
//! like a primary ray (padded by the penumbra width for soft shadows).
//!
//! The value returned is the *visibility* `v ∈ [0, 1]` of the light, 1 for
//! fully lit; the paper's `shadow` (1 for fully occluded) is `1 - v`.
//!
//! * Hard: `v = 0` if the ray comes within the threshold of a surface
//!   (a threshold that grows from 0 near the origin, [`blocks`]).
//! * Soft, classic: `v = min_t k·h(t)/t` over the march, with `h` the field
//!   value at distance `t` (Quilez, "penumbra shadows", 2010).
//! * Soft, improved: the closest approach between two steps is estimated
//!   from the previous step's distance `ph`: `y = h²/(2·ph)`, `d = sqrt(h² -
//!   y²)`, `v = min k·d / (t - y)` (Quilez 2013), then smoothstepped.
//!
//! `k` comes from the light's `softness`: `k = 1 / softness`, so `softness`
//! is the tangent of the light's apparent angular radius (the half-angle of
//! the penumbra cone): `k·h/t < 1` exactly when a blocker at distance `h`
//! from the ray hides part of a disc of that angular radius. A softness of 0
//! gives hard shadows whatever the mode; 0.02–0.1 looks like a large soft
//! light.

use glam::Vec3;
use spheretrace_core::primitives::Plane;
use spheretrace_core::Material;

use crate::camera::{Footprint, Ray};
use crate::march::{march, Field, InsideStart, March, MarchParams, REFINE_TOLERANCE};
use crate::scene::{AmbientOcclusion, Background, Fog, Light, Settings, ShadowMode};

/// Highest `k` used for soft shadows; larger values are hard shadows.
const MAX_SHADOW_K: f32 = 1e4;

/// The offset along the normal of rays leaving a surface at distance `t`
/// from the camera. It must clear the refinement tolerance (the hit lies up
/// to that far outside the surface) and the shadow threshold, with margin.
#[inline]
pub fn shadow_bias(t: f32) -> f32 {
    (100.0 * REFINE_TOLERANCE * t.max(1.0)).max(1e-3)
}

/// A light with its parameters checked and turned into what shading uses.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PreparedLight {
    pub kind: LightKind,
    /// `color · intensity`.
    pub radiance: Vec3,
    /// The soft-shadow factor `k = 1 / softness`; `None` for hard shadows.
    pub k: Option<f32>,
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub enum LightKind {
    Point {
        position: Vec3,
        falloff: bool,
    },
    /// `to_light` is the unit vector toward the light.
    Directional {
        to_light: Vec3,
    },
}

impl PreparedLight {
    /// Checks `light` and prepares it; the error says what is wrong.
    pub fn new(light: &Light) -> Result<PreparedLight, String> {
        let (kind, color, intensity, softness) = match *light {
            Light::Point { position, color, intensity, softness, falloff } => {
                if !position.is_finite() {
                    return Err(format!("point light position {position} is not finite"));
                }
                (LightKind::Point { position, falloff }, color, intensity, softness)
            }
            Light::Directional { direction, color, intensity, softness } => {
                let d = direction
                    .try_normalize()
                    .ok_or_else(|| format!("directional light direction {direction} is zero or not finite"))?;
                (LightKind::Directional { to_light: -d }, color, intensity, softness)
            }
        };
        if !(color.is_finite() && color.min_element() >= 0.0) {
            return Err(format!("light colour {color} must be finite and non-negative"));
        }
        if !(intensity.is_finite() && intensity >= 0.0) {
            return Err(format!("light intensity {intensity} must be finite and non-negative"));
        }
        if !(softness.is_finite() && softness >= 0.0) {
            return Err(format!("light softness {softness} must be finite and non-negative"));
        }
        let k = (softness > 0.0).then(|| (1.0 / softness).min(MAX_SHADOW_K));
        Ok(PreparedLight { kind, radiance: color * intensity, k })
    }
}

/// A shadow ray: from `ray.origin` toward the light, up to `t_max`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ShadowRay {
    pub ray: Ray,
    pub t_max: f32,
    pub max_steps: u32,
    /// A field value below this blocks the ray, once it is
    /// `threshold / SHADOW_CONE` from its origin ([`blocks`]).
    pub threshold: f32,
}

/// The slope of the blocking threshold near a shadow ray's origin
/// ([`blocks`]): the sine of the smallest angle between the ray and a
/// surface it leaves for which the ray still counts as free.
pub const SHADOW_CONE: f32 = 0.25;

/// Whether the field value `d` at `t` along a shadow ray blocks it:
/// `d < min(threshold, SHADOW_CONE·t)`.
///
/// The origin lies one bias off the surface, but a hit point in a concave
/// crease (a floor against a wall, a drilled hole, a sub-pixel gap) is also
/// within the bias of the other surface of the crease: against the full
/// threshold, the ray would count as blocked where it starts, even where it
/// leaves both surfaces toward the light, and such points show as dark
/// specks along every crease. Near the origin the threshold therefore
/// grows with `t`, as a cone: a ray that moves away from the surfaces
/// around its origin (the field growing by at least `SHADOW_CONE` per unit
/// of `t`) stays clear of it, while one that runs into a surface still
/// meets it, since there `d` falls to 0 at a `t > 0`. A start inside the
/// solid (`d < 0`) blocks. Every marcher of shadows (hard, soft, one ray
/// or eight) decides with this one test.
#[inline(always)]
pub(crate) fn blocks(d: f32, threshold: f32, t: f32) -> bool {
    d < threshold.min(SHADOW_CONE * t)
}

/// The light's visibility along `sray` (1: lit, 0: in shadow) by `mode`,
/// with soft-shadow factor `k` (`None`: hard).
pub fn visibility(field: &mut Field<'_>, sray: &ShadowRay, mode: ShadowMode, k: Option<f32>) -> f32 {
    match (mode, k) {
        (ShadowMode::None, _) => 1.0,
        (ShadowMode::Hard, _) | (_, None) => hard_shadow(field, sray),
        (ShadowMode::SoftClassic, Some(k)) => soft_shadow(field, sray, k, false),
        (ShadowMode::SoftImproved, Some(k)) => soft_shadow(field, sray, k, true),
    }
}

/// The part `[t0, t1]` of the shadow ray inside the box padded by `pad`.
#[inline(always)]
fn shadow_interval(field: &Field<'_>, sray: &ShadowRay, pad: f32) -> Option<(f32, f32)> {
    let (b0, b1) = field.bounds().pad(pad).ray_interval(sray.ray.origin, sray.ray.dir)?;
    let t0 = b0.max(0.0);
    let t1 = b1.min(sray.t_max);
    (t0 <= t1).then_some((t0, t1))
}

/// Hard shadow: 0 if the ray comes within `threshold` of a surface before
/// `t_max`, else 1. A ray that runs out of steps counts as lit unless it is
/// creeping along a surface (within a few thresholds).
pub fn hard_shadow(field: &mut Field<'_>, sray: &ShadowRay) -> f32 {
    let Some((t, t1)) = shadow_interval(field, sray, 0.0) else {
        return 1.0;
    };
    field.restrict_to_segment(&sray.ray, t, t1, 4.0 * sray.threshold);
    if field.restricted_to_nothing() {
        field.unrestrict();
        return 1.0;
    }
    let v = hard_shadow_segment(field, sray, t, t1);
    field.unrestrict();
    v
}

fn hard_shadow_segment(field: &mut Field<'_>, sray: &ShadowRay, mut t: f32, t1: f32) -> f32 {
    // Steps of `h = D/L`; the threshold is compared with `D = h·L`.
    let mut d = f32::INFINITY;
    for _ in 0..sray.max_steps {
        let h = field.distance(sray.ray.at(t));
        d = h / field.last_inv_lipschitz();
        if blocks(d, sray.threshold, t) {
            return 0.0;
        }
        t += h;
        if t > t1 {
            return 1.0;
        }
    }
    if d < 4.0 * sray.threshold {
        0.0
    } else {
        1.0
    }
}

/// Soft shadow, classic (`improved = false`) or improved form; see the
/// module docs.
pub fn soft_shadow(field: &mut Field<'_>, sray: &ShadowRay, k: f32, improved: bool) -> f32 {
    let Some((t, t1)) = soft_shadow_start(field, sray, k, improved) else {
        return 1.0;
    };
    let mut m = SoftShadow::new(t);
    let v = loop {
        let h = field.distance(sray.ray.at(m.t));
        if let Some(v) = m.feed(h, field.last_inv_lipschitz(), sray, k, improved, t1) {
            break v;
        }
    };
    field.unrestrict();
    v
}

/// The segment `[t, t1]` a soft shadow marches, with `field` restricted to
/// the objects that can matter there; `None` (and no restriction) when the
/// light is fully visible without a step. Inlined, so that the packet
/// marcher's copy is compiled for its SIMD target too.
#[inline(always)]
pub(crate) fn soft_shadow_start(field: &mut Field<'_>, sray: &ShadowRay, k: f32, improved: bool) -> Option<(f32, f32)> {
    // The penumbra test k·h/t < 1 can only fire within t/k of the surface.
    // Where the ray leaves the box at t_exit, that is t_exit/k: pad the box
    // by as much and stop there. (Farther out, h grows with the distance to
    // the box as fast as t/k does, except for rays grazing a box face.)
    let (_, t_exit) = shadow_interval(field, sray, 0.0)?;
    let pad = (t_exit / k).min(1e6);
    let (t, t1) = shadow_interval(field, sray, pad)?;
    if sray.max_steps == 0 {
        return None;
    }
    field.restrict_to_segment(&sray.ray, t, t1, (t1 / k).min(1e6));
    let lit = field.restricted_to_nothing()
        || field.lone_plane().is_some_and(|(plane, inv_l)| plane_keeps_lit(&plane, inv_l, sray, k, improved, t));
    if lit {
        field.unrestrict();
        return None;
    }
    Some((t, t1))
}

/// Whether a soft shadow whose only object is the half-space `plane`
/// (field value `h = plane.distance(p)·inv_l`) stays fully lit along
/// `sray` from `t0`, so that its march would return exactly 1. This spares
/// the march of most shadow rays leaving the ground, a dozen steps or more
/// each that only climb away from it.
///
/// Along the ray `h(t) = h(0) + s·t` with `s = (n·dir)·inv_l`. When the ray
/// climbs (`s > 0`) from an origin outside (`h(0) >= 0`), every sample has
/// `h >= h(t0)`, so none blocks if `h(t0)` is above the threshold, and
/// `h >= s·t`, so the classic term `k·h/t` is at least `k·s`. Between the
/// improved estimate's samples, a step of `ph` (the last value) makes
/// `h = (1 + s)·ph`, so `y = h²/(2ph) = (1 + s)·h/2`,
/// `d = √(h² − y²) = h·√(1 − (1 + s)²/4)` and `t − y <= h/s − y`: its term
/// `k·d/(t − y)` is at least `k·s·√(3 + s) / (√(1 − s)·(2 + s))`, and its
/// first one is the classic term. Both must be at least 1.25 (well clear of
/// 1, for the rounding of the samples); the improved bound is used only
/// for `s <= 0.9`, where `h² − y²` keeps its digits.
pub(crate) fn plane_keeps_lit(plane: &Plane, inv_l: f32, sray: &ShadowRay, k: f32, improved: bool, t0: f32) -> bool {
    let s = plane.normal.dot(sray.ray.dir) * inv_l;
    let at_origin = plane.distance(sray.ray.origin) * inv_l;
    let p0 = sray.ray.at(t0);
    let h0 = plane.distance(p0) * inv_l;
    let rounding = 1e-5 * (1.0 + p0.abs().max_element() + plane.offset.abs());
    if !(s > 0.0 && at_origin >= 0.0 && h0 >= 1.25 * sray.threshold + rounding && k.is_finite()) {
        return false;
    }
    let bound = if improved {
        if s > 0.9 {
            return false;
        }
        (k * s).min(k * s * (3.0 + s).sqrt() / ((1.0 - s).sqrt() * (2.0 + s)))
    } else {
        k * s
    };
    bound >= 1.25
}

/// The march of a soft shadow as a state machine: the field is wanted at
/// `ray(t)`, and [`SoftShadow::feed`] takes it and returns the visibility
/// once the march is over.
///
/// It steps by `D/L` (a safe step) and measures the penumbra with the
/// field's own value `D`, so that the shadow of a shape does not depend on
/// how large a Lipschitz bound its field has. The improved estimate's
/// geometry (two empty balls a step apart, Quilez's `y = h²/(2·h_p)`) holds
/// for the values `h = D/L` that the steps are made of, so it is computed
/// from them, and only the closest approach `√(h² − y²)` it finds is scaled
/// back to the field's units (times `L`). `D` itself may more than double
/// from one step to the next when `L > 1`, where the balls of radii `D`
/// would not meet.
#[derive(Clone, Copy, Debug)]
pub(crate) struct SoftShadow {
    pub t: f32,
    res: f32,
    /// The previous value `h = D/L`.
    ph: f32,
    steps: u32,
}

/// The estimate of the improved soft shadow at a sample `h` (the value
/// `D/L`) after a sample `ph` (see [`SoftShadow`]): `(y, √(h² − y²))`.
#[inline(always)]
fn closest_approach(h: f32, ph: f32) -> (f32, f32) {
    let y = if ph.is_finite() { h * h / (2.0 * ph) } else { 0.0 };
    (y, (h * h - y * y).max(0.0).sqrt())
}

impl SoftShadow {
    pub(crate) fn new(t: f32) -> SoftShadow {
        SoftShadow { t, res: 1.0, ph: f32::INFINITY, steps: 0 }
    }

    /// Takes the field value `h = D/L` at `ray(t)`, `inv_l` being the `1/L`
    /// that divided it ([`Field::last_inv_lipschitz`]).
    #[inline]
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn feed(
        &mut self,
        h: f32,
        inv_l: f32,
        sray: &ShadowRay,
        k: f32,
        improved: bool,
        t1: f32,
    ) -> Option<f32> {
        let t = self.t;
        let d = h / inv_l;
        if blocks(d, sray.threshold, t) {
            return Some(0.0);
        }
        if improved {
            let (y, e) = closest_approach(h, self.ph);
            let e = e / inv_l;
            let ty = t - y;
            if ty > 0.0 {
                self.res = self.res.min(k * e / ty);
            }
        } else if t > 0.0 {
            self.res = self.res.min(k * d / t);
        }
        if self.res < 1e-3 {
            return Some(0.0);
        }
        self.ph = h;
        self.t = t + h;
        self.steps += 1;
        if self.t > t1 || self.steps >= sray.max_steps {
            let res = self.res.clamp(0.0, 1.0);
            return Some(if improved { res * res * (3.0 - 2.0 * res) } else { res });
        }
        None
    }
}

/// Eight [`SoftShadow`] marches side by side, structure of arrays, with
/// [`SoftShadow::feed`]'s arithmetic lane by lane and no branches.
#[derive(Clone, Copy, Debug)]
pub(crate) struct SoftShadowLanes {
    pub t: [f32; 8],
    res: [f32; 8],
    ph: [f32; 8],
    steps: [u32; 8],
    /// Each lane's ray: its threshold, step limit, factor `k` and end.
    threshold: [f32; 8],
    max_steps: [u32; 8],
    k: [f32; 8],
    t1: [f32; 8],
}

impl Default for SoftShadowLanes {
    fn default() -> Self {
        SoftShadowLanes {
            t: [0.0; 8],
            res: [1.0; 8],
            ph: [f32::INFINITY; 8],
            steps: [0; 8],
            threshold: [0.0; 8],
            max_steps: [0; 8],
            k: [0.0; 8],
            t1: [0.0; 8],
        }
    }
}

impl SoftShadowLanes {
    /// Starts lane `l` on `sray` with factor `k` over `[t, t1]`, as
    /// [`SoftShadow::new`].
    pub(crate) fn start(&mut self, l: usize, sray: &ShadowRay, k: f32, t: f32, t1: f32) {
        let m = SoftShadow::new(t);
        (self.t[l], self.res[l], self.ph[l], self.steps[l]) = (m.t, m.res, m.ph, m.steps);
        (self.threshold[l], self.max_steps[l], self.k[l], self.t1[l]) = (sray.threshold, sray.max_steps, k, t1);
    }

    /// [`SoftShadow::feed`] of the values `h` in the lanes of `live`,
    /// divided by `inv_l` (`None`: by 1): returns those whose marches are
    /// over, with their visibilities in `vis`. The other lanes keep their
    /// state (a free lane's point stays where its last march ended,
    /// finite).
    #[inline(always)]
    pub(crate) fn feed(
        &mut self,
        live: u8,
        h: &[f32; 8],
        inv_l: Option<&[f32; 8]>,
        improved: bool,
        vis: &mut [f32; 8],
    ) -> u8 {
        let mut done = [0u32; 8];
        let mut new = *self;
        let inv_l = inv_l.copied().unwrap_or([1.0; 8]);
        let mut d = [0.0; 8];
        for l in 0..8 {
            d[l] = h[l] / inv_l[l];
        }
        for l in 0..8 {
            let on = (live >> l) & 1 != 0;
            let (t, h, d) = (self.t[l], h[l], d[l]);
            let blocked = blocks(d, self.threshold[l], t);
            let mut res = self.res[l];
            if improved {
                let (y, e) = closest_approach(h, self.ph[l]);
                let e = e / inv_l[l];
                let ty = t - y;
                let r = res.min(self.k[l] * e / ty);
                res = if ty > 0.0 { r } else { res };
            } else {
                let r = res.min(self.k[l] * d / t);
                res = if t > 0.0 { r } else { res };
            }
            let dark = blocked | (res < 1e-3);
            let (t, steps) = (t + h, self.steps[l] + 1);
            new.res[l] = if on { res } else { self.res[l] };
            new.ph[l] = if on { h } else { self.ph[l] };
            new.t[l] = if on { t } else { self.t[l] };
            new.steps[l] = if on { steps } else { self.steps[l] };
            let end = (t > self.t1[l]) | (steps >= self.max_steps[l]);
            let c = res.clamp(0.0, 1.0);
            let lit = if improved { c * c * (3.0 - 2.0 * c) } else { c };
            vis[l] = if dark { 0.0 } else { lit };
            done[l] = ((on & (dark | end)) as u32) << l;
        }
        crate::march::store_whole(self, new);
        done.iter().fold(0, |a, &b| a | b) as u8
    }
}

/// Ambient occlusion at surface point `p` with unit normal `n`, sampled at
/// `ao.samples` points `p + i·step·n`, `i = 1..=samples`. At each one an
/// open surface would have the field value `i·step`; the shortfall
/// `i·step - D` is occlusion. With weights halving outward,
/// `ao = clamp(1 - strength · Σ wᵢ(hᵢ - Dᵢ) / Σ wᵢhᵢ, 0, 1)`: 1 for an open
/// plane, 0 for a point buried in a crack. (Quilez's formulation, normalised
/// so that `strength` is scale-free.)
///
/// `D` is the field's own value ([`Field::value`]), not `D/L`: occlusion
/// does not depend on how large a Lipschitz bound the field has.
pub fn ambient_occlusion(field: &mut Field<'_>, p: Vec3, n: Vec3, ao: &AmbientOcclusion) -> f32 {
    occlusion(ao, p, n, |q| field.value(q))
}

/// The sample points of [`ambient_occlusion`] at `p` with normal `n`, in
/// order (none when it needs no evaluation).
pub(crate) fn occlusion_points(ao: &AmbientOcclusion, p: Vec3, n: Vec3, out: &mut Vec<Vec3>) {
    occlusion(ao, p, n, |q| {
        out.push(q);
        0.0
    });
}

/// [`ambient_occlusion`] with the field values from `field`, called at the
/// sample points in order.
pub(crate) fn occlusion(ao: &AmbientOcclusion, p: Vec3, n: Vec3, mut field: impl FnMut(Vec3) -> f32) -> f32 {
    if ao.samples == 0 || ao.strength.is_nan() || ao.strength <= 0.0 || ao.step.is_nan() || ao.step <= 0.0 {
        return 1.0;
    }
    let (mut occ, mut total, mut w) = (0.0f32, 0.0f32, 1.0f32);
    for i in 1..=ao.samples {
        let h = ao.step * i as f32;
        let d = field(p + h * n);
        occ += w * (h - d).clamp(0.0, h);
        total += w * h;
        w *= 0.5;
    }
    (1.0 - ao.strength * occ / total).clamp(0.0, 1.0)
}

/// The colour of a ray with unit direction `dir` that hits nothing.
pub fn background(bg: &Background, dir: Vec3) -> Vec3 {
    match *bg {
        Background::Solid(c) => c,
        Background::Sky { horizon, zenith } => horizon.lerp(zenith, dir.y.clamp(0.0, 1.0)),
    }
}

/// Exponential distance fog: `mix(color, fog, 1 - exp(-density·t))`.
pub fn apply_fog(color: Vec3, fog: &Fog, t: f32) -> Vec3 {
    let f = 1.0 - (-fog.density * t).exp();
    color.lerp(fog.color, f.clamp(0.0, 1.0))
}

/// Blinn-Phong for one light: `(diffuse·albedo + specular·(n·h)^s) · (n·l) ·
/// radiance`, where `h = normalize(l + v)` and `v` points back to the eye.
/// Zero when the light is behind the surface.
///
/// The specular term is weighted by `n·l` too: unweighted, a light behind
/// the object puts the half vector near the terminator, and the highlight
/// would end in a hard line where `n·l` reaches 0.
pub fn blinn_phong(m: &Material, n: Vec3, to_light: Vec3, to_eye: Vec3, radiance: Vec3) -> Vec3 {
    let ndl = n.dot(to_light);
    if ndl <= 0.0 {
        return Vec3::ZERO;
    }
    let h = (to_light + to_eye).normalize_or_zero();
    let spec = if m.specular > 0.0 { m.specular * n.dot(h).max(0.0).powf(m.shininess.max(0.0)) } else { 0.0 };
    (m.diffuse * m.color + Vec3::splat(spec)) * (ndl * radiance)
}

/// Everything the frame records about one primary ray.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PixelSample {
    /// Linear RGB.
    pub color: Vec3,
    /// t along the unit ray; +inf for a miss.
    pub depth: f32,
    /// Unit normal; zero for a miss.
    pub normal: Vec3,
    pub steps: u32,
    /// Hit point; +inf for a miss.
    pub position: Vec3,
    /// Albedo; zero for a miss.
    pub albedo: Vec3,
}

/// The secondary rays of a primary hit traced elsewhere (the packet
/// engine), for [`Shader::sample`]: the visibility of each light that
/// lights it ([`Shader::shadow_rays`], in light order) and the ambient
/// occlusion ([`occlusion_points`]).
#[derive(Clone, Copy, Debug)]
pub(crate) struct Traced<'v> {
    /// The visibilities of the lights that add something, in light order,
    /// and their unshadowed terms ([`Shader::shadow_rays`]).
    pub vis: &'v [f32],
    pub direct: &'v [Vec3],
    pub ao: f32,
    /// The colour seen in the surface's mirror direction
    /// ([`Shader::reflection`]), when the surface reflects and that was
    /// traced too; `None` traces it here.
    pub reflected: Option<Vec3>,
}

/// A surface point found by a march.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Surface {
    t: f32,
    position: Vec3,
    normal: Vec3,
    material: Material,
}

/// The per-ray shading function: marches, shades and recurses for
/// reflections. One per thread (it owns the [`Field`] and its counter);
/// the scene and prepared lights are shared.
pub struct Shader<'a> {
    field: Field<'a>,
    settings: &'a Settings,
    lights: &'a [PreparedLight],
    footprint: Footprint,
}

impl<'a> Shader<'a> {
    /// A shader for `field` with the scene's `settings` and prepared
    /// `lights`; `footprint` is the primary rays' pixel footprint.
    pub fn new(field: Field<'a>, settings: &'a Settings, lights: &'a [PreparedLight], footprint: Footprint) -> Self {
        Shader { field, settings, lights, footprint }
    }

    /// Field evaluations so far.
    pub fn evaluations(&self) -> u64 {
        self.field.evaluations()
    }

    fn params(&self, footprint: Footprint, t_min: f32) -> MarchParams {
        MarchParams {
            max_steps: self.settings.max_steps.saturating_mul(self.field.step_scale()),
            max_distance: self.settings.max_distance,
            epsilon: self.settings.epsilon,
            footprint,
            t_min,
            inside: InsideStart::MarchOut,
            mode: self.settings.march,
        }
    }

    /// The march settings of primary rays.
    pub fn primary_params(&self) -> MarchParams {
        self.params(self.footprint, 0.0)
    }

    /// Counts evaluations made for this shader elsewhere (the packet
    /// marcher's).
    pub(crate) fn count(&mut self, n: u64) {
        self.field.count(n);
    }

    /// The pixel sample of a primary ray already marched by the packet
    /// marcher: shaded when `shade`, and with its material (albedo) unless
    /// `geometry` (depth and normals only). Everything after the march is
    /// the single-ray code, so the sample is the one [`Shader::primary`]
    /// (or [`Shader::probe`]) gives.
    pub(crate) fn finish(&mut self, ray: &Ray, m: &March, shade: bool, geometry: bool) -> PixelSample {
        let s = self.surface_of(ray, m, geometry);
        self.sample(ray, m, s.as_ref(), shade, None)
    }

    /// The surface point, normal and material (unless `geometry`) where
    /// the march `m` of `ray` hit; `None` for a miss.
    pub(crate) fn surface_of(&mut self, ray: &Ray, m: &March, geometry: bool) -> Option<Surface> {
        self.surface_given(ray, m, geometry, Vec3::NAN)
    }

    /// [`Shader::surface_of`] with the unit normal by central differences
    /// already known, unless it is NaN ([`crate::packet::PacketTracer::normals`]).
    pub(crate) fn surface_given(&mut self, ray: &Ray, m: &March, geometry: bool, normal: Vec3) -> Option<Surface> {
        if !m.is_hit() {
            return None;
        }
        let position = ray.at(m.t);
        let (mut normal, material) = if normal.is_nan() {
            self.field.surface(position, self.settings.normal, !geometry, m.winner)
        } else {
            self.field.surface_given(position, normal, !geometry, m.winner)
        };
        if normal == Vec3::ZERO {
            normal = -ray.dir;
        }
        let material = if geometry { Material { color: Vec3::ZERO, ..material } } else { material };
        Some(Surface { t: m.t, position, normal, material })
    }

    /// The position and normal of hit `m` of a geometry render (no
    /// material), its normal `normal` computed by the packet marcher (not
    /// NaN): those of [`Shader::surface_given`].
    #[inline]
    pub(crate) fn geometry_given(&mut self, ray: &Ray, m: &March, normal: Vec3) -> (Vec3, Vec3) {
        debug_assert!(m.is_hit() && !normal.is_nan());
        let position = ray.at(m.t);
        let (normal, _) = self.field.surface_given(position, normal, false, m.winner);
        (position, if normal == Vec3::ZERO { -ray.dir } else { normal })
    }

    /// The pixel sample of `ray` from its march `m` and surface `s`
    /// ([`Shader::surface_of`]), shaded when `shade`, with the primary
    /// hit's light visibilities and occlusion when they were traced
    /// elsewhere.
    pub(crate) fn sample(
        &mut self,
        ray: &Ray,
        m: &March,
        s: Option<&Surface>,
        shade: bool,
        traced: Option<Traced<'_>>,
    ) -> PixelSample {
        let Some(s) = s else {
            let color = if shade { background(&self.settings.background, ray.dir) } else { Vec3::ZERO };
            return PixelSample {
                color,
                depth: f32::INFINITY,
                normal: Vec3::ZERO,
                steps: m.steps,
                position: Vec3::INFINITY,
                albedo: Vec3::ZERO,
            };
        };
        let color =
            if shade { self.shade(ray, s, self.footprint, self.settings.max_bounces, traced) } else { Vec3::ZERO };
        PixelSample {
            color,
            depth: m.t,
            normal: s.normal,
            steps: m.steps,
            position: s.position,
            albedo: s.material.color,
        }
    }

    /// Traces and shades a primary ray, with its AOVs.
    pub fn primary(&mut self, ray: &Ray) -> PixelSample {
        self.trace(ray, true, false)
    }

    /// Traces a primary ray for its AOVs only (no lighting; colour zero).
    pub fn probe(&mut self, ray: &Ray) -> PixelSample {
        self.trace(ray, false, false)
    }

    /// Traces a primary ray for depth and normals only: no lighting and no
    /// material (colour and albedo zero), as `render_geometry` wants.
    pub fn geometry(&mut self, ray: &Ray) -> PixelSample {
        self.trace(ray, false, true)
    }

    fn trace(&mut self, ray: &Ray, shade: bool, geometry: bool) -> PixelSample {
        let params = self.params(self.footprint, 0.0);
        let m = march(&mut self.field, ray, &params);
        self.finish(ray, &m, shade, geometry)
    }

    /// Marches `ray` and, on a hit, gathers the surface point, normal and
    /// material.
    pub(crate) fn intersect(&mut self, ray: &Ray, footprint: Footprint) -> (crate::march::March, Option<Surface>) {
        let params = self.params(footprint, 0.0);
        let m = march(&mut self.field, ray, &params);
        if !m.is_hit() {
            return (m, None);
        }
        let position = ray.at(m.t);
        let (mut normal, material) = self.field.surface(position, self.settings.normal, true, m.winner);
        if normal == Vec3::ZERO {
            // A vanishing gradient (a medial point): face the viewer.
            normal = -ray.dir;
        }
        (m, Some(Surface { t: m.t, position, normal, material }))
    }

    /// The unshadowed Blinn-Phong term of `light` at surface `s` seen
    /// along `ray`, and the shadow ray that decides how much of it arrives;
    /// `None` when the light adds nothing there.
    pub(crate) fn light_at(&self, light: &PreparedLight, ray: &Ray, s: &Surface) -> Option<(Vec3, ShadowRay)> {
        let bias = shadow_bias(s.t);
        let origin = s.position + bias * s.normal;
        let (to_light, t_max, radiance) = match light.kind {
            LightKind::Point { position, falloff } => {
                let v = position - origin;
                let dist = v.length();
                if dist == 0.0 {
                    return None;
                }
                let r = if falloff { light.radiance / (dist * dist) } else { light.radiance };
                (v / dist, dist, r)
            }
            LightKind::Directional { to_light } => (to_light, f32::INFINITY, light.radiance),
        };
        let direct = blinn_phong(&s.material, s.normal, to_light, -ray.dir, radiance);
        if direct == Vec3::ZERO {
            return None;
        }
        let sray = ShadowRay {
            ray: Ray { origin, dir: to_light },
            t_max: t_max.min(self.settings.max_distance),
            max_steps: self.settings.shadow_steps.saturating_mul(self.field.step_scale()),
            threshold: 0.5 * bias,
        };
        Some((direct, sray))
    }

    /// The prepared lights, in order: [`Shader::shade`] lights a surface
    /// with those for which [`Shader::light_at`] gives a shadow ray.
    pub(crate) fn lights(&self) -> &'a [PreparedLight] {
        self.lights
    }

    /// The sample points of the ambient occlusion at surface `s`, in order
    /// (none without occlusion).
    pub(crate) fn occlusion_points(&self, s: &Surface, out: &mut Vec<Vec3>) {
        if let Some(ao) = &self.settings.ao {
            occlusion_points(ao, s.position, s.normal, out);
        }
    }

    /// The ambient occlusion at surface `s` from the field values at its
    /// [`Shader::occlusion_points`], taken in order from `values`.
    pub(crate) fn occlusion_from(&self, s: &Surface, values: &mut impl Iterator<Item = f32>) -> f32 {
        match &self.settings.ao {
            Some(ao) => occlusion(ao, s.position, s.normal, |_| values.next().expect("a value per point")),
            None => 1.0,
        }
    }

    /// The scene's settings.
    pub(crate) fn settings(&self) -> &'a Settings {
        self.settings
    }

    /// The field, for tracing shadow rays elsewhere.
    pub(crate) fn field(&mut self) -> &mut Field<'a> {
        &mut self.field
    }

    /// The mirror ray of `ray` at surface `s` and its footprint, where the
    /// parent's footprint is `footprint`.
    pub(crate) fn reflection(&self, ray: &Ray, s: &Surface, footprint: Footprint) -> (Ray, Footprint) {
        let n = s.normal;
        let dir = (ray.dir - 2.0 * ray.dir.dot(n) * n).normalize_or_zero();
        let fp = footprint.continued(s.t);
        // The bounced ray's ε starts as wide as the pixel footprint here:
        // start it clear of that, or it would hit its own surface.
        let eps = self.params(fp, 0.0).epsilon_at(0.0);
        (Ray { origin: s.position + shadow_bias(s.t).max(2.0 * eps) * n, dir }, fp)
    }

    /// Whether shading `s` as a primary hit ([`Shader::sample`]) traces a
    /// reflection: the mirror ray of `ray` there and its footprint, for
    /// [`Shader::reflected`] with `max_bounces - 1` bounces.
    pub(crate) fn primary_reflection(&self, ray: &Ray, s: &Surface) -> Option<(Ray, Footprint)> {
        (s.material.reflectivity > 0.0 && self.settings.max_bounces > 0)
            .then(|| self.reflection(ray, s, self.footprint))
    }

    /// The colour a mirror reflects: `hit`, the surface the mirror ray
    /// `bounced` ([`Shader::reflection`]) meets, shaded with `bounces` more
    /// bounces and its secondary rays `traced` when they were traced
    /// elsewhere; the background for a miss.
    pub(crate) fn reflected(
        &mut self,
        bounced: &Ray,
        footprint: Footprint,
        hit: Option<&Surface>,
        bounces: u32,
        traced: Option<Traced<'_>>,
    ) -> Vec3 {
        match hit {
            Some(h) => self.shade(bounced, h, footprint, bounces, traced),
            None => background(&self.settings.background, bounced.dir),
        }
    }

    /// The colour leaving surface `s` toward the origin of `ray`.
    ///
    /// `traced`, when given, holds the visibilities and occlusion at `s`
    /// traced elsewhere (and the colour its mirror reflects, if that was
    /// traced too); otherwise they are traced here.
    fn shade(
        &mut self,
        ray: &Ray,
        s: &Surface,
        footprint: Footprint,
        bounces: u32,
        traced: Option<Traced<'_>>,
    ) -> Vec3 {
        let settings = self.settings;
        let m = &s.material;
        let (p, n) = (s.position, s.normal);

        let ao = match (&settings.ao, traced) {
            (Some(_), Some(t)) => t.ao,
            (Some(ao), None) => ambient_occlusion(&mut self.field, p, n, ao),
            (None, _) => 1.0,
        };
        let mut color = settings.ambient * m.ambient * m.color * ao;

        match traced {
            Some(t) => {
                for (&v, &direct) in t.vis.iter().zip(t.direct) {
                    color += v * direct;
                }
            }
            None => {
                for light in self.lights {
                    if let Some((direct, sray)) = self.light_at(light, ray, s) {
                        color += visibility(&mut self.field, &sray, settings.shadows, light.k) * direct;
                    }
                }
            }
        }

        if m.reflectivity > 0.0 && bounces > 0 {
            let r = m.reflectivity.min(1.0);
            let reflected = match traced.and_then(|t| t.reflected) {
                Some(c) => c,
                None => {
                    let (bounced, fp) = self.reflection(ray, s, footprint);
                    let (_, hit) = self.intersect(&bounced, fp);
                    self.reflected(&bounced, fp, hit.as_ref(), bounces - 1, None)
                }
            };
            color = color * (1.0 - r) + reflected * r;
        }

        if let Some(fog) = &settings.fog {
            color = apply_fog(color, fog, s.t);
        }
        color.max(Vec3::ZERO)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_rng::Rng;
    use spheretrace_core::{plane, sphere};

    /// The march `soft_shadow` takes, over the plane's values alone.
    fn march_over_plane(plane: &Plane, sray: &ShadowRay, k: f32, improved: bool, t0: f32, t1: f32) -> f32 {
        let mut m = SoftShadow::new(t0);
        loop {
            let h = plane.distance(sray.ray.at(m.t));
            if let Some(v) = m.feed(h, 1.0, sray, k, improved, t1) {
                return v;
            }
        }
    }

    #[test]
    fn rays_the_plane_keeps_lit_march_to_exactly_one() {
        let mut rng = Rng(11);
        let (mut kept, mut dimmed) = (0, 0);
        for i in 0..20_000 {
            let n = rng.v(1.0).try_normalize().unwrap_or(Vec3::Y);
            let plane = Plane { normal: n, offset: rng.f(-3.0, 3.0) };
            // A surface point, then the shadow ray's origin off it by the bias.
            let on = rng.v(10.0);
            let on = on - n * plane.distance(on);
            let bias = rng.f(1e-3, 1e-2);
            let dir = rng.v(1.0).try_normalize().unwrap_or(n);
            // Rays climbing away from the plane, some of them nearly along it.
            let dir = if dir.dot(n) < 0.0 { dir - 2.0 * dir.dot(n) * n } else { dir };
            let sray = ShadowRay {
                ray: Ray { origin: on + bias * n, dir },
                t_max: rng.f(1.0, 60.0),
                max_steps: 128,
                threshold: 0.5 * bias,
            };
            let k = rng.f(1.0, 30.0);
            let improved = i % 2 == 0;
            let v = march_over_plane(&plane, &sray, k, improved, 0.0, sray.t_max);
            if plane_keeps_lit(&plane, 1.0, &sray, k, improved, 0.0) {
                assert_eq!(v, 1.0, "ray {i}: {sray:?}, k = {k}, improved = {improved}");
                kept += 1;
            } else if v < 1.0 {
                dimmed += 1;
            }
        }
        // Both sides were exercised: most rays are kept, and the march dims
        // others (which a looser test would wrongly keep).
        assert!(kept > 10_000 && dimmed > 500, "kept {kept}, dimmed {dimmed}");
    }

    #[test]
    fn a_shadow_ray_over_the_ground_alone_costs_no_evaluation() {
        let shape = plane(Vec3::Y, 0.0) | sphere(0.5).translate(0.0, 1.0, 0.0);
        let mut field = Field::new(&shape);
        let sray = |x: f32| ShadowRay {
            ray: Ray { origin: Vec3::new(x, 1e-3, 0.0), dir: Vec3::new(0.6, 0.8, 0.0) },
            t_max: f32::INFINITY,
            max_steps: 128,
            threshold: 5e-4,
        };
        // Far from the sphere: lit, without a step.
        let before = field.evaluations();
        assert_eq!(soft_shadow(&mut field, &sray(5.0), 16.0, true), 1.0);
        assert_eq!(field.evaluations(), before);
        // Under it: marched, and dark.
        assert_eq!(soft_shadow(&mut field, &sray(-0.6), 16.0, true), 0.0);
        assert!(field.evaluations() > before);
    }
}
