//! Script values: the `shape` type as scripts see it, script-facing type
//! names, and conversions from Rhai's `Dynamic` to the numbers, vectors
//! and flags the builders take.

use std::collections::HashMap;

use glam::Vec3;
use rhai::Dynamic;
use spheretrace_core::{BoolOp, Node, Shape};

/// A shape as held by a script: the tree and its depth.
///
/// The depth is tracked here because the core does not cache it, and deep
/// trees are a sandbox hazard (recursive evaluation and dropping of a very
/// deep tree overflow the stack). `depth` is exact: see
/// [`result_depth`].
#[derive(Clone, Debug)]
pub struct ShapeValue {
    pub shape: Shape,
    pub depth: u32,
}

impl ShapeValue {
    /// Wraps a shape built outside a script, measuring its depth.
    #[cfg(test)]
    pub fn new(shape: Shape) -> ShapeValue {
        let depth = tree_depth(&shape);
        ShapeValue { shape, depth }
    }
}

impl std::fmt::Display for ShapeValue {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let n = self.shape.node_count();
        write!(f, "shape({}, {} node{})", node_name(self.shape.node()), n, if n == 1 { "" } else { "s" })
    }
}

fn key(shape: &Shape) -> usize {
    std::ptr::from_ref(shape.node()) as usize
}

/// The depth of `result`, built by a core builder from `inputs` (whose
/// depths are known): its children are the inputs themselves, or children
/// of inputs (flattened unions, folded transforms), or — never today, but
/// handled — nodes made inside the core, which are measured.
pub(crate) fn result_depth(result: &Shape, inputs: &[ShapeValue]) -> u32 {
    if let Some(i) = inputs.iter().find(|i| i.shape.ptr_eq(result)) {
        return i.depth;
    }
    let direct: HashMap<usize, u32> = inputs.iter().map(|i| (key(&i.shape), i.depth)).collect();
    let mut grand: Option<HashMap<usize, u32>> = None;
    let mut deepest = 0;
    for child in result.children() {
        let d = match direct.get(&key(child)) {
            Some(&d) => d,
            None => {
                let grand = grand.get_or_insert_with(|| {
                    let mut m = HashMap::new();
                    for i in inputs {
                        for g in i.shape.children() {
                            m.insert(key(g), i.depth.saturating_sub(1));
                        }
                    }
                    m
                });
                match grand.get(&key(child)) {
                    Some(&d) => d,
                    None => tree_depth(child),
                }
            }
        };
        deepest = deepest.max(d);
    }
    1 + deepest
}

/// The depth of a tree (a leaf has depth 1), walking each shared subtree
/// once and without recursion, so any tree is safe to measure.
pub fn tree_depth(shape: &Shape) -> u32 {
    let mut memo: HashMap<usize, u32> = HashMap::new();
    // (node, children pushed yet?)
    let mut stack: Vec<(&Shape, bool)> = vec![(shape, false)];
    while let Some((s, expanded)) = stack.pop() {
        if memo.contains_key(&key(s)) {
            continue;
        }
        let kids = s.children();
        if expanded || kids.is_empty() {
            let d = 1 + kids.iter().map(|c| memo.get(&key(c)).copied().unwrap_or(0)).max().unwrap_or(0);
            memo.insert(key(s), d);
        } else {
            stack.push((s, true));
            for c in kids {
                if !memo.contains_key(&key(c)) {
                    stack.push((c, false));
                }
            }
        }
    }
    memo[&key(shape)]
}

