//! Primary rays (§2.1 of the paper): a look-at camera turned into a ray
//! generator for an image of a given size.
//!
//! Conventions (the same as [`Camera`]'s): right-handed world, +y up;
//! `forward = normalize(target - eye)`, `right = normalize(cross(forward,
//! up))`, `true_up = cross(right, forward)`. Pixel coordinates are
//! continuous: `(0, 0)` is the top-left corner of the image, `(width,
//! height)` the bottom-right one, and pixel `(i, j)` (column from the left,
//! row from the top) covers `[i, i+1] × [j, j+1]` with its centre at
//! `(i + 0.5, j + 0.5)`. Columns grow along `right`, rows along `-true_up`.
//!
//! Unlike the paper's fragment, which maps the image plane to `[-1, 1]²`
//! whatever the aspect ratio, the horizontal extent here is the vertical
//! one times `width / height`, so pixels are square.

use glam::Vec3;

use crate::scene::{Camera, Projection};

/// A ray `o + t·d` with a unit-length direction, so `t` is a Euclidean
/// distance.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Ray {
    pub origin: Vec3,
    pub dir: Vec3,
}

impl Ray {
    /// The point at parameter `t`: `origin + t·dir` (equation (14)).
    #[inline]
    pub fn at(&self, t: f32) -> Vec3 {
        self.origin + t * self.dir
    }
}

/// The unit direction from `from` to `to`, or `None` when they coincide or
/// their difference is not finite. The difference is scaled by its largest
/// component before normalising, so far points (an eye at 1e30) do not
/// overflow the squared length.
pub fn direction(from: Vec3, to: Vec3) -> Option<Vec3> {
    let d = to - from;
    let s = d.abs().max_element();
    (d.is_finite() && s > 0.0).then(|| (d / s).normalize())
}

/// Why a [`Camera`] cannot produce rays.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum CameraError {
    #[error("camera eye and target coincide (or are not finite): no view direction")]
    NoDirection,
    #[error("camera up vector is zero or parallel to the view direction")]
    BadUp,
    #[error("perspective field of view must be in (0, 180) degrees, got {0}")]
    BadFov(f32),
    #[error("orthographic view height must be positive, got {0}")]
    BadHeight(f32),
    #[error("image size must be positive, got {0}x{1}")]
    BadSize(u32, u32),
}

/// A camera set up for one image size: the orthonormal frame and the
/// image-plane scale. Cheap to copy; build it once per render.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RayGenerator {
    eye: Vec3,
    forward: Vec3,
    right: Vec3,
    up: Vec3,
    /// Image-plane half height: `tan(fov/2)` at unit distance for a
    /// perspective camera, half the view height for an orthographic one.
    half_height: f32,
    aspect: f32,
    width: f32,
    height: f32,
    orthographic: bool,
}

impl RayGenerator {
    /// Sets up `camera` for a `width × height` image.
    pub fn new(camera: &Camera, width: u32, height: u32) -> Result<RayGenerator, CameraError> {
        if width == 0 || height == 0 {
            return Err(CameraError::BadSize(width, height));
        }
        let forward = direction(camera.eye, camera.target).ok_or(CameraError::NoDirection)?;
        if !camera.eye.is_finite() {
            return Err(CameraError::NoDirection);
        }
        let right = forward.cross(camera.up).try_normalize().ok_or(CameraError::BadUp)?;
        // A nearly parallel up vector would give a right vector dominated by
        // rounding error: refuse it rather than render a spinning frame.
        if forward.cross(camera.up).length() < 1e-6 * camera.up.length() {
            return Err(CameraError::BadUp);
        }
        let up = right.cross(forward);
        let (half_height, orthographic) = match camera.projection {
            Projection::Perspective { fov_degrees } => {
                if !(fov_degrees > 0.0 && fov_degrees < 180.0) {
                    return Err(CameraError::BadFov(fov_degrees));
                }
                ((0.5 * fov_degrees).to_radians().tan(), false)
            }
            Projection::Orthographic { height } => {
                if !(height > 0.0 && height.is_finite()) {
                    return Err(CameraError::BadHeight(height));
                }
                (0.5 * height, true)
            }
        };
        Ok(RayGenerator {
            eye: camera.eye,
            forward,
            right,
            up,
            half_height,
            aspect: width as f32 / height as f32,
            width: width as f32,
            height: height as f32,
            orthographic,
        })
    }

    /// The unit view direction.
    pub fn forward(&self) -> Vec3 {
        self.forward
    }

