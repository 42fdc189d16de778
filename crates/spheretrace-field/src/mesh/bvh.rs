//! A bounding volume hierarchy over triangles, for the two queries a mesh
//! distance field needs: the nearest triangle (exact unsigned distance) and
//! the generalised winding number by the hierarchical dipole approximation
//! of Barill et al., "Fast Winding Numbers for Soups and Clouds" (2018).
//!
//! Written here rather than taken from a crate: the `bvh` crate answers ray
//! and box queries but not nearest-point ones, and the winding number needs
//! per-node moments stored in the same tree. Build: median split of the
//! triangle centroids along the longest axis, leaves of up to
//! [`LEAF_SIZE`] triangles; depth is at most `log2(n) + 1`.

use glam::Vec3;

/// Most triangles in a leaf.
const LEAF_SIZE: usize = 4;

/// A node is approximated by its dipole when the query point is farther
/// than `BETA` times its radius from its centre (Barill et al. use 2).
const BETA: f32 = 2.0;

#[derive(Clone, Copy, Debug)]
struct Tri {
    a: Vec3,
    b: Vec3,
    c: Vec3,
}

#[derive(Clone, Copy, Debug)]
struct Node {
    min: Vec3,
    max: Vec3,
    /// Leaves: first triangle. Internal nodes: index of the left child
    /// (the right one follows it).
    first: u32,
    /// Triangles in a leaf; 0 for an internal node.
    count: u32,
    /// Σ of the triangles' area vectors `½ (b − a) × (c − a)`.
    area_normal: Vec3,
    /// Area-weighted centroid.
    centre: Vec3,
    /// The largest distance from `centre` to a vertex of the node.
    radius: f32,
    /// Total area.
    area: f32,
}

/// The hierarchy; immutable once built and shared between threads.
#[derive(Clone, Debug)]
pub(crate) struct Bvh {
    nodes: Vec<Node>,
    tris: Vec<Tri>,
}

impl Bvh {
    pub(crate) fn new(triangles: &[[Vec3; 3]]) -> Bvh {
        let mut tris: Vec<Tri> = triangles.iter().map(|t| Tri { a: t[0], b: t[1], c: t[2] }).collect();
        let mut nodes = Vec::with_capacity(2 * tris.len().div_ceil(LEAF_SIZE).max(1));
        if !tris.is_empty() {
            nodes.push(empty_node());
            build(&mut nodes, &mut tris, 0, 0);
        }
        Bvh { nodes, tris }
    }

    /// The squared distance from `p` to the nearest triangle (infinite for
    /// no triangles).
    pub(crate) fn closest_squared(&self, p: Vec3) -> f32 {
        let mut best = f32::INFINITY;
        if self.nodes.is_empty() {
            return best;
        }
        let mut stack = [0u32; 64];
        let mut top = 1;
        while top > 0 {
            top -= 1;
            let node = &self.nodes[stack[top] as usize];
            if box_squared(node, p) >= best {
                continue;
            }
            if node.count > 0 {
                for t in &self.tris[node.first as usize..(node.first + node.count) as usize] {
                    best = best.min(triangle_squared(p, t));
                }
                continue;
            }
            let (l, r) = (node.first, node.first + 1);
            let dl = box_squared(&self.nodes[l as usize], p);
            let dr = box_squared(&self.nodes[r as usize], p);
            // Push the far child first so the near one is searched first.
            let (near, far, dn, df) = if dl <= dr { (l, r, dl, dr) } else { (r, l, dr, dl) };
            if df < best {
                stack[top] = far;
                top += 1;
            }
            if dn < best {
                stack[top] = near;
                top += 1;
            }
        }
        best
    }

