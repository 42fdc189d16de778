//! `spheretrace check`: what a scene's tree is like, and where it stops
//! being an exact distance.
//!
//! The walk visits each distinct node once (shared subtrees are not
//! walked again) and reports warnings with the path of node names from
//! the root. Identical warnings are merged with a count.

use std::collections::HashSet;
use std::fmt::{self, Write as _};

use glam::Vec3;
use spheretrace_core::{Aabb, Exactness, Node, Shape};
use spheretrace_render::{Light, Projection, Scene};

use crate::value::{node_name, tree_depth};

/// One finding of [`check`].
#[derive(Clone, Debug, PartialEq)]
pub struct Warning {
    /// Node names from the root to the node concerned (`union > twist`);
    /// empty for scene-wide warnings.
    pub path: String,
    pub message: String,
    /// How many nodes gave this same message (the path is the first one's).
    pub count: usize,
}

/// What [`check`] found.
#[derive(Clone, Debug)]
pub struct CheckReport {
    /// [`Shape::node_count`]: nodes evaluated per query.
    pub nodes: usize,
    /// Distinct nodes (shared subtrees counted once).
    pub distinct_nodes: usize,
    pub depth: u32,
    pub bounds: Aabb,
    pub lipschitz: f32,
    pub exactness: Exactness,
    pub lights: usize,
    pub camera: String,
    pub warnings: Vec<Warning>,
}

/// The distance from `p` to the box `b`, as `Aabb::distance` but scaled by
/// the largest component first, so that a box 1e30 away is 1e30 away, not
/// an overflowed infinity.
fn far_distance(b: &spheretrace_core::Aabb, p: glam::Vec3) -> f32 {
    let d = (b.min - p).max(p - b.max).max(glam::Vec3::ZERO);
    let s = d.max_element();
    if s > 0.0 && s.is_finite() {
        s * (d / s).length()
    } else {
        s
    }
}

/// Walks the scene's tree and reports its size, bounds, Lipschitz bound
/// and exactness, with warnings about what makes stepping slower or the
/// field less than a distance bound.
pub fn check(scene: &Scene) -> CheckReport {
    let shape = &scene.shape;
    let mut warnings: Vec<Warning> = Vec::new();
    let mut add = |path: &str, message: String| {
        if let Some(w) = warnings.iter_mut().find(|w| w.message == message) {
            w.count += 1;
        } else {
            warnings.push(Warning { path: path.to_string(), message, count: 1 });
        }
    };

    let mut seen: HashSet<usize> = HashSet::new();
    let mut repeats = false;
    let mut stack: Vec<(&Shape, String)> = vec![(shape, node_name(shape.node()).to_string())];
    while let Some((s, path)) = stack.pop() {
        if !seen.insert(std::ptr::from_ref(s.node()) as usize) {
            continue;
        }
        repeats |= matches!(s.node(), Node::Repeat { .. });
        node_warnings(s, &path, &mut add);
        let kids = s.children();
        for c in kids.into_iter().rev() {
            stack.push((c, format!("{path} > {}", node_name(c.node()))));
        }
    }

    let bounds = shape.bounds();
    if bounds.is_empty() {
        add("", "the scene is empty: nothing will be visible".to_string());
    } else if !bounds.is_finite() && repeats {
        // A plane or another unbounded primitive costs nothing: rays that
        // leave it take growing steps. Infinite copies are met along the
        // whole ray, so a ray that misses them all is slow.
        add(
            "",
            format!(
                "the scene is unbounded by an infinite repetition: a ray that misses every copy steps past them up to max_distance = {}; repeat_limited or an intersection with a box bounds it",
                num(scene.settings.max_distance)
            ),
        );
    }
    let eye = scene.camera.eye;
    let d_eye = shape.distance(eye);
    if d_eye < 0.0 {
        add("", format!("the camera is inside the solid (the field is {} at the eye)", num(d_eye)));
    } else if bounds.is_finite() && bounds.distance(eye) > scene.settings.max_distance {
        add(
            "",
            format!(
                "the scene is {} away from the camera, beyond max_distance = {}",
                num(far_distance(&bounds, eye)),
                num(scene.settings.max_distance)
            ),
        );
    }
    for (i, l) in scene.lights.iter().enumerate() {
        if let Light::Point { position, .. } = l {
            if shape.distance(*position) < 0.0 {
                add("", format!("light {} is inside the solid, so it lights nothing", i + 1));
            }
        }
    }
    let l = shape.lipschitz();
    if l > 4.0 {
        add(
            "",
            format!(
                "L = {} makes every ray take about {}× as many steps; raise max_steps if surfaces look eaten",
                num(l),
                num(l)
            ),
        );
    }

    let camera = match scene.camera.projection {
        Projection::Perspective { fov_degrees } => {
            format!("eye {} → target {}, perspective {}°", v3(eye), v3(scene.camera.target), num(fov_degrees))
        }
        Projection::Orthographic { height } => {
            format!("eye {} → target {}, orthographic, height {}", v3(eye), v3(scene.camera.target), num(height))
        }
    };
    CheckReport {
        nodes: shape.node_count(),
        distinct_nodes: seen.len(),
        depth: tree_depth(shape),
        bounds,
        lipschitz: l,
        exactness: shape.exactness(),
        lights: scene.lights.len(),
        camera,
        warnings,
    }
}