    /// The unit right vector (image columns grow along it).
    pub fn right(&self) -> Vec3 {
        self.right
    }

    /// The true up vector, orthogonal to `forward` and `right` (image rows
    /// grow along its opposite).
    pub fn up(&self) -> Vec3 {
        self.up
    }

    /// The ray through the continuous pixel coordinate `(x, y)`, measured
    /// in pixels from the top-left corner of the image; pixel `(i, j)` has
    /// its centre at `(i + 0.5, j + 0.5)`. The direction has unit length.
    ///
    /// Perspective: from the eye through the image plane at unit distance,
    /// `forward + u·right + v·up` with `u = (2x/w - 1)·aspect·tan(fov/2)`
    /// and `v = (1 - 2y/h)·tan(fov/2)`. Orthographic: parallel to `forward`
    /// from `eye + u·right + v·up` with `tan(fov/2)` replaced by half the
    /// view height.
    #[inline]
    pub fn ray(&self, x: f32, y: f32) -> Ray {
        let u = (2.0 * x / self.width - 1.0) * self.aspect * self.half_height;
        let v = (1.0 - 2.0 * y / self.height) * self.half_height;
        if self.orthographic {
            Ray { origin: self.eye + u * self.right + v * self.up, dir: self.forward }
        } else {
            Ray { origin: self.eye, dir: (self.forward + u * self.right + v * self.up).normalize() }
        }
    }

    /// The rays through `(i + fx, y)` for the columns `i` of `xs`,
    /// appended to `out`: [`RayGenerator::ray`] of each, bit for bit (the
    /// same operations in the same order), eight at a time.
    #[allow(clippy::needless_range_loop)] // lane loops, as elsewhere
    pub fn rays_row(&self, xs: std::ops::Range<u32>, fx: f32, y: f32, out: &mut Vec<Ray>) {
        let v = (1.0 - 2.0 * y / self.height) * self.half_height;
        let vu = v * self.up;
        let mut i = xs.start;
        while i < xs.end {
            let n = (xs.end - i).min(8) as usize;
            let (mut p, mut d) = ([[0.0f32; 8]; 3], [[0.0f32; 8]; 3]);
            let mut u = [0.0f32; 8];
            for (l, u) in u.iter_mut().enumerate() {
                let x = (i + l as u32) as f32 + fx;
                *u = (2.0 * x / self.width - 1.0) * self.aspect * self.half_height;
            }
            if self.orthographic {
                for a in 0..3 {
                    for l in 0..8 {
                        p[a][l] = (self.eye[a] + u[l] * self.right[a]) + vu[a];
                    }
                }
                out.extend((0..n).map(|l| Ray { origin: Vec3::new(p[0][l], p[1][l], p[2][l]), dir: self.forward }));
            } else {
                for a in 0..3 {
                    for l in 0..8 {
                        d[a][l] = (self.forward[a] + u[l] * self.right[a]) + vu[a];
                    }
                }
                let mut r = [0.0f32; 8];
                for l in 0..8 {
                    r[l] = 1.0 / ((d[0][l] * d[0][l]) + (d[1][l] * d[1][l]) + (d[2][l] * d[2][l])).sqrt();
                }
                for a in 0..3 {
                    for l in 0..8 {
                        d[a][l] *= r[l];
                    }
                }
                out.extend((0..n).map(|l| Ray { origin: self.eye, dir: Vec3::new(d[0][l], d[1][l], d[2][l]) }));
            }
            i += n as u32;
        }
    }

    /// Whether rays are parallel (an orthographic camera).
    pub fn is_orthographic(&self) -> bool {
        self.orthographic
    }

    /// The ray through the centre of pixel `(i, j)`.
    #[inline]
    pub fn pixel_ray(&self, i: u32, j: u32) -> Ray {
        self.ray(i as f32 + 0.5, j as f32 + 0.5)
    }

    /// The angle in radians subtended by one pixel at the image centre:
    /// `2·tan(fov/2) / height` for a perspective camera, 0 for an
    /// orthographic one (whose footprint does not grow with distance).
    pub fn pixel_angle(&self) -> f32 {
        if self.orthographic {
            0.0
        } else {
            2.0 * self.half_height / self.height
        }
    }

    /// The width of one pixel's footprint at distance `t` along a ray,
    /// `base + t·pixel_angle` where `base` is the pixel size at the eye (0
    /// for perspective, `view height / image height` for orthographic).
    #[inline]
    pub fn footprint(&self, t: f32) -> f32 {
        self.footprint_model().at(t)
    }