    /// The generalised winding number at `p`: 1 inside a closed, outward
    /// oriented surface, 0 outside, in between near holes. Nodes far from
    /// `p` (farther than [`BETA`] radii) count as one dipole.
    pub(crate) fn winding_number(&self, p: Vec3) -> f32 {
        if self.nodes.is_empty() {
            return 0.0;
        }
        let mut sum = 0.0f64;
        let mut stack = [0u32; 64];
        let mut top = 1;
        while top > 0 {
            top -= 1;
            let node = &self.nodes[stack[top] as usize];
            let d = node.centre - p;
            let dist2 = d.length_squared();
            if dist2 > (BETA * node.radius) * (BETA * node.radius) {
                // Ω ≈ A·(x − p) / |x − p|³ for a patch of area vector A at x.
                sum += (node.area_normal.dot(d) / (dist2 * dist2.sqrt())) as f64;
            } else if node.count > 0 {
                for t in &self.tris[node.first as usize..(node.first + node.count) as usize] {
                    sum += solid_angle(p, t);
                }
            } else {
                stack[top] = node.first;
                stack[top + 1] = node.first + 1;
                top += 2;
            }
        }
        (sum / (4.0 * std::f64::consts::PI)) as f32
    }

    /// The winding number summed exactly over every triangle (the oracle
    /// for [`Bvh::winding_number`]).
    pub(crate) fn winding_number_exact(&self, p: Vec3) -> f32 {
        let sum: f64 = self.tris.iter().map(|t| solid_angle(p, t)).sum();
        (sum / (4.0 * std::f64::consts::PI)) as f32
    }
}

fn empty_node() -> Node {
    Node {
        min: Vec3::ZERO,
        max: Vec3::ZERO,
        first: 0,
        count: 0,
        area_normal: Vec3::ZERO,
        centre: Vec3::ZERO,
        radius: 0.0,
        area: 0.0,
    }
}

fn centroid(t: &Tri) -> Vec3 {
    (t.a + t.b + t.c) / 3.0
}

/// Fills node `at` with `tris` (which start at triangle `offset` of the
/// whole list), recursing into children.
fn build(nodes: &mut Vec<Node>, tris: &mut [Tri], offset: usize, at: usize) {
    let (mut min, mut max) = (Vec3::INFINITY, Vec3::NEG_INFINITY);
    let (mut cmin, mut cmax) = (Vec3::INFINITY, Vec3::NEG_INFINITY);
    for t in tris.iter() {
        min = min.min(t.a).min(t.b).min(t.c);
        max = max.max(t.a).max(t.b).max(t.c);
        let c = centroid(t);
        cmin = cmin.min(c);
        cmax = cmax.max(c);
    }
    nodes[at].min = min;
    nodes[at].max = max;
    if tris.len() <= LEAF_SIZE {
        let (mut an, mut wc, mut area) = (Vec3::ZERO, Vec3::ZERO, 0.0f32);
        for t in tris.iter() {
            let v = 0.5 * (t.b - t.a).cross(t.c - t.a);
            let a = v.length();
            an += v;
            wc += centroid(t) * a;
            area += a;
        }
        let centre = if area > 0.0 { wc / area } else { 0.5 * (min + max) };
        let radius = tris.iter().flat_map(|t| [t.a, t.b, t.c]).map(|v| (v - centre).length()).fold(0.0f32, f32::max);
        let n = &mut nodes[at];
        n.first = offset as u32;
        n.count = tris.len() as u32;
        n.area_normal = an;
        n.centre = centre;
        n.radius = radius;
        n.area = area;
        return;
    }
    let axis = (cmax - cmin).max_position();
    let mid = tris.len() / 2;
    tris.select_nth_unstable_by(mid, |x, y| centroid(x)[axis].total_cmp(&centroid(y)[axis]));
    let left = nodes.len();
    nodes.push(empty_node());
    nodes.push(empty_node());
    let (lo, hi) = tris.split_at_mut(mid);
    build(nodes, lo, offset, left);
    build(nodes, hi, offset + mid, left + 1);
    let (l, r) = (nodes[left], nodes[left + 1]);
    let area = l.area + r.area;
    let centre = if area > 0.0 { (l.centre * l.area + r.centre * r.area) / area } else { 0.5 * (min + max) };
    // The exact radius (not the children's bound, which grows up the tree
    // and would open far more nodes): O(n) per level, O(n log n) in all.
    let radius =
        tris.iter().flat_map(|t| [t.a, t.b, t.c]).map(|v| (v - centre).length_squared()).fold(0.0f32, f32::max).sqrt();
    let n = &mut nodes[at];
    n.first = left as u32;
    n.count = 0;
    n.area_normal = l.area_normal + r.area_normal;
    n.centre = centre;
    n.radius = radius;
    n.area = area;
}

