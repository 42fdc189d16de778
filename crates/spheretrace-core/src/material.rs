//! Surface materials carried through the shape tree.

use glam::Vec3;

/// Blinn-Phong shading parameters of a surface. Colours are linear RGB in
/// `0..=1`.
///
/// A material is attached to a subtree with [`Shape::material`](crate::Shape::material)
/// (or [`Shape::color`](crate::Shape::color)); the innermost tag wins. At a point, the
/// material is that of the surface that decides the distance: the nearest
/// child of a union, the farthest of an intersection, and for a difference
/// `a - b` the cut face takes `b`'s material when `b` has one, since that face
/// is `b`'s surface. Smooth blends mix the two materials with the blend weight.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Material {
    /// Albedo, linear RGB.
    pub color: Vec3,
    /// Ambient factor (multiplies the colour and the ambient light).
    pub ambient: f32,
    /// Diffuse (Lambert) factor.
    pub diffuse: f32,
    /// Specular (Blinn-Phong) factor.
    pub specular: f32,
    /// Blinn-Phong exponent.
    pub shininess: f32,
    /// Mirror reflectivity in `0..=1` (0: none).
    pub reflectivity: f32,
}

impl Material {
    /// A light grey, mostly diffuse material.
    pub const DEFAULT: Material = Material {
        color: Vec3::new(0.8, 0.8, 0.8),
        ambient: 1.0,
        diffuse: 1.0,
        specular: 0.3,
        shininess: 32.0,
        reflectivity: 0.0,
    };

    /// The default material with another colour.
    pub fn from_color(color: Vec3) -> Material {
        Material { color, ..Material::DEFAULT }
    }

    /// Linear interpolation: `t = 0` gives `self`, `t = 1` gives `other`.
    pub fn lerp(&self, other: &Material, t: f32) -> Material {
        if t <= 0.0 {
            return *self;
        }
        if t >= 1.0 {
            return *other;
        }
        let m = |a: f32, b: f32| a + (b - a) * t;
        Material {
            color: self.color.lerp(other.color, t),
            ambient: m(self.ambient, other.ambient),
            diffuse: m(self.diffuse, other.diffuse),
            specular: m(self.specular, other.specular),
            shininess: m(self.shininess, other.shininess),
            reflectivity: m(self.reflectivity, other.reflectivity),
        }
    }
}

impl Default for Material {
    fn default() -> Self {
        Material::DEFAULT
    }
}