/// The start of [`check`]'s warning about a primitive of size 0, after
/// the primitive's name.
const NO_VOLUME: &str = " with a size of 0 has no volume";

/// [`check`] of a scene loaded from a script, with the loader's warnings
/// (`load_warnings`, `FILE:LINE: warning: text` as [`crate::Loaded`] has
/// them) listed after the report's own as `FILE:LINE: text`. The loader
/// warns about every primitive of size 0 at its line (or about the integer
/// division that made the size 0), so the tree's own warning about it is
/// left out: each is listed once, with its location.
pub fn check_loaded(scene: &Scene, load_warnings: &[String]) -> CheckReport {
    let mut report = check(scene);
    report.warnings.retain(|w| !w.message.contains(NO_VOLUME));
    report.warnings.extend(load_warnings.iter().map(|w| Warning {
        path: String::new(),
        message: w.replacen(": warning: ", ": ", 1),
        count: 1,
    }));
    report
}

const AXES: [&str; 3] = ["x", "y", "z"];

fn node_warnings(s: &Shape, path: &str, add: &mut impl FnMut(&str, String)) {
    match s.node() {
        Node::Transform { inverse, factor, .. } if !spheretrace_core::transform::is_rigid_or_uniform(inverse) => {
            add(
                path,
                format!(
                    "non-uniform scale makes this a bound, not an exact distance (distances are multiplied by σmin = {})",
                    num(*factor)
                ),
            );
        }
        Node::Displace { shape, amplitude, frequency, pattern } => {
            let extra = amplitude.abs() * frequency.abs() * pattern.gradient_bound();
            add(
                path,
                format!(
                    "displacement amplitude breaks the distance bound: stepping is slowed by L = {} (the child's L = {}, plus |amplitude·frequency|·G = {})",
                    num(s.lipschitz()),
                    num(shape.lipschitz()),
                    num(extra)
                ),
            );
        }
        // A twist or bend by 0 is the identity.
        Node::Twist { k, .. } | Node::Bend { k, .. } if *k == 0.0 => {}
        Node::Twist { k, stretch, .. } | Node::Bend { k, stretch, .. } => {
            let (what, axis) = if matches!(s.node(), Node::Twist { .. }) { ("twist", "y") } else { ("bend", "z") };
            add(
                path,
                format!(
                    "{what} by {} rad per unit is not a distance bound: its Lipschitz factor {} (radius {} about {axis}) slows stepping",
                    num(*k),
                    num(stretch.factor),
                    num(stretch.radius)
                ),
            );
            if !stretch.bounded {
                add(
                    path,
                    format!(
                        "{what} of a child that is unbounded across the {axis} axis: the stretch assumes radius {}, so beyond it the field may overshoot (holes or noise)",
                        num(stretch.radius)
                    ),
                );
            }
        }
        Node::Repeat { shape, period } | Node::RepeatLimited { shape, period, .. } => {
            let c = shape.bounds();
            for i in 0..3 {
                if period[i] <= 0.0 || c.is_empty() {
                    continue;
                }
                let extent = c.max[i] - c.min[i];
                if !extent.is_finite() {
                    add(
                        path,
                        format!(
                            "repetition of a child unbounded along {}: only its own and the neighbouring cell are evaluated, a bound only if the child fits its cell",
                            AXES[i]
                        ),
                    );
                } else if extent > period[i] {
                    add(
                        path,
                        format!(
                            "repetition whose child (extent {} along {}) is larger than its cell (period {}): overlapping copies are all evaluated, which is slower",
                            num(extent),
                            AXES[i],
                            num(period[i])
                        ),
                    );
                }
            }
        }
        Node::Primitive(_) => {
            let b = s.bounds();
            if b.is_finite() && (b.max - b.min).min_element() <= 0.0 {
                let what = node_name(s.node());
                add(path, format!("{what}{NO_VOLUME}: it draws nothing and cuts nothing"));
            }
        }
        Node::Grid(g) => grid_warnings(g, path, add),
        Node::Chamfer { .. } => {
            add(path, "chamfer multiplies the Lipschitz bound by √2: steps are about 30% shorter".to_string());
        }
        Node::Mirror { shape, axes } => {
            let c = shape.bounds();
            for (i, axis) in AXES.iter().enumerate() {
                if axes.test(i) && c.min[i] < 0.0 && !c.is_empty() {
                    add(path, format!("mirror across {axis} = 0 replaces the part of the child on the negative side"));
                }
            }
        }
        Node::Round { shape, .. } | Node::Onion { shape, .. } if shape.exactness() != Exactness::Exact => {
            let what = node_name(s.node());
            add(path, format!("{what} of a child that is only a bound: the offset surface is not an exact offset"));
        }
        _ => {}
    }
}

