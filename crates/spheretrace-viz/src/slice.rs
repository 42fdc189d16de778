//! Sampling a shape's distance field on a plane, and its contours.
//!
//! [`Slice::sample`] evaluates the reference field `D(p)` (not divided by
//! the Lipschitz bound: the picture shows the field itself) at the centre
//! of every cell of a grid over a [`View`] of the plane. [`Slice::contour`]
//! extracts an iso-line `D = level` by marching squares over those samples
//! (linear interpolation along the cell edges, saddles resolved by the cell
//! centre's mean) and joins the segments into polylines.

use std::collections::HashMap;
use std::str::FromStr;

use glam::Vec2;
use rayon::prelude::*;
use spheretrace_core::Shape;

use crate::error::VizError;
use crate::plane::{parse_number, Plane};

/// A rectangle of the plane, in plane coordinates `(u, v)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct View {
    pub min: Vec2,
    pub max: Vec2,
}

impl View {
    pub fn new(a: Vec2, b: Vec2) -> View {
        View { min: a.min(b), max: a.max(b) }
    }

    pub fn size(&self) -> Vec2 {
        self.max - self.min
    }

    pub fn center(&self) -> Vec2 {
        0.5 * (self.min + self.max)
    }

    /// The view grown about its centre to the aspect ratio `width / height`
    /// (never shrunk), so that a circle stays a circle.
    pub fn with_aspect(&self, aspect: f32) -> View {
        let s = self.size();
        let s = if s.x / s.y < aspect { Vec2::new(s.y * aspect, s.y) } else { Vec2::new(s.x, s.x / aspect) };
        let c = self.center();
        View { min: c - 0.5 * s, max: c + 0.5 * s }
    }

    /// Grown by `fraction` of its larger side on every side.
    pub fn padded(&self, fraction: f32) -> View {
        let p = Vec2::splat(self.size().max_element() * fraction);
        View { min: self.min - p, max: self.max + p }
    }
}

impl FromStr for View {
    type Err = VizError;

    /// `U0,V0:U1,V1`, two opposite corners.
    fn from_str(spec: &str) -> Result<View, VizError> {
        let bad = |reason: String| VizError::BadView { spec: spec.to_string(), reason };
        let Some((a, b)) = spec.split_once(':') else {
            return Err(bad("no ':' between the corners".to_string()));
        };
        let corner = |s: &str| -> Result<Vec2, VizError> {
            let parts: Vec<&str> = s.split(',').collect();
            if parts.len() != 2 {
                return Err(bad(format!("corner '{}' has {} coordinates, expected 2", s.trim(), parts.len())));
            }
            Ok(Vec2::new(parse_number(parts[0]).map_err(bad)?, parse_number(parts[1]).map_err(bad)?))
        };
        let v = View::new(corner(a)?, corner(b)?);
        if v.size().min_element() <= 0.0 {
            return Err(bad("the view is empty".to_string()));
        }
        Ok(v)
    }
}

/// A polyline in plane coordinates; closed ones repeat their first point
/// at the end.
pub type Polyline = Vec<Vec2>;

/// The field sampled on a grid over a view of a plane.
#[derive(Clone, Debug)]
pub struct Slice {
    pub plane: Plane,
    pub view: View,
    pub width: usize,
    pub height: usize,
    /// `D` at the centre of cell `(i, j)` (column from the left, row from
    /// the top) at `values[j * width + i]`.
    pub values: Vec<f32>,
}

impl Slice {
    /// Samples `shape` on a `width × height` grid over `view` (rows in
    /// parallel; the values do not depend on the thread count).
    pub fn sample(shape: &Shape, plane: &Plane, view: &View, width: usize, height: usize) -> Slice {
        let mut values = vec![0.0; width * height];
        values.par_chunks_mut(width.max(1)).enumerate().for_each(|(j, row)| {
            for (i, v) in row.iter_mut().enumerate() {
                *v = shape.distance(plane.to_world(Slice::cell_center(view, width, height, i, j)));
            }
        });
        Slice { plane: *plane, view: *view, width, height, values }
    }

