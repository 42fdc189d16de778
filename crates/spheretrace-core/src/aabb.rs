//! Axis-aligned bounding boxes, used as conservative bounds of shape nodes.

use glam::Vec3;

/// An axis-aligned box `[min, max]`. Components may be infinite for
/// unbounded shapes (planes, infinite cylinders, repetitions).
///
/// A box with any `min > max` component is empty.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Aabb {
    pub min: Vec3,
    pub max: Vec3,
}

impl Aabb {
    /// The box containing nothing.
    pub const EMPTY: Aabb = Aabb { min: Vec3::INFINITY, max: Vec3::NEG_INFINITY };
    /// The box containing everything.
    pub const INFINITE: Aabb = Aabb { min: Vec3::NEG_INFINITY, max: Vec3::INFINITY };

    pub fn new(min: Vec3, max: Vec3) -> Aabb {
        Aabb { min, max }
    }

    /// The box `[-half, half]`.
    pub fn symmetric(half: Vec3) -> Aabb {
        Aabb { min: -half, max: half }
    }

    pub fn is_empty(&self) -> bool {
        self.min.cmpgt(self.max).any()
    }

    /// True when every component is finite.
    pub fn is_finite(&self) -> bool {
        !self.is_empty() && self.min.is_finite() && self.max.is_finite()
    }

    pub fn union(&self, other: &Aabb) -> Aabb {
        Aabb { min: self.min.min(other.min), max: self.max.max(other.max) }
    }

    pub fn intersection(&self, other: &Aabb) -> Aabb {
        Aabb { min: self.min.max(other.min), max: self.max.min(other.max) }
    }

    /// Grow by `r` on every side.
    pub fn pad(&self, r: f32) -> Aabb {
        if self.is_empty() {
            return *self;
        }
        Aabb { min: self.min - Vec3::splat(r), max: self.max + Vec3::splat(r) }
    }

    pub fn center(&self) -> Vec3 {
        0.5 * (self.min + self.max)
    }

    pub fn size(&self) -> Vec3 {
        self.max - self.min
    }

    pub fn contains(&self, p: Vec3) -> bool {
        p.cmpge(self.min).all() && p.cmple(self.max).all()
    }

    /// The point of the box nearest to `p` (`p` itself when inside or when
    /// the box is empty).
    pub fn clamp(&self, p: Vec3) -> Vec3 {
        if self.is_empty() {
            return p;
        }
        p.max(self.min).min(self.max)
    }

    /// Euclidean distance from `p` to the box; 0 inside. Infinite for an
    /// empty box.
    pub fn distance(&self, p: Vec3) -> f32 {
        if self.is_empty() {
            return f32::INFINITY;
        }
        let d = (self.min - p).max(p - self.max).max(Vec3::ZERO);
        d.length()
    }

    /// The eight corners (meaningful for finite boxes only).
    pub fn corners(&self) -> [Vec3; 8] {
        let (a, b) = (self.min, self.max);
        [
            Vec3::new(a.x, a.y, a.z),
            Vec3::new(b.x, a.y, a.z),
            Vec3::new(a.x, b.y, a.z),
            Vec3::new(b.x, b.y, a.z),
            Vec3::new(a.x, a.y, b.z),
            Vec3::new(b.x, a.y, b.z),
            Vec3::new(a.x, b.y, b.z),
            Vec3::new(b.x, b.y, b.z),
        ]
    }

    /// The bounding box of this box mapped by `f`, which must be affine.
    /// Infinite extents stay infinite on every axis they can reach.
    pub fn transformed(&self, m: &glam::Affine3A) -> Aabb {
        if self.is_empty() {
            return *self;
        }
        // Arvo's method: per output axis, sum the min/max of each column term.
        let mut min = Vec3::from(m.translation);
        let mut max = min;
        let cols = [m.matrix3.x_axis, m.matrix3.y_axis, m.matrix3.z_axis];
        for (i, col) in cols.iter().enumerate() {
            let col = Vec3::from(*col);
            for j in 0..3 {
                let c = col[j];
                if c == 0.0 {
                    continue;
                }
                let e = c * self.min[i];
                let f = c * self.max[i];
                min[j] += e.min(f);
                max[j] += e.max(f);
            }
        }
        Aabb { min, max }
    }

    /// Ray–box slab test: the parameter interval `[t0, t1]` where
    /// `o + t·d` is inside, or `None` if the ray misses.
    pub fn ray_interval(&self, o: Vec3, d: Vec3) -> Option<(f32, f32)> {
        if self.is_empty() {
            return None;
        }
        // Arrays, not `Vec3` indexing (a match per access).
        let (inv, o, d) = (d.recip().to_array(), o.to_array(), d.to_array());
        let (min, max) = (self.min.to_array(), self.max.to_array());
        let mut t0 = f32::NEG_INFINITY;
        let mut t1 = f32::INFINITY;
        for i in 0..3 {
            if d[i] == 0.0 {
                if o[i] < min[i] || o[i] > max[i] {
                    return None;
                }
                continue;
            }
            let a = (min[i] - o[i]) * inv[i];
            let b = (max[i] - o[i]) * inv[i];
            t0 = t0.max(a.min(b));
            t1 = t1.min(a.max(b));
        }
        (t0 <= t1).then_some((t0, t1))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn distance_and_clamp() {
        let b = Aabb::symmetric(Vec3::ONE);
        assert_eq!(b.distance(Vec3::ZERO), 0.0);
        assert!((b.distance(Vec3::new(4.0, 5.0, 0.0)) - 5.0).abs() < 1e-6);
        assert_eq!(b.clamp(Vec3::new(3.0, 0.5, -2.0)), Vec3::new(1.0, 0.5, -1.0));
    }

    #[test]
    fn transformed_rotation_contains_corners() {
        let b = Aabb::new(Vec3::new(0.0, 0.0, 0.0), Vec3::new(2.0, 1.0, 1.0));
        let m = glam::Affine3A::from_rotation_z(0.7) * glam::Affine3A::from_translation(Vec3::X);
        let t = b.transformed(&m);
        for c in b.corners() {
            let q = m.transform_point3(c);
            assert!(t.pad(1e-5).contains(q));
        }
    }

    #[test]
    fn ray_interval_hits_and_misses() {
        let b = Aabb::symmetric(Vec3::ONE);
        let (t0, t1) = b.ray_interval(Vec3::new(0.0, 0.0, -5.0), Vec3::Z).unwrap();
        assert!((t0 - 4.0).abs() < 1e-6 && (t1 - 6.0).abs() < 1e-6);
        assert!(b.ray_interval(Vec3::new(0.0, 3.0, -5.0), Vec3::Z).is_none());
    }
}