/// Above this slope between neighbouring samples a grid's values are not
/// distances. A baked distance grid has a slope of at most 1 (its exact
/// interpolant constant `L` is still up to √3 times that at kinks such as
/// a medial axis, which is not worth a warning); a scaled or learned field
/// can be far from it.
const GRID_SLOPE_WARNING: f32 = 1.1;

fn grid_warnings(g: &spheretrace_core::Grid, path: &str, add: &mut impl FnMut(&str, String)) {
    let [nx, ny, nz] = g.dims();
    let l = g.field_lipschitz();
    let samples = spheretrace_field::grid_file::lipschitz_parallel(g).samples;
    if samples > GRID_SLOPE_WARNING {
        add(
            path,
            format!(
                "{nx}×{ny}×{nz} grid whose samples change by up to {} per unit: not true distances (scaled, or from a network?); rays step by D / L with its Lipschitz constant L = {}, so they take about {}× as many steps near it",
                num(samples),
                num(l),
                num(l)
            ),
        );
    }
    if g.boundary_min() < 0.0 {
        add(
            path,
            format!(
                "the solid of the {nx}×{ny}×{nz} grid touches its box (a boundary sample is {}): outside, the field extends it past the box and slows stepping; bake with padded bounds",
                num(g.boundary_min())
            ),
        );
    }
}

/// A number with at most 3 decimals, trailing zeros dropped.
fn num(x: f32) -> String {
    if x.is_infinite() {
        return if x > 0.0 { "inf".into() } else { "-inf".into() };
    }
    let s = format!("{x:.3}");
    let s = if s.contains('.') { s.trim_end_matches('0').trim_end_matches('.').to_string() } else { s };
    if s == "-0" {
        "0".into()
    } else {
        s
    }
}

fn v3(v: Vec3) -> String {
    format!("[{}, {}, {}]", num(v.x), num(v.y), num(v.z))
}

impl fmt::Display for CheckReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let mut s = String::new();
        let _ = writeln!(s, "nodes:      {} ({} distinct), depth {}", self.nodes, self.distinct_nodes, self.depth);
        let b = self.bounds;
        if b.is_empty() {
            let _ = writeln!(s, "bounds:     empty");
        } else {
            let _ = writeln!(s, "bounds:     {} .. {}", v3(b.min), v3(b.max));
        }
        let _ = writeln!(s, "lipschitz:  {} (rays step by D / L)", num(self.lipschitz));
        let _ = writeln!(s, "distance:   {}", self.exactness.label());
        let _ = writeln!(s, "camera:     {}", self.camera);
        let _ = writeln!(s, "lights:     {}", self.lights);
        if self.warnings.is_empty() {
            let _ = write!(s, "warnings:   none");
        } else {
            let _ = write!(s, "warnings:   {}", self.warnings.len());
            for w in &self.warnings {
                let times = if w.count > 1 { format!(" (×{})", w.count) } else { String::new() };
                if w.path.is_empty() {
                    let _ = write!(s, "\n  - {}{times}", w.message);
                } else {
                    let _ = write!(s, "\n  - {}: {}{times}", w.path, w.message);
                }
            }
        }
        f.write_str(&s)
    }
}

#[cfg(test)]
mod tests {
    use super::num;

    #[test]
    fn numbers() {
        assert_eq!(num(1.0), "1");
        assert_eq!(num(1.23456), "1.235");
        assert_eq!(num(f32::NEG_INFINITY), "-inf");
        assert_eq!(num(-0.0001), "0");
    }
}