    fn cell_center(view: &View, width: usize, height: usize, i: usize, j: usize) -> Vec2 {
        let s = view.size();
        Vec2::new(
            view.min.x + (i as f32 + 0.5) / width as f32 * s.x,
            view.max.y - (j as f32 + 0.5) / height as f32 * s.y,
        )
    }

    /// The plane coordinates of the sample `(i, j)`.
    pub fn point(&self, i: usize, j: usize) -> Vec2 {
        Slice::cell_center(&self.view, self.width, self.height, i, j)
    }

    /// The smallest and largest finite value (`(0, 0)` if none).
    pub fn range(&self) -> (f32, f32) {
        let (lo, hi) = self
            .values
            .iter()
            .filter(|v| v.is_finite())
            .fold((f32::INFINITY, f32::NEG_INFINITY), |(lo, hi), &v| (lo.min(v), hi.max(v)));
        if lo > hi {
            (0.0, 0.0)
        } else {
            (lo, hi)
        }
    }

    /// The iso-line `D = level` as polylines in plane coordinates
    /// (marching squares, module docs).
    pub fn contour(&self, level: f32) -> Vec<Polyline> {
        let (w, h) = (self.width, self.height);
        if w < 2 || h < 2 {
            return Vec::new();
        }
        let value = |i: usize, j: usize| {
            let v = self.values[j * w + i];
            if v.is_nan() {
                f32::INFINITY
            } else {
                v
            }
        };
        // An edge is named by its lower-left sample and its direction.
        let mut points: HashMap<Edge, Vec2> = HashMap::new();
        let mut crossing = |e: Edge| -> Edge {
            points.entry(e).or_insert_with(|| {
                let (i0, j0) = (e.0, e.1);
                let (i1, j1) = if e.2 { (i0 + 1, j0) } else { (i0, j0 + 1) };
                let (a, b) = (value(i0, j0), value(i1, j1));
                let t = if a == b || !(a - b).is_finite() { 0.5 } else { ((level - a) / (b - a)).clamp(0.0, 1.0) };
                self.point(i0, j0).lerp(self.point(i1, j1), t)
            });
            e
        };
        let mut segments: Vec<(Edge, Edge)> = Vec::new();
        for j in 0..h - 1 {
            for i in 0..w - 1 {
                // Corners: 0 = (i, j), 1 = (i+1, j), 2 = (i+1, j+1), 3 = (i, j+1).
                let c = [value(i, j), value(i + 1, j), value(i + 1, j + 1), value(i, j + 1)];
                let inside = c.map(|v| v < level);
                let case = inside.iter().enumerate().fold(0, |acc, (k, &b)| acc | (usize::from(b) << k));
                if case == 0 || case == 15 {
                    continue;
                }
                // Edges: 0 = top (0-1), 1 = right (1-2), 2 = bottom (3-2), 3 = left (0-3).
                let edge = |k: usize| -> Edge {
                    match k {
                        0 => Edge(i, j, true),
                        1 => Edge(i + 1, j, false),
                        2 => Edge(i, j + 1, true),
                        _ => Edge(i, j, false),
                    }
                };
                let pairs: &[(usize, usize)] = match case {
                    1 | 14 => &[(3, 0)],
                    2 | 13 => &[(0, 1)],
                    3 | 12 => &[(3, 1)],
                    4 | 11 => &[(1, 2)],
                    6 | 9 => &[(0, 2)],
                    7 | 8 => &[(3, 2)],
                    5 | 10 => {
                        // Saddle: the centre decides which corners connect.
                        let centre_inside = (c.iter().sum::<f32>() * 0.25) < level;
                        if (case == 5) == centre_inside {
                            &[(3, 2), (0, 1)]
                        } else {
                            &[(3, 0), (1, 2)]
                        }
                    }
                    _ => unreachable!(),
                };
                for &(a, b) in pairs {
                    segments.push((crossing(edge(a)), crossing(edge(b))));
                }
            }
        }
        join(&segments, &points)
    }
}

