//! The shape tree: an immutable expression tree of signed distance fields.
//!
//! A [`Shape`] is a reference-counted handle to a [`Node`], so cloning is
//! cheap and shapes are shared freely across threads. Each node caches its
//! bounding box, Lipschitz bound and exactness label when it is built, so
//! asking for them is O(1).

use std::fmt;
use std::sync::Arc;

use glam::Vec3;

use crate::aabb::Aabb;
use crate::catalog::{Exactness, Kind, OpInfo, Param};
use crate::domain::{Pattern, Stretch};
use crate::grid::Grid;
use crate::material::Material;
use crate::primitives::Primitive;

/// The two-operand boolean operations that have smooth and chamfered forms.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BoolOp {
    Union,
    Intersection,
    Difference,
}

/// One node of the shape tree. Build nodes with the builder functions and
/// methods rather than by hand: they compute the cached properties.
#[derive(Clone, Debug)]
pub enum Node {
    Primitive(Primitive),
    /// A sampled field, see [`crate::grid`].
    Grid(Arc<Grid>),
    /// `min` of the children (equation (3) of the paper).
    Union(Vec<Shape>),
    /// `max` of the children (equation (4)).
    Intersection(Vec<Shape>),
    /// `max(a, -b)`.
    Difference(Shape, Shape),
    /// Polynomial smooth union / intersection / difference with radius `k`.
    Smooth {
        op: BoolOp,
        a: Shape,
        b: Shape,
        k: f32,
    },
    /// Chamfered union / intersection / difference with size `k` (hg_sdf).
    Chamfer {
        op: BoolOp,
        a: Shape,
        b: Shape,
        k: f32,
    },
    /// `D'(p) = factor · D(inverse · p)`, see [`crate::transform`].
    Transform {
        shape: Shape,
        inverse: glam::Affine3A,
        factor: f32,
    },
    /// Twist about the y axis by `k` radians per unit of y.
    Twist {
        shape: Shape,
        k: f32,
        stretch: Stretch,
    },
    /// Bend in the xy plane by `k` radians per unit of x.
    Bend {
        shape: Shape,
        k: f32,
        stretch: Stretch,
    },
    /// Infinite repetition with `period` per axis (0: not repeated).
    Repeat {
        shape: Shape,
        period: Vec3,
    },
    /// Repetition limited to `-count..=count` copies per axis.
    RepeatLimited {
        shape: Shape,
        period: Vec3,
        count: Vec3,
    },
    /// Mirror across the coordinate planes of the flagged axes.
    Mirror {
        shape: Shape,
        axes: glam::BVec3,
    },
    /// `count` copies around the y axis.
    Polar {
        shape: Shape,
        count: u32,
    },
    /// Stretch the shape by inserting `2·h` of extent at the origin.
    Elongate {
        shape: Shape,
        h: Vec3,
    },
    /// `D - r`.
    Round {
        shape: Shape,
        r: f32,
    },
    /// `|D| - t`.
    Onion {
        shape: Shape,
        t: f32,
    },
    /// `D + amplitude · pattern(frequency · p)`.
    Displace {
        shape: Shape,
        pattern: Pattern,
        amplitude: f32,
        frequency: f32,
    },
    /// Attaches a material to the subtree.
    Material {
        shape: Shape,
        material: Material,
    },
}

#[derive(Debug)]
pub(crate) struct NodeData {
    pub(crate) node: Node,
    bounds: Aabb,
    lipschitz: f32,
    exactness: Exactness,
    count: usize,
    cost: f64,
}

/// A signed distance field: a cheap-to-clone, thread-safe handle to a node
/// of the shape tree.
#[derive(Clone)]
pub struct Shape(pub(crate) Arc<NodeData>);

impl fmt::Debug for Shape {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        self.0.node.fmt(f)
    }
}

impl Shape {
    /// Wraps a node, computing its cached bounds, Lipschitz bound and label.
    pub fn new(node: Node) -> Shape {
        let (bounds, lipschitz, exactness) = properties(&node);
        let count = 1 + children(&node).iter().map(|c| c.node_count()).sum::<usize>();
        let cost = crate::domain::copies(&node) * children(&node).iter().map(|c| c.eval_cost()).sum::<f64>().max(1.0);
        Shape(Arc::new(NodeData { node, bounds, lipschitz, exactness, count, cost }))
    }

    /// The node at the root of this shape.
    pub fn node(&self) -> &Node {
        &self.0.node
    }

    /// A conservative axis-aligned bounding box of the solid (the region
    /// where the distance can be `<= 0`). May be infinite.
    pub fn bounds(&self) -> Aabb {
        self.0.bounds
    }