/// The script-level name of a node (`sphere`, `union`, `smooth_union`, …).
pub fn node_name(node: &Node) -> &'static str {
    let bool_name = |op: &BoolOp, smooth: bool| match (op, smooth) {
        (BoolOp::Union, true) => "smooth_union",
        (BoolOp::Intersection, true) => "smooth_intersection",
        (BoolOp::Difference, true) => "smooth_difference",
        (BoolOp::Union, false) => "chamfer_union",
        (BoolOp::Intersection, false) => "chamfer_intersection",
        (BoolOp::Difference, false) => "chamfer_difference",
    };
    match node {
        Node::Primitive(p) => p.info().name,
        Node::Union(v) if v.is_empty() => "empty",
        Node::Union(_) => "union",
        Node::Intersection(_) => "intersection",
        Node::Difference(..) => "difference",
        Node::Smooth { op, .. } => bool_name(op, true),
        Node::Chamfer { op, .. } => bool_name(op, false),
        Node::Transform { .. } => "transform",
        Node::Twist { .. } => "twist",
        Node::Bend { .. } => "bend",
        Node::Repeat { .. } => "repeat",
        Node::RepeatLimited { .. } => "repeat_limited",
        Node::Mirror { .. } => "mirror",
        Node::Polar { .. } => "polar",
        Node::Elongate { .. } => "elongate",
        Node::Round { .. } => "round",
        Node::Onion { .. } => "onion",
        Node::Displace { .. } => "displace",
        Node::Grid(_) => "grid",
        // Not `Node::Material` here: a wildcard arm keeps this compiling
        // while the core grows node kinds, and a wildcard after every
        // variant would be an unreachable pattern.
        _ if matches!(node, Node::Material { .. }) => "material",
        _ => "node",
    }
}

/// The name of a value's type as scripts write it.
pub fn type_name(v: &Dynamic) -> &'static str {
    if v.is_int() {
        "int"
    } else if v.is_float() {
        "float"
    } else if v.is_bool() {
        "bool"
    } else if v.is_string() {
        "string"
    } else if v.is_char() {
        "char"
    } else if v.is_array() {
        "array"
    } else if v.is_map() {
        "map"
    } else if v.is_unit() {
        "()"
    } else if v.is_fnptr() {
        "function pointer"
    } else if v.is::<ShapeValue>() {
        "shape"
    } else {
        "value"
    }
}

/// A short description of a value for error messages: its type, and for
/// arrays their length.
pub fn describe(v: &Dynamic) -> String {
    match v.as_array_ref() {
        Ok(a) => format!("an array of {} element{}", a.len(), if a.len() == 1 { "" } else { "s" }),
        Err(_) => {
            let t = type_name(v);
            let article =
                if matches!(t.as_bytes().first(), Some(b'a' | b'i' | b'e' | b'o' | b'u')) { "an" } else { "a" };
            if t == "()" {
                "() (no value)".to_string()
            } else {
                format!("{article} {t}")
            }
        }
    }
}

/// Maps a type as Rhai prints it in a function signature (`i64`,
/// `&str | ImmutableString | String`, …) to the script-level name.
pub fn rhai_type_to_script(t: &str) -> &str {
    match t.trim() {
        "i64" => "int",
        "f64" => "float",
        "&str | ImmutableString | String" | "string" | "ImmutableString" => "string",
        "array" => "array",
        "map" => "map",
        "bool" => "bool",
        "()" => "()",
        "Fn" => "function pointer",
        other => other,
    }
}

/// A number (int or float) as `f64`.
pub fn number(v: &Dynamic) -> Option<f64> {
    if let Ok(i) = v.as_int() {
        return Some(i as f64);
    }
    v.as_float().ok()
}

/// Converts a number to `f32`, rejecting non-finite values.
pub fn to_f32(v: &Dynamic) -> Result<f32, String> {
    match number(v) {
        Some(x) => {
            let f = x as f32;
            if f.is_finite() {
                Ok(f)
            } else {
                Err(format!("must be a finite number, got {x}"))
            }
        }
        None => Err(format!("must be a number, got {}", describe(v))),
    }
}

