//! The plane of a diagram and its 2D coordinates.
//!
//! A [`Plane`] has an origin and two orthonormal axes `u` (to the right in
//! the picture) and `v` (up), with `u × v = normal`: the picture shows the
//! plane as seen from the side its normal points to. The axis-aligned
//! planes are:
//!
//! | spec  | u    | v    | seen from |
//! |-------|------|------|-----------|
//! | `z=c` | +x   | +y   | +z (front, as the default camera) |
//! | `y=c` | +x   | −z   | +y (top view, +z toward the bottom) |
//! | `x=c` | −z   | +y   | +x (side view) |
//!
//! A plane through three points `p1;p2;p3` has its origin at `p1`, `u`
//! along `p2 − p1`, and `v` toward `p3` (its normal is `u × (p3 − p1)`).

use std::fmt;
use std::str::FromStr;

use glam::{Vec2, Vec3};

use crate::error::VizError;

/// A plane with 2D coordinates `(u, v)`: `world = origin + u·U + v·V`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Plane {
    pub origin: Vec3,
    /// The unit axis to the right in the picture.
    pub u: Vec3,
    /// The unit axis up in the picture.
    pub v: Vec3,
    /// `u × v`, unit.
    pub normal: Vec3,
    /// The specification it was parsed from, for messages and labels.
    spec: PlaneSpec,
}

#[derive(Clone, Copy, Debug, PartialEq)]
enum PlaneSpec {
    Axis(char, f32),
    Points([Vec3; 3]),
}

/// The smallest sine of the angle at `p1` between `p2 − p1` and `p3 − p1`
/// for three points to span a plane.
const COLLINEAR_TOLERANCE: f32 = 1e-6;

impl Plane {
    /// The plane `axis = c` for `axis` in `x`, `y`, `z` (see the module
    /// table for its axes).
    pub fn axis(axis: char, c: f32) -> Option<Plane> {
        let (u, v) = match axis {
            'x' => (Vec3::NEG_Z, Vec3::Y),
            'y' => (Vec3::X, Vec3::NEG_Z),
            'z' => (Vec3::X, Vec3::Y),
            _ => return None,
        };
        let normal = u.cross(v);
        Some(Plane { origin: normal * c, u, v, normal, spec: PlaneSpec::Axis(axis, c) })
    }

    /// The plane through three points (module docs); `None` if they are
    /// (nearly) collinear or not finite.
    pub fn through_points(p1: Vec3, p2: Vec3, p3: Vec3) -> Option<Plane> {
        // Unit sides, each scaled by its largest component first so that no
        // square overflows: far points (1e20) are judged like near ones.
        let unit = |d: Vec3| {
            let s = d.abs().max_element();
            (d.is_finite() && s > 0.0).then(|| (d / s).normalize())
        };
        let (u, b) = (unit(p2 - p1)?, unit(p3 - p1)?);
        let n = u.cross(b);
        if n.length() <= COLLINEAR_TOLERANCE {
            return None;
        }
        let normal = n.normalize();
        let v = normal.cross(u);
        Some(Plane { origin: p1, u, v, normal, spec: PlaneSpec::Points([p1, p2, p3]) })
    }

    /// The world point at plane coordinates `uv`.
    pub fn to_world(&self, uv: Vec2) -> Vec3 {
        self.origin + uv.x * self.u + uv.y * self.v
    }

    /// The plane coordinates of the projection of `p` onto the plane.
    pub fn to_plane(&self, p: Vec3) -> Vec2 {
        let d = p - self.origin;
        Vec2::new(d.dot(self.u), d.dot(self.v))
    }

    /// The signed distance of `p` from the plane (positive on the normal's
    /// side).
    pub fn offset(&self, p: Vec3) -> f32 {
        (p - self.origin).dot(self.normal)
    }

    /// The names of the picture's axes, e.g. `("x", "y")` for `z=c`, or
    /// `("u", "v")` for a plane through three points.
    pub fn axis_names(&self) -> (&'static str, &'static str) {
        match self.spec {
            PlaneSpec::Axis('x', _) => ("-z", "y"),
            PlaneSpec::Axis('y', _) => ("x", "-z"),
            PlaneSpec::Axis(_, _) => ("x", "y"),
            PlaneSpec::Points(_) => ("u", "v"),
        }
    }
}

impl fmt::Display for Plane {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.spec {
            PlaneSpec::Axis(a, c) => write!(f, "{a}={c}"),
            PlaneSpec::Points([a, b, c]) => {
                let p = |p: Vec3| format!("{},{},{}", p.x, p.y, p.z);
                write!(f, "{};{};{}", p(a), p(b), p(c))
            }
        }
    }
}

impl FromStr for Plane {
    type Err = VizError;