    /// A Lipschitz bound L of the whole tree: `|D(p) - D(q)| <= L·|p - q|`,
    /// so stepping by `D / L` never crosses the surface.
    pub fn lipschitz(&self) -> f32 {
        self.0.lipschitz
    }

    /// Whether the tree's value is an exact distance, a bound, or needs
    /// dividing by [`Shape::lipschitz`].
    pub fn exactness(&self) -> Exactness {
        self.0.exactness
    }

    /// Number of nodes in the tree (shared subtrees counted each time).
    pub fn node_count(&self) -> usize {
        self.0.count
    }

    /// The most leaf evaluations (primitives and grids) one evaluation of
    /// the tree can make: the sum over children, times the copies a
    /// repetition or polar node can visit ([`crate::domain::copies`]).
    /// Nested repetition multiplies it, so a few bytes of script can ask
    /// for billions per point; loaders bound it. Saturates at infinity.
    pub fn eval_cost(&self) -> f64 {
        self.0.cost
    }

    /// The nodes that multiply [`Shape::eval_cost`], outermost first, along
    /// the costliest path from the root: what to name when it is too high.
    pub fn cost_chain(&self) -> Vec<&Shape> {
        let mut out = Vec::new();
        let mut s = self;
        loop {
            if crate::domain::copies(s.node()) > 1.0 {
                out.push(s);
            }
            let kids = s.children();
            match kids.into_iter().max_by(|a, b| a.eval_cost().total_cmp(&b.eval_cost())) {
                Some(k) => s = k,
                None => return out,
            }
        }
    }

    /// True when both handles point at the same node.
    pub fn ptr_eq(&self, other: &Shape) -> bool {
        Arc::ptr_eq(&self.0, &other.0)
    }

    /// The direct children of the root node.
    pub fn children(&self) -> Vec<&Shape> {
        children(&self.0.node)
    }

    // --- materials ---------------------------------------------------------

    /// Attaches `material` to this subtree (inner tags win).
    pub fn material(&self, material: Material) -> Shape {
        Shape::new(Node::Material { shape: self.clone(), material })
    }

    /// Attaches the default material with linear RGB colour `(r, g, b)`.
    pub fn color(&self, r: f32, g: f32, b: f32) -> Shape {
        self.material(Material::from_color(Vec3::new(r, g, b)))
    }
}

/// Catalogue entries for material tags.
pub static MATERIAL_CATALOG: &[OpInfo] = &[OpInfo {
    name: "color",
    kind: Kind::Material,
    params: &[
        Param { name: "r", ty: "float", doc: "red, linear 0..1" },
        Param { name: "g", ty: "float", doc: "green, linear 0..1" },
        Param { name: "b", ty: "float", doc: "blue, linear 0..1" },
    ],
    summary: "Gives the subtree a colour (with default shading parameters). Distances are unchanged.",
    formula: "D",
    exactness: Exactness::Exact,
    lipschitz: "1",
    source: "-",
}];

pub(crate) fn children(node: &Node) -> Vec<&Shape> {
    match node {
        Node::Primitive(_) | Node::Grid(_) => vec![],
        Node::Union(v) | Node::Intersection(v) => v.iter().collect(),
        Node::Difference(a, b) => vec![a, b],
        Node::Smooth { a, b, .. } | Node::Chamfer { a, b, .. } => vec![a, b],
        Node::Transform { shape, .. }
        | Node::Twist { shape, .. }
        | Node::Bend { shape, .. }
        | Node::Repeat { shape, .. }
        | Node::RepeatLimited { shape, .. }
        | Node::Mirror { shape, .. }
        | Node::Polar { shape, .. }
        | Node::Elongate { shape, .. }
        | Node::Round { shape, .. }
        | Node::Onion { shape, .. }
        | Node::Displace { shape, .. }
        | Node::Material { shape, .. } => vec![shape],
    }
}

fn max_l(v: &[&Shape]) -> f32 {
    v.iter().map(|s| s.lipschitz()).fold(1.0f32, f32::max)
}

fn weakest(v: &[&Shape], own: Exactness) -> Exactness {
    v.iter().fold(own, |e, s| e.weakest(s.exactness()))
}