/// Converts an integer (or a float with an integral value) to `i64`.
pub fn to_int(v: &Dynamic) -> Result<i64, String> {
    if let Ok(i) = v.as_int() {
        return Ok(i);
    }
    match v.as_float() {
        Ok(x) if x.fract() == 0.0 && x.abs() < 9.0e15 => Ok(x as i64),
        Ok(x) => Err(format!("must be a whole number, got {x}")),
        Err(_) => Err(format!("must be a whole number, got {}", describe(v))),
    }
}

/// Converts a bool.
pub fn to_bool(v: &Dynamic) -> Result<bool, String> {
    v.as_bool().map_err(|_| format!("must be true or false, got {}", describe(v)))
}

/// Converts a string.
pub fn to_string(v: &Dynamic) -> Result<String, String> {
    if v.is_string() {
        Ok(v.clone().into_string().unwrap_or_default())
    } else {
        Err(format!("must be a string, got {}", describe(v)))
    }
}

/// Converts a `[x, y, z]` array of numbers.
pub fn to_vec3(v: &Dynamic) -> Result<Vec3, String> {
    let a = v.as_array_ref().map_err(|_| format!("must be a vector [x, y, z], got {}", describe(v)))?;
    if a.len() != 3 {
        return Err(format!("must be a vector [x, y, z], got {}", describe(v)));
    }
    let mut out = [0.0f32; 3];
    for (i, e) in a.iter().enumerate() {
        out[i] = to_f32(e).map_err(|m| format!("must be a vector [x, y, z]: element {i} {m}"))?;
    }
    Ok(Vec3::from(out))
}

/// Converts a colour: `[r, g, b]` (linear, each >= 0) or one number for
/// a grey.
pub fn to_color(v: &Dynamic) -> Result<Vec3, String> {
    let c = if number(v).is_some() { Vec3::splat(to_f32(v)?) } else { to_vec3(v)? };
    if c.min_element() < 0.0 {
        return Err(format!("must be a linear colour with components >= 0, got [{}, {}, {}]", c.x, c.y, c.z));
    }
    Ok(c)
}

/// A `[x, y, z]` array of floats for scripts.
pub fn vec3_to_dynamic(v: Vec3) -> Dynamic {
    let a: rhai::Array = v.to_array().iter().map(|&x| Dynamic::from_float(x as f64)).collect();
    Dynamic::from_array(a)
}

#[cfg(test)]
mod tests {
    use super::*;
    use spheretrace_core::sphere;

    #[test]
    fn depth_of_chains_and_flattened_unions() {
        let s = ShapeValue::new(sphere(1.0));
        assert_eq!(s.depth, 1);
        let r = s.shape.round(0.1);
        let r = ShapeValue { depth: result_depth(&r, std::slice::from_ref(&s)), shape: r };
        assert_eq!(r.depth, 2);
        // a | b | c flattens to one union of depth 2 (or 3 with r inside).
        let u = s.shape.union(&r.shape);
        let u = ShapeValue { depth: result_depth(&u, &[s.clone(), r.clone()]), shape: u };
        assert_eq!(u.depth, 3);
        let u2 = u.shape.union(&s.shape);
        let d2 = result_depth(&u2, &[u.clone(), s.clone()]);
        assert_eq!(d2, tree_depth(&u2));
        assert_eq!(d2, 3);
    }

    #[test]
    fn conversions() {
        assert_eq!(to_f32(&Dynamic::from_int(2)).unwrap(), 2.0);
        assert!(to_f32(&Dynamic::from("x")).unwrap_err().contains("a string"));
        assert_eq!(to_int(&Dynamic::from_float(3.0)).unwrap(), 3);
        assert!(to_int(&Dynamic::from_float(3.5)).is_err());
        let v = Dynamic::from_array(vec![Dynamic::from_int(1), Dynamic::from_float(2.5), Dynamic::from_int(3)]);
        assert_eq!(to_vec3(&v).unwrap(), Vec3::new(1.0, 2.5, 3.0));
        let short = Dynamic::from_array(vec![Dynamic::from_int(1)]);
        assert!(to_vec3(&short).unwrap_err().contains("an array of 1 element"));
    }
}