    /// Parses `x=C`, `y=C`, `z=C` or `X,Y,Z;X,Y,Z;X,Y,Z` (spaces allowed).
    fn from_str(spec: &str) -> Result<Plane, VizError> {
        let bad = |reason: String| VizError::BadPlane { spec: spec.to_string(), reason };
        let s = spec.trim();
        if let Some((axis, value)) = s.split_once('=') {
            let axis = axis.trim().to_ascii_lowercase();
            let a = match axis.as_str() {
                "x" => 'x',
                "y" => 'y',
                "z" => 'z',
                _ => return Err(bad(format!("unknown axis '{axis}', expected x, y or z"))),
            };
            let c = parse_number(value).map_err(bad)?;
            return Ok(Plane::axis(a, c).expect("x, y or z"));
        }
        let parts: Vec<&str> = s.split(';').collect();
        if parts.len() != 3 {
            return Err(bad(if parts.len() == 1 {
                "neither AXIS=C nor three points".to_string()
            } else {
                format!("{} points given, a plane needs three", parts.len())
            }));
        }
        let mut p = [Vec3::ZERO; 3];
        for (i, part) in parts.iter().enumerate() {
            p[i] = parse_vec3(part).map_err(|e| bad(format!("point {}: {e}", i + 1)))?;
        }
        if !((p[1] - p[0]).is_finite() && (p[2] - p[0]).is_finite()) {
            return Err(bad("the points are too far apart: their differences overflow f32".to_string()));
        }
        Plane::through_points(p[0], p[1], p[2])
            .ok_or_else(|| bad("the three points are collinear (or coincide), so they span no plane".to_string()))
    }
}

/// A finite number.
pub(crate) fn parse_number(s: &str) -> Result<f32, String> {
    let t = s.trim();
    if t.is_empty() {
        return Err("missing number".to_string());
    }
    match t.parse::<f32>() {
        Ok(x) if x.is_finite() => Ok(x),
        Ok(_) => Err(format!("'{t}' is not finite")),
        Err(_) => Err(format!("'{t}' is not a number")),
    }
}

/// `X,Y,Z`, three finite numbers.
pub(crate) fn parse_vec3(s: &str) -> Result<Vec3, String> {
    let parts: Vec<&str> = s.split(',').collect();
    if parts.len() != 3 {
        return Err(format!("'{}' has {} coordinates, expected 3 (X,Y,Z)", s.trim(), parts.len()));
    }
    let mut v = [0.0; 3];
    for (i, p) in parts.iter().enumerate() {
        v[i] = parse_number(p)?;
    }
    Ok(Vec3::from_array(v))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn err(spec: &str) -> String {
        spec.parse::<Plane>().unwrap_err().to_string()
    }

    #[test]
    fn axis_planes() {
        let p: Plane = "z=0".parse().unwrap();
        assert_eq!((p.u, p.v, p.normal), (Vec3::X, Vec3::Y, Vec3::Z));
        let p: Plane = " Y = 0.5 ".parse().unwrap();
        assert_eq!(p.origin, Vec3::new(0.0, 0.5, 0.0));
        assert_eq!(p.normal, Vec3::Y);
        assert_eq!(p.to_string(), "y=0.5");
        let p: Plane = "x=-2".parse().unwrap();
        assert_eq!(p.normal, Vec3::X);
        assert_eq!(p.origin, Vec3::new(-2.0, 0.0, 0.0));
        for p in ["x=1", "y=1", "z=1"] {
            let p: Plane = p.parse().unwrap();
            assert!((p.u.cross(p.v) - p.normal).length() < 1e-6);
            let w = p.to_world(Vec2::new(0.3, -0.7));
            assert!((p.to_plane(w) - Vec2::new(0.3, -0.7)).length() < 1e-6);
            assert!(p.offset(w).abs() < 1e-6);
        }
    }

    #[test]
    fn three_point_planes() {
        let p: Plane = "0,0,0; 1,0,0; 0,1,0".parse().unwrap();
        assert!((p.normal - Vec3::Z).length() < 1e-6);
        assert!((p.v - Vec3::Y).length() < 1e-6);
        let p: Plane = "1,1,1;2,1,1;1,1,0".parse().unwrap();
        assert!((p.normal - Vec3::Y).length() < 1e-6, "{:?}", p.normal);
        assert_eq!(p.to_plane(Vec3::new(2.0, 1.0, 1.0)), Vec2::new(1.0, 0.0));
    }

    #[test]
    fn bad_planes() {
        assert!(err("w=1").contains("unknown axis 'w'"));
        assert!(err("z=").contains("missing number"));
        assert!(err("z=abc").contains("'abc' is not a number"));
        assert!(err("z=inf").contains("not finite"));
        assert!(err("zero").contains("neither AXIS=C nor three points"));
        assert!(err("0,0,0;1,0,0").contains("2 points given"));
        assert!(err("0,0,0;1,0;0,1,0").contains("point 2"));
        // Far points that are not collinear span a plane.
        assert!(Plane::from_str("1e20,0,0;0,1e20,0;0,0,1e20").is_ok());
        assert!(Plane::from_str("1e30,1e30,0;1e30,2e30,0;2e30,1e30,1").is_ok());
        assert!(err("-3e38,0,0;3e38,0,0;0,1,0").contains("too far apart"));
        let e = err("0,0,0;1,1,1;2,2,2");
        assert!(e.contains("collinear"), "{e}");
        assert!(e.starts_with("invalid plane '0,0,0;1,1,1;2,2,2'"), "{e}");
        assert!(e.contains("expected x=C"), "{e}");
        assert!(!e.contains('\n'));
    }
}