/// Bounds, Lipschitz bound and exactness of a node from its children.
fn properties(node: &Node) -> (Aabb, f32, Exactness) {
    use Exactness::*;
    let kids = children(node);
    match node {
        Node::Primitive(p) => (p.bounds(), p.lipschitz(), p.info().exactness),
        Node::Grid(g) => crate::grid::properties(g),
        Node::Union(v) => {
            let b = v.iter().fold(Aabb::EMPTY, |b, s| b.union(&s.bounds()));
            (b, max_l(&kids), weakest(&kids, Exact))
        }
        Node::Intersection(v) => {
            let b = v.iter().fold(Aabb::INFINITE, |b, s| b.intersection(&s.bounds()));
            let b = if v.is_empty() { Aabb::EMPTY } else { b };
            (b, max_l(&kids), weakest(&kids, Bound))
        }
        Node::Difference(a, _) => (a.bounds(), max_l(&kids), weakest(&kids, Bound)),
        Node::Smooth { op, a, b, k } => {
            let bb = match op {
                // smin(a, b) >= min(a, b) - k/4.
                BoolOp::Union => a.bounds().union(&b.bounds()).pad(0.25 * k.abs()),
                // smax(a, b) >= max(a, b).
                BoolOp::Intersection => a.bounds().intersection(&b.bounds()),
                BoolOp::Difference => a.bounds(),
            };
            (bb, max_l(&kids), weakest(&kids, Bound))
        }
        Node::Chamfer { op, a, b, .. } => {
            let bb = match op {
                BoolOp::Union => a.bounds().union(&b.bounds()),
                BoolOp::Intersection => a.bounds().intersection(&b.bounds()),
                BoolOp::Difference => a.bounds(),
            };
            // (a + b - k)/sqrt(2) has gradient up to sqrt(2)·L.
            (bb, std::f32::consts::SQRT_2 * max_l(&kids), weakest(&kids, Lipschitz))
        }
        Node::Transform { shape, inverse, factor } => {
            let forward = crate::transform::inverse_f64(inverse);
            let rigid = crate::transform::is_rigid_or_uniform(inverse);
            let own = if rigid { Exact } else { Bound };
            let _ = factor;
            (shape.bounds().transformed(&forward), shape.lipschitz(), weakest(&kids, own))
        }
        Node::Twist { shape, k, .. } | Node::Bend { shape, k, .. } if *k == 0.0 => {
            (shape.bounds(), shape.lipschitz(), shape.exactness())
        }
        Node::Twist { shape, stretch, .. } | Node::Bend { shape, stretch, .. } => {
            (stretch.region, shape.lipschitz() * stretch.factor, Lipschitz)
        }
        Node::Repeat { shape, period } => {
            let mut b = shape.bounds();
            for i in 0..3 {
                if period[i] > 0.0 {
                    b.min[i] = f32::NEG_INFINITY;
                    b.max[i] = f32::INFINITY;
                }
            }
            (b, shape.lipschitz(), weakest(&kids, Bound))
        }
        Node::RepeatLimited { shape, period, count } => {
            let c = shape.bounds();
            let ext = *period * *count;
            (Aabb::new(c.min - ext, c.max + ext), shape.lipschitz(), weakest(&kids, Bound))
        }
        Node::Mirror { shape, axes } => {
            let c = shape.bounds();
            let mut b = c;
            for i in 0..3 {
                if axes.test(i) {
                    let m = c.min[i].abs().max(c.max[i].abs());
                    b.min[i] = -m;
                    b.max[i] = m;
                }
            }
            (b, shape.lipschitz(), weakest(&kids, Bound))
        }
        Node::Polar { shape, .. } => {
            let c = shape.bounds();
            let r = c.min.x.abs().max(c.max.x.abs()).hypot(c.min.z.abs().max(c.max.z.abs()));
            let b = Aabb::new(Vec3::new(-r, c.min.y, -r), Vec3::new(r, c.max.y, r));
            (b, shape.lipschitz(), weakest(&kids, Bound))
        }
        Node::Elongate { shape, h } => {
            let c = shape.bounds();
            (Aabb::new(c.min - h.abs(), c.max + h.abs()), shape.lipschitz(), weakest(&kids, Bound))
        }
        Node::Round { shape, r } => (shape.bounds().pad(r.max(0.0)), shape.lipschitz(), shape.exactness()),
        Node::Onion { shape, t } => (shape.bounds().pad(t.abs()), shape.lipschitz(), shape.exactness()),
        Node::Displace { shape, pattern, amplitude, frequency } => {
            let l = shape.lipschitz() + amplitude.abs() * frequency.abs() * pattern.gradient_bound();
            (shape.bounds().pad(amplitude.abs() * pattern.max_abs()), l, Lipschitz)
        }
        Node::Material { shape, .. } => (shape.bounds(), shape.lipschitz(), shape.exactness()),
    }
}
