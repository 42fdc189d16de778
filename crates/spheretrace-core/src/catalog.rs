//! The catalogue of primitives and operators: one declaration per item,
//! feeding the scripting API, the reference docs (`docs/operators.md`) and
//! help text. Declarations live next to the code they describe; this module
//! only collects them.

use std::fmt::Write as _;

/// How a node's value relates to the true Euclidean distance.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Exactness {
    /// The exact signed Euclidean distance (for combinations such as union:
    /// exact outside, a bound inside; documented per item).
    Exact,
    /// A bound: never larger in magnitude than the true distance, and
    /// 1-Lipschitz (times the children's bound).
    Bound,
    /// Not a bound by itself: the value may overestimate the distance, but
    /// the declared Lipschitz factor L makes `D / L` a bound.
    Lipschitz,
}

impl Exactness {
    pub fn label(self) -> &'static str {
        match self {
            Exactness::Exact => "exact",
            Exactness::Bound => "bound",
            Exactness::Lipschitz => "not a bound (use D/L)",
        }
    }

    /// The weaker of two labels (exact < bound < Lipschitz).
    pub fn weakest(self, other: Exactness) -> Exactness {
        use Exactness::*;
        match (self, other) {
            (Lipschitz, _) | (_, Lipschitz) => Lipschitz,
            (Bound, _) | (_, Bound) => Bound,
            _ => Exact,
        }
    }
}

/// The family an item belongs to.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    Primitive,
    Combinator,
    Transform,
    Domain,
    Material,
}

impl Kind {
    pub fn heading(self) -> &'static str {
        match self {
            Kind::Primitive => "Primitives",
            Kind::Combinator => "Combinators",
            Kind::Transform => "Transforms",
            Kind::Domain => "Domain operations",
            Kind::Material => "Materials",
        }
    }
}

/// One parameter of an item.
#[derive(Clone, Copy, Debug)]
pub struct Param {
    pub name: &'static str,
    /// Type as written in scripts: `float`, `vec3`, `int`, `string`, `shape`, `shapes`.
    pub ty: &'static str,
    pub doc: &'static str,
}

/// The declaration of one primitive or operator.
#[derive(Clone, Copy, Debug)]
pub struct OpInfo {
    /// The name in Rust builders and scripts (e.g. `sphere`, `rotate_x`).
    pub name: &'static str,
    pub kind: Kind,
    pub params: &'static [Param],
    /// One-line description.
    pub summary: &'static str,
    /// The distance formula, in plain text.
    pub formula: &'static str,
    pub exactness: Exactness,
    /// The Lipschitz factor this item multiplies its input's by.
    pub lipschitz: &'static str,
    /// Where the formula comes from.
    pub source: &'static str,
}

impl OpInfo {
    /// The signature as written in scripts, e.g. `sphere(radius)` or
    /// `shape.translate(x, y, z)`.
    pub fn signature(&self) -> String {
        let method = matches!(self.kind, Kind::Transform | Kind::Domain | Kind::Material);
        let args: Vec<&str> = self.params.iter().map(|p| p.name).collect();
        if method {
            format!("shape.{}({})", self.name, args.join(", "))
        } else {
            format!("{}({})", self.name, args.join(", "))
        }
    }
}

/// Every item, in documentation order.
pub fn all() -> Vec<&'static OpInfo> {
    let mut v: Vec<&'static OpInfo> = Vec::new();
    v.extend(crate::primitives::CATALOG.iter());
    v.extend(crate::grid::CATALOG.iter());
    v.extend(crate::ops::CATALOG.iter());
    v.extend(crate::transform::CATALOG.iter());
    v.extend(crate::domain::CATALOG.iter());
    v.extend(crate::shape::MATERIAL_CATALOG.iter());
    v
}

/// Looks an item up by name.
pub fn find(name: &str) -> Option<&'static OpInfo> {
    all().into_iter().find(|i| i.name == name)
}

/// Renders the reference page `docs/operators.md`.
pub fn markdown() -> String {
    let mut s = String::new();
    s.push_str("<!-- Generated from spheretrace-core's catalogue (src/catalog.rs) by\n");
    s.push_str("     `UPDATE_DOCS=1 cargo test -p spheretrace-core --test docs`. Do not edit by hand. -->\n\n");
    s.push_str("# Operator reference\n\n");
    s.push_str(
        "Every primitive and operator of spheretrace, with its parameters, its distance\n\
         formula, whether the result is an exact distance or only a bound, and the\n\
         factor by which it multiplies the Lipschitz constant L of its input. The\n\
         renderer steps by D/L, where L is computed for the whole tree\n\
         (`Shape::lipschitz`), so shapes labelled \"not a bound\" still render\n\
         correctly, only with smaller steps. Their values can exceed the true\n\
         distance by up to the factor L; D/L is a lower bound of it (what\n\
         `spheretrace eval --normalized` writes).\n\n\
         Conventions: `p` is the query point, `q` the point handed to the child,\n\
         `D` the child's distance. Angles are in degrees, except the rates of\n\
         `twist` and `bend`, in radians per unit of length.\n",
    );
    let kinds = [Kind::Primitive, Kind::Combinator, Kind::Transform, Kind::Domain, Kind::Material];
    for kind in kinds {
        let _ = write!(s, "\n## {}\n", kind.heading());
        for info in all().into_iter().filter(|i| i.kind == kind) {
            let _ = write!(s, "\n### `{}`\n\n{}\n\n", info.signature(), info.summary);
            if !info.params.is_empty() {
                s.push_str("| parameter | type | meaning |\n|---|---|---|\n");
                for p in info.params {
                    let _ = writeln!(s, "| `{}` | {} | {} |", p.name, p.ty, p.doc);
                }
                s.push('\n');
            }
            let _ = writeln!(s, "- formula: `{}`", info.formula);
            let _ = writeln!(s, "- distance: {}", info.exactness.label());
            let _ = writeln!(s, "- Lipschitz factor: {}", info.lipschitz);
            let _ = writeln!(s, "- source: {}", info.source);
        }
    }
    s
}