/// An edge of the sample grid: from sample `(i, j)` to the right (`true`)
/// or downward (`false`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
struct Edge(usize, usize, bool);

/// Chains segments that share grid edges into polylines: open chains from
/// their ends first, then the closed loops.
fn join(segments: &[(Edge, Edge)], points: &HashMap<Edge, Vec2>) -> Vec<Polyline> {
    let mut at: HashMap<Edge, Vec<usize>> = HashMap::new();
    for (k, (a, b)) in segments.iter().enumerate() {
        at.entry(*a).or_default().push(k);
        at.entry(*b).or_default().push(k);
    }
    let mut used = vec![false; segments.len()];
    let mut lines = Vec::new();
    let walk = |start: Edge, used: &mut Vec<bool>| -> Option<Polyline> {
        let mut line = vec![points[&start]];
        let mut cur = start;
        while let Some(&k) = at[&cur].iter().find(|&&k| !used[k]) {
            used[k] = true;
            let (a, b) = segments[k];
            cur = if a == cur { b } else { a };
            line.push(points[&cur]);
        }
        (line.len() > 1).then_some(line)
    };
    // Deterministic order: segments in scan order.
    let mut ends: Vec<Edge> = segments.iter().flat_map(|(a, b)| [*a, *b]).filter(|e| at[e].len() == 1).collect();
    ends.dedup();
    for e in ends {
        if let Some(l) = walk(e, &mut used) {
            lines.push(l);
        }
    }
    for k in 0..segments.len() {
        if !used[k] {
            if let Some(l) = walk(segments[k].0, &mut used) {
                lines.push(l);
            }
        }
    }
    lines
}

#[cfg(test)]
mod tests {
    use super::*;
    use spheretrace_core::sphere;

    #[test]
    fn circle_contour() {
        let plane: Plane = "z=0".parse().unwrap();
        let view = View::new(Vec2::splat(-2.0), Vec2::splat(2.0));
        let s = Slice::sample(&sphere(1.0), &plane, &view, 81, 81);
        let lines = s.contour(0.0);
        assert_eq!(lines.len(), 1, "one closed loop");
        let l = &lines[0];
        assert!(l.len() > 40);
        assert!((l[0] - l[l.len() - 1]).length() < 1e-6, "closed");
        for p in l {
            assert!((p.length() - 1.0).abs() < 0.01, "{p}");
        }
        // Iso-distance 0.5 is a circle of radius 1.5.
        for p in &s.contour(0.5)[0] {
            assert!((p.length() - 1.5).abs() < 0.01);
        }
        let (lo, hi) = s.range();
        assert!(lo < -0.9 && hi > 1.7);
        // The top-left sample is at the top left of the view.
        let p = s.point(0, 0);
        assert!(p.x < -1.9 && p.y > 1.9);
    }

    #[test]
    fn open_contours_end_at_the_border() {
        let plane: Plane = "z=0".parse().unwrap();
        let view = View::new(Vec2::new(-2.0, -1.0), Vec2::new(2.0, 1.0));
        let ground = spheretrace_core::plane(glam::Vec3::Y, 0.0);
        let lines = Slice::sample(&ground, &plane, &view, 40, 20).contour(0.0);
        assert_eq!(lines.len(), 1);
        assert!(lines[0].iter().all(|p| p.y.abs() < 1e-5));
    }

    #[test]
    fn views() {
        let v: View = "-1,-2:3,2".parse().unwrap();
        assert_eq!(v.size(), Vec2::new(4.0, 4.0));
        let w = v.with_aspect(2.0);
        assert_eq!(w.size(), Vec2::new(8.0, 4.0));
        assert_eq!(w.center(), v.center());
        assert!("1,1:1,2".parse::<View>().unwrap_err().to_string().contains("empty"));
        assert!("1,1".parse::<View>().is_err());
        assert!("1,1,1:2,2".parse::<View>().unwrap_err().to_string().contains("expected 2"));
    }
}
