//! What a running script has set so far: camera, lights, settings, the
//! parameters it read, and the shape-building budget.

use spheretrace_core::{Node, Shape};
use spheretrace_render::{Camera, Light, Settings};

use crate::assets::Assets;
use crate::error::{ErrorKind, HostError};
use crate::value::{node_name, result_depth, ShapeValue};
use crate::{Limits, ParamInfo};

pub(crate) struct State {
    pub limits: Limits,
    pub camera: Option<Camera>,
    pub lights: Vec<Light>,
    pub settings: Settings,
    /// `--set` values, in order (the last one of a name wins).
    pub given: Vec<(String, String)>,
    /// Parameters read with `param()`, in first-read order.
    pub read: Vec<ParamInfo>,
    /// Nodes plus child links of every shape built so far.
    pub built: usize,
    /// The files the script may read and has read.
    pub assets: Assets,
    /// Integer divisions that dropped a remainder, in order; their results
    /// carry the index + 1 as their tag (see `registry::int_division`).
    pub divisions: Vec<Division>,
    /// Load warnings given so far, as (line, text), so that a loop warns once.
    warned: Vec<(Option<usize>, String)>,
}

/// An integer division `a / b` with a remainder, at script line `line`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct Division {
    pub a: i64,
    pub b: i64,
    pub line: usize,
}

impl State {
    pub fn new(limits: Limits, given: Vec<(String, String)>) -> State {
        State {
            limits,
            camera: None,
            lights: Vec::new(),
            settings: Settings::default(),
            given,
            read: Vec::new(),
            built: 0,
            assets: Assets::none(),
            divisions: Vec::new(),
            warned: Vec::new(),
        }
    }

    /// The truncating integer division whose result `value` is, if any.
    pub fn truncated_division(&self, value: &rhai::Dynamic) -> Option<Division> {
        if value.as_int().is_err() {
            return None;
        }
        let i = usize::try_from(value.tag()).ok()?.checked_sub(1)?;
        self.divisions.get(i).copied()
    }

    /// Records and prints a load warning, once per line and text.
    pub fn warn(&mut self, line: Option<usize>, message: String) {
        if self.warned.iter().any(|(l, m)| *l == line && *m == message) {
            return;
        }
        self.assets.warn(line, &message);
        self.warned.push((line, message));
    }

    /// Admits a shape a builder made from `inputs`: measures its depth and
    /// enforces `max_nodes`, `max_depth` and `max_built_nodes`.
    pub fn admit(&mut self, shape: Shape, inputs: &[ShapeValue]) -> Result<ShapeValue, HostError> {
        let l = &self.limits;
        let limit = |m: String| HostError::new(ErrorKind::Limit, m);
        let nodes = shape.node_count();
        if l.max_nodes > 0 && nodes > l.max_nodes {
            return Err(limit(format!(
                "the shape tree has {nodes} nodes, more than the limit of {} (a subtree used twice counts twice)",
                l.max_nodes
            )));
        }
        let lip = shape.lipschitz();
        if !lip.is_finite() {
            return Err(HostError::value(format!(
                "the result's Lipschitz bound is {lip} (the marcher's steps would be zero): the parameters are too large for the shape's size"
            )));
        }
        let cost = shape.eval_cost();
        if l.max_eval_cost > 0 && cost > l.max_eval_cost as f64 {
            let chain: Vec<String> = shape.cost_chain().into_iter().map(copies_name).collect();
            return Err(limit(format!(
                "one evaluation of this shape may visit {} copies ({}), more than the limit of {}",
                if cost.is_finite() { format!("{cost:.0}") } else { "unboundedly many".to_string() },
                chain.join(" of "),
                l.max_eval_cost
            ))
            .with_note("help: nested repetitions multiply their copies; use fewer levels, smaller counts, or one repetition of a union"));
        }
        let depth = result_depth(&shape, inputs);
        if l.max_depth > 0 && depth as usize > l.max_depth {
            return Err(limit(format!("the shape tree is more than {} levels deep", l.max_depth))
                .with_note("help: combine many shapes with one `union([..])` rather than a chain of operations"));
        }
        let fresh = inputs.iter().all(|i| !i.shape.ptr_eq(&shape));
        if fresh {
            self.built += 1 + shape.children().len();
            if l.max_built_nodes > 0 && self.built > l.max_built_nodes {
                return Err(limit(format!(
                    "the script built more than {} shape nodes and links in all",
                    l.max_built_nodes
                ))
                .with_note(
                    "help: `s = s | x` in a loop copies the growing union each time; collect the shapes in an array and call `union(array)` once",
                ));
            }
        }
        Ok(ShapeValue { shape, depth })
    }
}

/// A repetition node as a script writes it: `polar(4096)`,
/// `repeat([1, 1, 0])`, `repeat_limited([1, 1, 1], [3, 3, 3])`.
fn copies_name(s: &Shape) -> String {
    let v = |v: glam::Vec3| format!("[{}, {}, {}]", v.x, v.y, v.z);
    match s.node() {
        Node::Polar { count, .. } => format!("polar({count})"),
        Node::Repeat { period, .. } => format!("repeat({})", v(*period)),
        Node::RepeatLimited { period, count, .. } => format!("repeat_limited({}, {})", v(*period), v(*count)),
        other => node_name(other).to_string(),
    }
}