    /// The [`Footprint`] of this camera's pixels.
    pub fn footprint_model(&self) -> Footprint {
        if self.orthographic {
            Footprint { base: 2.0 * self.half_height / self.height, slope: 0.0 }
        } else {
            Footprint { base: 0.0, slope: self.pixel_angle() }
        }
    }
}

/// The width of a pixel's footprint as an affine function of the distance
/// along the ray: `base + slope·t`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Footprint {
    pub base: f32,
    pub slope: f32,
}

impl Footprint {
    /// No footprint: for rays that do not belong to a pixel.
    pub const ZERO: Footprint = Footprint { base: 0.0, slope: 0.0 };

    #[inline]
    pub fn at(&self, t: f32) -> f32 {
        self.base + self.slope * t
    }

    /// The footprint of a secondary ray that leaves a surface at distance
    /// `t` along its parent: it starts as wide as the parent's footprint
    /// there and widens at the same angle (a mirror keeps the cone).
    pub fn continued(&self, t: f32) -> Footprint {
        Footprint { base: self.at(t), slope: self.slope }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `rays_row` gives `ray`'s rays bit for bit, for both projections.
    #[test]
    fn rays_row_is_ray() {
        let cams = [
            Camera { eye: Vec3::new(0.3, 1.7, 5.0), target: Vec3::new(-0.2, 0.4, 0.1), ..Camera::default() },
            Camera {
                eye: Vec3::new(-2.0, 0.5, -3.0),
                target: Vec3::ZERO,
                up: Vec3::new(0.1, 1.0, 0.2),
                projection: Projection::Orthographic { height: 3.3 },
            },
        ];
        for cam in &cams {
            let g = RayGenerator::new(cam, 101, 37).unwrap();
            for (y, fx) in [(0.5, 0.5), (17.25, 0.125), (36.5, 0.875)] {
                let mut got = Vec::new();
                g.rays_row(3..100, fx, y, &mut got);
                assert_eq!(got.len(), 97);
                for (k, r) in got.iter().enumerate() {
                    let want = g.ray((3 + k) as f32 + fx, y);
                    let bits = |r: &Ray| (r.origin.to_array().map(f32::to_bits), r.dir.to_array().map(f32::to_bits));
                    assert_eq!(bits(r), bits(&want), "{cam:?} column {} row {y}", 3 + k);
                }
            }
        }
    }

    fn cam(projection: Projection) -> Camera {
        Camera { eye: Vec3::new(0.0, 0.0, 5.0), target: Vec3::ZERO, up: Vec3::Y, projection }
    }

    #[test]
    fn centre_ray_looks_forward_and_corners_are_oriented() {
        let g = RayGenerator::new(&cam(Projection::Perspective { fov_degrees: 90.0 }), 200, 100).unwrap();
        let c = g.ray(100.0, 50.0);
        assert!((c.dir - Vec3::NEG_Z).length() < 1e-6);
        // Top-left corner: left (-x) and up (+y); tan(45°) = 1, aspect 2.
        let tl = g.ray(0.0, 0.0).dir;
        let expect = Vec3::new(-2.0, 1.0, -1.0).normalize();
        assert!((tl - expect).length() < 1e-6, "{tl}");
        assert!((g.ray(17.3, 88.1).dir.length() - 1.0).abs() < 1e-6);
    }

    #[test]
    fn orthographic_rays_are_parallel() {
        let g = RayGenerator::new(&cam(Projection::Orthographic { height: 4.0 }), 100, 100).unwrap();
        let r = g.ray(0.0, 0.0);
        assert_eq!(r.dir, Vec3::NEG_Z);
        assert!((r.origin - Vec3::new(-2.0, 2.0, 5.0)).length() < 1e-6);
        assert!((g.footprint(123.0) - 0.04).abs() < 1e-7);
    }

    #[test]
    fn degenerate_cameras_are_errors() {
        let mut c = cam(Projection::Perspective { fov_degrees: 45.0 });
        c.up = Vec3::Z;
        assert_eq!(RayGenerator::new(&c, 10, 10), Err(CameraError::BadUp));
        c.up = Vec3::Y;
        c.target = c.eye;
        assert_eq!(RayGenerator::new(&c, 10, 10), Err(CameraError::NoDirection));
        let c = cam(Projection::Perspective { fov_degrees: 180.0 });
        assert!(RayGenerator::new(&c, 10, 10).is_err());
    }
}