#[inline]
fn box_squared(n: &Node, p: Vec3) -> f32 {
    let d = (n.min - p).max(p - n.max).max(Vec3::ZERO);
    d.length_squared()
}

/// The signed solid angle of triangle `t` seen from `p` (Van Oosterom and
/// Strackee 1983): positive when `p` is behind the triangle's
/// counter-clockwise face.
fn solid_angle(p: Vec3, t: &Tri) -> f64 {
    let a = (t.a - p).as_dvec3();
    let b = (t.b - p).as_dvec3();
    let c = (t.c - p).as_dvec3();
    let (la, lb, lc) = (a.length(), b.length(), c.length());
    let num = a.dot(b.cross(c));
    let den = la * lb * lc + a.dot(b) * lc + b.dot(c) * la + c.dot(a) * lb;
    2.0 * num.atan2(den)
}

/// The squared distance from `p` to triangle `t` (Ericson, "Real-Time
/// Collision Detection", §5.1.5: the closest point by Voronoi regions).
fn triangle_squared(p: Vec3, t: &Tri) -> f32 {
    let (a, b, c) = (t.a, t.b, t.c);
    let ab = b - a;
    let ac = c - a;
    let ap = p - a;
    let d1 = ab.dot(ap);
    let d2 = ac.dot(ap);
    if d1 <= 0.0 && d2 <= 0.0 {
        return ap.length_squared();
    }
    let bp = p - b;
    let d3 = ab.dot(bp);
    let d4 = ac.dot(bp);
    if d3 >= 0.0 && d4 <= d3 {
        return bp.length_squared();
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        let v = d1 / (d1 - d3);
        return (p - (a + ab * v)).length_squared();
    }
    let cp = p - c;
    let d5 = ab.dot(cp);
    let d6 = ac.dot(cp);
    if d6 >= 0.0 && d5 <= d6 {
        return cp.length_squared();
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        let w = d2 / (d2 - d6);
        return (p - (a + ac * w)).length_squared();
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0 {
        let w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
        return (p - (b + (c - b) * w)).length_squared();
    }
    // Inside the face: the distance to the plane.
    let n = ab.cross(ac);
    let h = n.dot(ap);
    h * h / n.length_squared()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tri(a: [f32; 3], b: [f32; 3], c: [f32; 3]) -> Tri {
        Tri { a: a.into(), b: b.into(), c: c.into() }
    }

    #[test]
    fn triangle_distance_regions() {
        let t = tri([0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]);
        let cases = [
            ([0.2, 0.2, 0.5], 0.25),  // face
            ([-1.0, -1.0, 0.0], 2.0), // vertex a
            ([2.0, 0.0, 1.0], 2.0),   // vertex b
            ([0.5, -1.0, 0.0], 1.0),  // edge ab
            ([1.0, 1.0, 0.0], 0.5),   // edge bc
            ([-0.5, 0.5, 0.0], 0.25), // edge ca
        ];
        for (p, want) in cases {
            let got = triangle_squared(p.into(), &t);
            assert!((got - want).abs() < 1e-6, "{p:?}: {got} vs {want}");
        }
    }

    #[test]
    fn solid_angle_of_a_cube_face_is_a_sixth() {
        // Face z = 1 of the cube [-1, 1]³ seen from the centre, as two
        // counter-clockwise triangles.
        let f = [
            tri([-1.0, -1.0, 1.0], [1.0, -1.0, 1.0], [1.0, 1.0, 1.0]),
            tri([-1.0, -1.0, 1.0], [1.0, 1.0, 1.0], [-1.0, 1.0, 1.0]),
        ];
        let w: f64 = f.iter().map(|t| solid_angle(Vec3::ZERO, t)).sum::<f64>() / (4.0 * std::f64::consts::PI);
        assert!((w - 1.0 / 6.0).abs() < 1e-9, "{w}");
    }
}
