//! The script functions, declared once: each [`Entry`] has the name,
//! parameters and summary that feed the Rhai registration, the error
//! messages ("sphere(radius) expects (float)"), the suggestions for
//! unknown names and `docs/scenes.md`.
//!
//! Shape builders take their names, parameters and summaries from the core
//! catalogue ([`spheretrace_core::catalog`]), so a script function and its
//! Rust builder cannot drift apart; a test checks that every catalogue item
//! is registered. Extra overloads (`box([hx, hy, hz])`, `translate([x, y, z])`)
//! and script-only functions (`camera`, `param`, `hsv`, …) are declared
//! here with their own docs.
//!
//! Numbers and vectors are taken as `Dynamic` and converted by hand, so
//! `sphere(1)` and `sphere(1.0)` both work and a wrong type gets a message
//! naming the expected signature. Shape parameters are typed, so Rhai
//! itself dispatches on them and reports a missing overload as
//! `ErrorFunctionNotFound`, which the error module rewrites the same way.

use std::any::TypeId;
use std::cell::{RefCell, RefMut};
use std::sync::OnceLock;

use glam::{Affine3A, Mat3, Vec3};
use rhai::{Dynamic, Engine, Map};
use spheretrace_core::catalog::{self, Kind, OpInfo};
use spheretrace_core::{cuboid, plane, sphere, Pattern, Shape};

use crate::error::{ErrorKind, HostError};
use crate::scene_fns;
use crate::state::{Division, State};
use crate::value::{self, describe, ShapeValue};

/// Most shapes accepted by one call of the variadic `union(a, b, ...)` and
/// `intersection(a, b, ...)`; more go in an array: `union([a, b, ...])`.
pub const MAX_VARIADIC: usize = 16;

/// A parameter type as scripts see it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Ty {
    Float,
    Int,
    Bool,
    Str,
    Vec3,
    Color,
    Shape,
    /// Any number of shapes, or one array of shapes.
    Shapes,
    Map,
    Matrix,
    Any,
}

impl Ty {
    fn from_catalog(s: &str) -> Ty {
        match s {
            "float" => Ty::Float,
            "int" => Ty::Int,
            "bool" => Ty::Bool,
            "string" => Ty::Str,
            "vec3" => Ty::Vec3,
            "shape" => Ty::Shape,
            "shapes" => Ty::Shapes,
            "mat4" => Ty::Matrix,
            "map" => Ty::Map,
            other => panic!("catalogue parameter type `{other}` has no script conversion; add it to Ty"),
        }
    }

    /// The name used in signatures and docs.
    pub fn name(self) -> &'static str {
        match self {
            Ty::Float => "float",
            Ty::Int => "int",
            Ty::Bool => "bool",
            Ty::Str => "string",
            Ty::Vec3 => "vec3",
            Ty::Color => "colour",
            Ty::Shape => "shape",
            Ty::Shapes => "shape, shape, ...",
            Ty::Map => "map",
            Ty::Matrix => "matrix",
            Ty::Any => "any",
        }
    }

    fn type_id(self) -> TypeId {
        match self {
            Ty::Shape => TypeId::of::<ShapeValue>(),
            _ => TypeId::of::<Dynamic>(),
        }
    }
}

/// One parameter.
#[derive(Clone, Debug)]
pub struct ParamSpec {
    pub name: &'static str,
    pub ty: Ty,
    pub doc: &'static str,
}

/// The family of a function, for docs.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Group {
    Scene,
    Primitive,
    Combinator,
    Operator,
    Transform,
    Domain,
    Material,
    Helper,
}

impl Group {
    pub fn heading(self) -> &'static str {
        match self {
            Group::Scene => "Scene",
            Group::Primitive => "Primitives",
            Group::Combinator => "Combinators",
            Group::Operator => "Operators",
            Group::Transform => "Transforms",
            Group::Domain => "Domain operations",
            Group::Material => "Materials",
            Group::Helper => "Helpers",
        }
    }

    pub const ALL: [Group; 8] = [
        Group::Scene,
        Group::Primitive,
        Group::Combinator,
        Group::Operator,
        Group::Transform,
        Group::Domain,
        Group::Material,
        Group::Helper,
    ];
}

type Body = fn(&mut Call) -> Result<Dynamic, HostError>;

/// One script function (one overload).
pub struct Entry {
    pub name: &'static str,
    pub group: Group,
    /// Called as `shape.name(...)`: the receiver is argument 0 and is not
    /// listed in `params`.
    pub method: bool,
    pub params: Vec<ParamSpec>,
    pub summary: String,
    /// The catalogue item this entry registers, if any.
    pub info: Option<&'static OpInfo>,
    /// What it returns, for docs.
    pub returns: &'static str,
    body: Body,
}

impl Entry {
    /// The signature as scripts write it: `sphere(radius)`,
    /// `shape.translate(x, y, z)`, `a | b`.
    pub fn signature(&self) -> String {
        if self.group == Group::Operator {
            return format!("a {} b", self.name);
        }
        let args: Vec<String> =
            self.params
                .iter()
                .map(|p| {
                    if p.ty == Ty::Shapes {
                        format!("{}...", p.name.trim_end_matches("..."))
                    } else {
                        p.name.to_string()
                    }
                })
                .collect();
        if self.method {
            format!("shape.{}({})", self.name, args.join(", "))
        } else {
            format!("{}({})", self.name, args.join(", "))
        }
    }

    /// The parameter types: `(float, float, float)`.
    pub fn types(&self) -> String {
        let t: Vec<&str> = self.params.iter().map(|p| p.ty.name()).collect();
        if self.group == Group::Operator {
            return "(shape, shape)".to_string();
        }
        format!("({})", t.join(", "))
    }

    /// Whether the arguments have the kinds of this overload's parameters
    /// (values are checked later, with messages).
    fn accepts(&self, args: &[&mut Dynamic]) -> bool {
        if self.is_variadic() {
            return true;
        }
        let args = &args[usize::from(self.method)..];
        args.len() == self.params.len()
            && self.params.iter().zip(args).all(|(p, a)| match p.ty {
                Ty::Float | Ty::Int => value::number(a).is_some(),
                Ty::Bool => a.is_bool(),
                Ty::Str => a.is_string(),
                Ty::Vec3 | Ty::Matrix => a.is_array(),
                Ty::Color => a.is_array() || value::number(a).is_some(),
                Ty::Shape => a.is::<ShapeValue>(),
                Ty::Map => a.is_map(),
                Ty::Shapes | Ty::Any => true,
            })
    }

    fn is_variadic(&self) -> bool {
        self.params.len() == 1 && self.params[0].ty == Ty::Shapes
    }

    /// The Rhai argument-type lists this entry is registered under.
    fn arities(&self) -> Vec<Vec<TypeId>> {
        if self.is_variadic() {
            let mut v: Vec<Vec<TypeId>> = (1..=MAX_VARIADIC).map(|n| vec![TypeId::of::<ShapeValue>(); n]).collect();
            v.push(vec![TypeId::of::<Dynamic>()]);
            return v;
        }
        let mut t = Vec::new();
        if self.method {
            t.push(TypeId::of::<ShapeValue>());
        }
        t.extend(self.params.iter().map(|p| p.ty.type_id()));
        vec![t]
    }
}

/// All script functions.
pub struct Registry {
    pub entries: Vec<Entry>,
}

/// Rhai's own functions that scripts commonly use, for "did you mean"
/// suggestions (Rhai does not list its functions without the `metadata`
/// feature).
pub const RHAI_BUILTINS: &[&str] = &[
    "print",
    "debug",
    "len",
    "push",
    "pop",
    "shift",
    "insert",
    "remove",
    "clear",
    "contains",
    "range",
    "map",
    "filter",
    "reduce",
    "for_each",
    "sort",
    "reverse",
    "keys",
    "values",
    "type_of",
    "to_float",
    "to_int",
    "to_string",
    "abs",
    "sign",
    "sqrt",
    "exp",
    "ln",
    "log",
    "sin",
    "cos",
    "tan",
    "asin",
    "acos",
    "atan",
    "floor",
    "ceiling",
    "round",
    "min",
    "max",
    "PI",
    "E",
    "to_degrees",
    "to_radians",
    "is_nan",
    "parse_int",
    "parse_float",
    "sub_string",
];

/// The registry, built once.
pub fn registry() -> &'static Registry {
    static REGISTRY: OnceLock<Registry> = OnceLock::new();
    REGISTRY.get_or_init(build)
}

impl Registry {
    /// Distinct function names (identifiers only, no operators).
    pub fn names(&self) -> Vec<&'static str> {
        let mut v: Vec<&'static str> = Vec::new();
        for e in &self.entries {
            if e.group != Group::Operator && !v.contains(&e.name) {
                v.push(e.name);
            }
        }
        v
    }

    /// The overloads of `name`.
    pub fn overloads<'a>(&'a self, name: &'a str) -> impl Iterator<Item = &'a Entry> + 'a {
        self.entries.iter().filter(move |e| e.name == name)
    }

    pub fn is_method(&self, name: &str) -> bool {
        self.overloads(name).any(|e| e.method)
    }

    /// "sphere(radius) expects (float)", joined with "or" over overloads.
    pub fn expectation(&self, name: &str) -> Option<String> {
        let parts: Vec<String> =
            self.overloads(name).map(|e| format!("{} expects {}", e.signature(), e.types())).collect();
        if parts.is_empty() {
            None
        } else {
            Some(parts.join(" or "))
        }
    }

    /// Registers every entry, the operators and the `shape` type.
    pub(crate) fn register(&'static self, engine: &mut Engine, state: std::rc::Rc<RefCell<State>>) {
        engine.register_type_with_name::<ShapeValue>("shape");
        engine.register_fn("to_string", |s: &mut ShapeValue| s.to_string());
        engine.register_fn("to_debug", |s: &mut ShapeValue| s.to_string());
        engine.register_type_with_name::<HostError>("error");
        engine.register_fn("to_string", |e: &mut HostError| e.message.clone());
        engine.register_fn("to_debug", |e: &mut HostError| e.message.clone());
        // Overloads with the same Rhai argument types (all `Dynamic` but
        // the shapes) share one registration that picks the first overload
        // whose parameter types accept the arguments.
        let mut groups: Vec<(&'static str, Vec<TypeId>, Vec<&'static Entry>)> = Vec::new();
        for entry in &self.entries {
            for types in entry.arities() {
                match groups.iter_mut().find(|g| g.0 == entry.name && g.1 == types) {
                    Some(g) => g.2.push(entry),
                    None => groups.push((entry.name, types, vec![entry])),
                }
            }
        }
        let st = state.clone();
        engine.register_fn("/", move |ctx: rhai::NativeCallContext, a: i64, b: i64| int_division(&st, &ctx, a, b));
        for (name, types, overloads) in groups {
            let state = state.clone();
            engine.register_raw_fn(name, types, move |ctx, args| {
                let pos = ctx.call_position();
                let entry = match overloads.iter().find(|e| e.accepts(args)) {
                    Some(e) => *e,
                    None if overloads.len() == 1 => overloads[0],
                    None => {
                        let exp: Vec<String> =
                            overloads.iter().map(|e| format!("{} expects {}", e.signature(), e.types())).collect();
                        let got: Vec<&str> =
                            args.iter().skip(usize::from(overloads[0].method)).map(|a| value::type_name(a)).collect();
                        let msg = format!("{}, got ({})", exp.join(" or "), got.join(", "));
                        return Err(HostError::new(ErrorKind::Type, msg).into_rhai(pos));
                    }
                };
                let mut call = Call { entry, args, state: &state, inputs: Vec::new(), pos };
                (entry.body)(&mut call).map_err(|e| e.into_rhai(pos))
            });
        }
    }
}

/// `a / b` on integers, as Rhai computes it (rounding toward zero), but a
/// result that dropped a remainder is tagged with the division's index + 1
/// in [`State::divisions`], so that a size taking it (`sphere(1/2)`, a
/// radius of 0) can say where it came from. The engine runs with Rhai's
/// fast operators off so that this overload is called at all.
fn int_division(
    state: &RefCell<State>,
    ctx: &rhai::NativeCallContext,
    a: i64,
    b: i64,
) -> Result<Dynamic, Box<rhai::EvalAltResult>> {
    let Some(q) = a.checked_div(b) else {
        let what = if b == 0 { "Division by zero" } else { "Division overflow" };
        return Err(rhai::EvalAltResult::ErrorArithmetic(format!("{what}: {a} / {b}"), ctx.call_position()).into());
    };
    let mut v = Dynamic::from_int(q);
    if a % b != 0 {
        let mut st = state.borrow_mut();
        let line = ctx.call_position().line().unwrap_or(0);
        st.divisions.push(Division { a, b, line });
        if let Ok(tag) = i32::try_from(st.divisions.len()) {
            v.set_tag(tag);
        }
    }
    Ok(v)
}

/// One call of a script function: typed access to its arguments, with
/// errors that name the signature.
pub struct Call<'a, 'b> {
    pub entry: &'static Entry,
    args: &'a mut [&'b mut Dynamic],
    state: &'a RefCell<State>,
    /// Shapes read so far, for the result's depth.
    inputs: Vec<ShapeValue>,
    /// Where the call is in the script.
    pub pos: rhai::Position,
}

impl Call<'_, '_> {
    fn param(&self, i: usize) -> &'static ParamSpec {
        static RECEIVER: ParamSpec =
            ParamSpec { name: "shape", ty: Ty::Shape, doc: "the shape the method is called on" };
        match (self.entry.method, i) {
            (true, 0) => &RECEIVER,
            (true, i) => &self.entry.params[(i - 1).min(self.entry.params.len() - 1)],
            (false, i) => &self.entry.params[i.min(self.entry.params.len().saturating_sub(1))],
        }
    }

    /// A type error about argument `i`.
    pub fn type_err(&self, i: usize, problem: impl std::fmt::Display) -> HostError {
        let p = self.param(i);
        HostError::new(
            ErrorKind::Type,
            format!("{} expects {}: `{}` {problem}", self.entry.signature(), self.entry.types(), p.name),
        )
    }

    /// A value error about argument `i`.
    pub fn value_err(&self, i: usize, problem: impl std::fmt::Display) -> HostError {
        let p = self.param(i);
        HostError::value(format!("{}: `{}` {problem}", self.entry.signature(), p.name))
    }

    pub fn raw(&self, i: usize) -> &Dynamic {
        self.args[i]
    }

    pub fn state(&self) -> RefMut<'_, State> {
        self.state.borrow_mut()
    }

    pub fn float(&self, i: usize) -> Result<f32, HostError> {
        let x = value::to_f32(self.args[i]).map_err(|m| self.type_err(i, m))?;
        self.warn_truncated(i, self.args[i]);
        Ok(x)
    }

    /// A size whose value 0 leaves the shape without volume (`sphere(0)`
    /// draws nothing and cuts nothing): `>= 0`, with a warning at 0.
    pub fn size(&self, i: usize) -> Result<f32, HostError> {
        let x = self.nonneg(i)?;
        if x == 0.0 && self.state.borrow().truncated_division(self.args[i]).is_none() {
            let p = self.param(i);
            self.warn(format!(
                "{}: `{}` is 0, so the shape has no volume: it draws nothing and cuts nothing",
                self.entry.signature(),
                p.name
            ));
        }
        Ok(x)
    }

    /// Three [`Call::size`] arguments from `i` on.
    pub fn three_sizes(&self, i: usize) -> Result<Vec3, HostError> {
        Ok(Vec3::new(self.size(i)?, self.size(i + 1)?, self.size(i + 2)?))
    }

    /// A load warning at this call's line, given once per line and text.
    pub fn warn(&self, message: String) {
        self.state.borrow_mut().warn(self.pos.line(), message);
    }

    /// Warns when `value`, argument `i` or an element of it, is the result
    /// of an integer division that dropped a remainder (`1/2` is 0).
    fn warn_truncated(&self, i: usize, value: &Dynamic) {
        let found = self.state.borrow().truncated_division(value);
        if let Some(d) = found {
            let p = self.param(i);
            self.warn(format!(
                "{}: `{}` is {}, the result of the integer division {} / {} at line {}: integers divide to an integer, rounding toward zero; write {}.0 / {} for {}",
                self.entry.signature(),
                p.name,
                d.a / d.b,
                d.a,
                d.b,
                d.line,
                d.a,
                d.b,
                d.a as f64 / d.b as f64
            ));
        }
    }

    pub fn nonneg(&self, i: usize) -> Result<f32, HostError> {
        let x = self.float(i)?;
        if x < 0.0 {
            return Err(self.value_err(i, format!("must be >= 0, got {x}")));
        }
        Ok(x)
    }

    pub fn positive(&self, i: usize) -> Result<f32, HostError> {
        let x = self.float(i)?;
        if x <= 0.0 {
            return Err(self.value_err(i, format!("must be > 0, got {x}")));
        }
        Ok(x)
    }

    pub fn nonzero(&self, i: usize) -> Result<f32, HostError> {
        let x = self.float(i)?;
        if x == 0.0 {
            return Err(self.value_err(i, "must not be 0"));
        }
        Ok(x)
    }

    pub fn int(&self, i: usize) -> Result<i64, HostError> {
        value::to_int(self.args[i]).map_err(|m| self.type_err(i, m))
    }

    pub fn bool(&self, i: usize) -> Result<bool, HostError> {
        value::to_bool(self.args[i]).map_err(|m| self.type_err(i, m))
    }

    pub fn string(&self, i: usize) -> Result<String, HostError> {
        value::to_string(self.args[i]).map_err(|m| self.type_err(i, m))
    }

    pub fn vec3(&self, i: usize) -> Result<Vec3, HostError> {
        let v = value::to_vec3(self.args[i]).map_err(|m| self.type_err(i, m))?;
        if let Ok(a) = self.args[i].as_array_ref() {
            for e in a.iter() {
                self.warn_truncated(i, e);
            }
        }
        Ok(v)
    }

    /// A vector of sizes ([`Call::size`]): each component `>= 0`, with a
    /// warning where one is 0.
    pub fn vec3_sizes(&self, i: usize) -> Result<Vec3, HostError> {
        let v = self.vec3_nonneg(i)?;
        let truncated = self.args[i]
            .as_array_ref()
            .is_ok_and(|a| a.iter().any(|e| self.state.borrow().truncated_division(e).is_some()));
        if v.min_element() == 0.0 && !truncated {
            self.warn(format!(
                "{}: `{}` has a 0 component, so the shape has no volume: it draws nothing and cuts nothing",
                self.entry.signature(),
                self.param(i).name
            ));
        }
        Ok(v)
    }

    /// A vector whose components are all `>= 0`.
    pub fn vec3_nonneg(&self, i: usize) -> Result<Vec3, HostError> {
        let v = self.vec3(i)?;
        if v.min_element() < 0.0 {
            return Err(self.value_err(i, format!("components must be >= 0, got [{}, {}, {}]", v.x, v.y, v.z)));
        }
        Ok(v)
    }

    /// Three float arguments from `i` on, each `>= 0`.
    pub fn three_nonneg(&self, i: usize) -> Result<Vec3, HostError> {
        Ok(Vec3::new(self.nonneg(i)?, self.nonneg(i + 1)?, self.nonneg(i + 2)?))
    }

    pub fn three(&self, i: usize) -> Result<Vec3, HostError> {
        Ok(Vec3::new(self.float(i)?, self.float(i + 1)?, self.float(i + 2)?))
    }

    /// A linear colour in `0..=1`.
    pub fn unit_color(&self, i: usize) -> Result<Vec3, HostError> {
        let c = value::to_color(self.args[i]).map_err(|m| self.type_err(i, m))?;
        check_unit_color(c).map_err(|m| self.value_err(i, m))
    }

    pub fn map(&self, i: usize) -> Result<Map, HostError> {
        match self.args[i].as_map_ref() {
            Ok(m) => Ok(m.clone()),
            Err(_) => {
                Err(self.type_err(i, format!("must be a map #{{ key: value, .. }}, got {}", describe(self.args[i]))))
            }
        }
    }

    /// A shape argument (typed by the registration).
    pub fn shape(&mut self, i: usize) -> Result<Shape, HostError> {
        match self.args[i].read_lock::<ShapeValue>() {
            Some(s) => {
                let s = s.clone();
                let shape = s.shape.clone();
                self.inputs.push(s);
                Ok(shape)
            }
            None => Err(self.type_err(i, format!("must be a shape, got {}", describe(self.args[i])))),
        }
    }

    /// The shapes of a variadic call: `f(a, b, ...)` or `f([a, b, ...])`.
    pub fn shapes(&mut self) -> Result<Vec<Shape>, HostError> {
        if self.args.len() == 1 && !self.args[0].is::<ShapeValue>() {
            let elems: Vec<Dynamic> = match self.args[0].as_array_ref() {
                Ok(a) => a.clone(),
                Err(_) => {
                    return Err(self
                        .type_err(0, format!("must be shapes or an array of shapes, got {}", describe(self.args[0]))))
                }
            };
            let mut out = Vec::with_capacity(elems.len());
            for (k, e) in elems.iter().enumerate() {
                match e.read_lock::<ShapeValue>() {
                    Some(s) => {
                        out.push(s.shape.clone());
                        self.inputs.push(s.clone());
                    }
                    None => {
                        return Err(HostError::new(
                            ErrorKind::Type,
                            format!(
                                "{} expects shapes: element {k} of the array is {}, not a shape",
                                self.entry.signature(),
                                describe(e)
                            ),
                        ))
                    }
                }
            }
            return Ok(out);
        }
        (0..self.args.len()).map(|i| self.shape(i)).collect()
    }

    /// Wraps a built shape, enforcing the tree-size and depth limits.
    pub fn finish(&mut self, shape: Shape) -> Result<Dynamic, HostError> {
        let inputs = std::mem::take(&mut self.inputs);
        let v = self.state.borrow_mut().admit(shape, &inputs)?;
        Ok(Dynamic::from(v))
    }
}

pub(crate) fn check_unit_color(c: Vec3) -> Result<Vec3, String> {
    if c.max_element() > 1.0 || c.min_element() < 0.0 {
        return Err(format!("must be a linear colour in 0..1, got [{}, {}, {}]", c.x, c.y, c.z));
    }
    Ok(c)
}

// ---------------------------------------------------------------------------
// The table.

pub(crate) struct Builder {
    entries: Vec<Entry>,
}

fn params_of(info: &'static OpInfo) -> Vec<ParamSpec> {
    info.params.iter().map(|p| ParamSpec { name: p.name, ty: Ty::from_catalog(p.ty), doc: p.doc }).collect()
}

fn group_of(kind: Kind) -> Group {
    match kind {
        Kind::Primitive => Group::Primitive,
        Kind::Combinator => Group::Combinator,
        Kind::Transform => Group::Transform,
        Kind::Domain => Group::Domain,
        Kind::Material => Group::Material,
    }
}

impl Builder {
    /// An entry for the catalogue item `name`, with its parameters.
    fn op(&mut self, name: &str, body: Body) {
        let info = catalog::find(name).unwrap_or_else(|| panic!("`{name}` is not in the core catalogue"));
        let method = matches!(info.kind, Kind::Transform | Kind::Domain | Kind::Material);
        self.entries.push(Entry {
            name: info.name,
            group: group_of(info.kind),
            method,
            params: params_of(info),
            summary: info.summary.to_string(),
            info: Some(info),
            returns: "shape",
            body,
        });
    }

    /// Another overload of the catalogue item `name`, with its own
    /// parameters.
    fn overload(&mut self, name: &str, params: &[(&'static str, Ty, &'static str)], summary: &str, body: Body) {
        let info = catalog::find(name).unwrap_or_else(|| panic!("`{name}` is not in the core catalogue"));
        let method = matches!(info.kind, Kind::Transform | Kind::Domain | Kind::Material);
        self.entries.push(Entry {
            name: info.name,
            group: group_of(info.kind),
            method,
            params: params.iter().map(|&(name, ty, doc)| ParamSpec { name, ty, doc }).collect(),
            summary: summary.to_string(),
            info: Some(info),
            returns: "shape",
            body,
        });
    }

    /// A function that is not in the catalogue.
    #[allow(clippy::too_many_arguments)]
    fn extra(
        &mut self,
        name: &'static str,
        group: Group,
        method: bool,
        params: &[(&'static str, Ty, &'static str)],
        returns: &'static str,
        summary: &str,
        body: Body,
    ) {
        self.entries.push(Entry {
            name,
            group,
            method,
            params: params.iter().map(|&(name, ty, doc)| ParamSpec { name, ty, doc }).collect(),
            summary: summary.to_string(),
            info: None,
            returns,
            body,
        });
    }
}

fn build() -> Registry {
    let mut b = Builder { entries: Vec::new() };
    scene_fns::declare(&mut b);
    primitives(&mut b);
    files(&mut b);
    combinators(&mut b);
    transforms(&mut b);
    domain(&mut b);
    materials(&mut b);
    helpers(&mut b);
    Registry { entries: b.entries }
}

impl Builder {
    pub(crate) fn scene(
        &mut self,
        name: &'static str,
        params: &[(&'static str, Ty, &'static str)],
        returns: &'static str,
        summary: &str,
        body: Body,
    ) {
        self.extra(name, Group::Scene, false, params, returns, summary, body);
    }
}

fn primitives(b: &mut Builder) {
    use spheretrace_core::primitives as p;
    b.op("sphere", |c| {
        let r = c.size(0)?;
        c.finish(sphere(r))
    });
    b.op("box", |c| {
        let h = c.three_sizes(0)?;
        c.finish(cuboid(h))
    });
    b.overload(
        "box",
        &[("half", Ty::Vec3, "half extents [hx, hy, hz]")],
        "A box with half extents given as a vector.",
        |c| {
            let h = c.vec3_sizes(0)?;
            c.finish(cuboid(h))
        },
    );
    b.op("plane", |c| {
        let n = c.vec3(0)?;
        if n.length_squared() == 0.0 {
            return Err(c.value_err(0, "must not be the zero vector"));
        }
        let h = c.float(1)?;
        c.finish(plane(n, h))
    });
    b.op("round_box", |c| {
        let (h, r) = (c.three_nonneg(0)?, c.nonneg(3)?);
        c.finish(p::round_box(h, r))
    });
    b.overload(
        "round_box",
        &[("half", Ty::Vec3, "outer half extents [hx, hy, hz]"), ("r", Ty::Float, "edge radius")],
        "A rounded box with half extents given as a vector.",
        |c| {
            let (h, r) = (c.vec3_nonneg(0)?, c.nonneg(1)?);
            c.finish(p::round_box(h, r))
        },
    );
    b.op("box_frame", |c| {
        let (h, t) = (c.three_nonneg(0)?, c.size(3)?);
        c.finish(p::box_frame(h, t))
    });
    b.overload(
        "box_frame",
        &[("half", Ty::Vec3, "outer half extents [hx, hy, hz]"), ("t", Ty::Float, "bar width")],
        "A box frame with half extents given as a vector.",
        |c| {
            let (h, t) = (c.vec3_nonneg(0)?, c.size(1)?);
            c.finish(p::box_frame(h, t))
        },
    );
    b.op("torus", |c| {
        let (major, minor) = (c.nonneg(0)?, c.size(1)?);
        c.finish(p::torus(major, minor))
    });
    b.op("capped_torus", |c| {
        let (angle, major, minor) = (c.float(0)?, c.nonneg(1)?, c.size(2)?);
        c.finish(p::capped_torus(angle, major, minor))
    });
    b.op("link", |c| {
        let (l, major, minor) = (c.nonneg(0)?, c.nonneg(1)?, c.size(2)?);
        c.finish(p::link(l, major, minor))
    });
    b.op("infinite_cylinder", |c| {
        let r = c.size(0)?;
        c.finish(p::infinite_cylinder(r))
    });
    b.op("cylinder", |c| {
        let (r, h) = (c.size(0)?, c.size(1)?);
        c.finish(p::cylinder(r, h))
    });
    b.op("capsule", |c| {
        let (a, bb, r) = (c.vec3(0)?, c.vec3(1)?, c.size(2)?);
        c.finish(p::capsule(a, bb, r))
    });
    b.op("cone", |c| {
        let (r, h) = (c.size(0)?, c.size(1)?);
        c.finish(p::cone(r, h))
    });
    b.op("capped_cone", |c| {
        let (h, r1, r2) = (c.size(0)?, c.nonneg(1)?, c.nonneg(2)?);
        c.finish(p::capped_cone(h, r1, r2))
    });
    b.op("round_cone", |c| {
        let (r1, r2, h) = (c.nonneg(0)?, c.nonneg(1)?, c.nonneg(2)?);
        c.finish(p::round_cone(r1, r2, h))
    });
    b.op("ellipsoid", |c| {
        let r = Vec3::new(c.positive(0)?, c.positive(1)?, c.positive(2)?);
        c.finish(p::ellipsoid(r))
    });
    b.overload(
        "ellipsoid",
        &[("radii", Ty::Vec3, "semi-axes [rx, ry, rz], each > 0")],
        "An ellipsoid with its semi-axes as a vector.",
        |c| {
            let r = c.vec3(0)?;
            if r.min_element() <= 0.0 {
                return Err(c.value_err(0, format!("components must be > 0, got [{}, {}, {}]", r.x, r.y, r.z)));
            }
            c.finish(p::ellipsoid(r))
        },
    );
    b.op("octahedron", |c| {
        let s = c.size(0)?;
        c.finish(p::octahedron(s))
    });
    b.op("pyramid", |c| {
        let (base, h) = (c.size(0)?, c.size(1)?);
        c.finish(p::pyramid(base, h))
    });
    b.op("hex_prism", |c| {
        let (r, l) = (c.size(0)?, c.size(1)?);
        c.finish(p::hex_prism(r, l))
    });
    b.op("tri_prism", |c| {
        let (r, l) = (c.size(0)?, c.size(1)?);
        c.finish(p::tri_prism(r, l))
    });
}

/// `grid` and `mesh`: shapes read from files in the scene's folder (see
/// `assets.rs` for the sandbox, caching and warnings).
fn files(b: &mut Builder) {
    b.overload(
        "grid",
        &[("path", Ty::Str, "`.npy` float32 file indexed [z][y][x], samples on cell corners, with a sidecar `path.json`")],
        "A sampled distance field read from a `.npy` file, with its bounds from the JSON sidecar next to it (`field.npy.json`, written by `spheretrace bake`). Trilinear inside its box, continued by an L-Lipschitz bound outside; the path is relative to the scene file and must stay inside its folder.",
        |c| {
            let name = c.string(0)?;
            let g = c.state().assets.grid(&name, None)?;
            c.finish(spheretrace_core::Shape::grid(g))
        },
    );
    b.op("grid", |c| {
        let name = c.string(0)?;
        let (min, max) = (c.vec3(1)?, c.vec3(2)?);
        let g = c.state().assets.grid(&name, Some((min, max)))?;
        c.finish(spheretrace_core::Shape::grid(g))
    });
    let mesh_summary = "A triangle mesh (`.obj`, `.stl` or `.ply`) as a signed distance field, baked at load to a grid of 64 samples along the longest axis of its padded box (faster to render than the mesh itself at equal quality). Degenerate or NaN triangles are dropped with a warning; the sign comes from the generalised winding number, so small holes are tolerated. The path is relative to the scene file and must stay inside its folder.";
    b.extra(
        "mesh",
        Group::Primitive,
        false,
        &[("path", Ty::Str, "`.obj`, `.stl` or `.ply` file")],
        "shape",
        mesh_summary,
        |c| mesh(c, crate::assets::DEFAULT_MESH_RESOLUTION),
    );
    b.extra(
        "mesh",
        Group::Primitive,
        false,
        &[
            ("path", Ty::Str, "`.obj`, `.stl` or `.ply` file"),
            (
                "resolution",
                Ty::Int,
                "grid samples along the longest axis (default 64); sharp edges round off by about a cell",
            ),
        ],
        "shape",
        "A mesh baked at the given resolution: the error falls about 4× per doubling, the bake time grows 8×.",
        |c| {
            let r = c.int(1)?;
            if !(2..=crate::assets::MAX_MESH_RESOLUTION).contains(&r) {
                return Err(c.value_err(1, format!("must be in 2..={}, got {r}", crate::assets::MAX_MESH_RESOLUTION)));
            }
            mesh(c, r as usize)
        },
    );
}

fn mesh(c: &mut Call, resolution: usize) -> Result<Dynamic, HostError> {
    let name = c.string(0)?;
    let line = c.pos.line();
    let (g, warning) = c.state().assets.mesh(&name, resolution)?;
    if let Some(w) = warning {
        c.state().assets.warn(line, &w);
    }
    c.finish(spheretrace_core::Shape::grid(g))
}

fn combinators(b: &mut Builder) {
    b.op("union", |c| {
        let v = c.shapes()?;
        c.finish(spheretrace_core::union(v))
    });
    b.op("intersection", |c| {
        let v = c.shapes()?;
        c.finish(spheretrace_core::intersection(v))
    });
    b.op("difference", |c| {
        let (x, y) = (c.shape(0)?, c.shape(1)?);
        c.finish(x.difference(&y))
    });
    // The polynomial smooth minimum is NaN when an operand is +inf (empty
    // space), so blends with `empty()` (a common loop accumulator) fall
    // back to the sharp operation, which is what the blend tends to.
    macro_rules! blend {
        ($($name:literal => $method:ident / $sharp:ident),*) => {$(
            b.op($name, |c| {
                let (x, y) = (c.shape(0)?, c.shape(1)?);
                let k = c.nonneg(2)?;
                if is_empty(&x) || is_empty(&y) {
                    return c.finish(x.$sharp(&y));
                }
                c.finish(x.$method(&y, k))
            });
        )*};
    }
    blend!(
        "smooth_union" => smooth_union / union,
        "smooth_intersection" => smooth_intersection / intersection,
        "smooth_difference" => smooth_difference / difference,
        "chamfer_union" => chamfer_union / union,
        "chamfer_intersection" => chamfer_intersection / intersection,
        "chamfer_difference" => chamfer_difference / difference
    );
    let ops: [(&'static str, &str, Body); 3] = [
        ("|", "The union of `a` and `b`, as `union(a, b)`.", |c| {
            let (x, y) = (c.shape(0)?, c.shape(1)?);
            c.finish(x.union(&y))
        }),
        ("&", "The intersection of `a` and `b`, as `intersection(a, b)`.", |c| {
            let (x, y) = (c.shape(0)?, c.shape(1)?);
            c.finish(x.intersection(&y))
        }),
        ("-", "`a` with `b` removed, as `difference(a, b)`.", |c| {
            let (x, y) = (c.shape(0)?, c.shape(1)?);
            c.finish(x.difference(&y))
        }),
    ];
    for (name, summary, body) in ops {
        b.extra(
            name,
            Group::Operator,
            false,
            &[("a", Ty::Shape, "left operand"), ("b", Ty::Shape, "right operand")],
            "shape",
            summary,
            body,
        );
    }
}

fn is_empty(s: &Shape) -> bool {
    matches!(s.node(), spheretrace_core::Node::Union(v) if v.is_empty())
}

fn transforms(b: &mut Builder) {
    b.op("translate", |c| {
        let s = c.shape(0)?;
        let t = c.three(1)?;
        c.finish(s.translate_v(t))
    });
    b.overload("translate", &[("offset", Ty::Vec3, "offset [x, y, z]")], "Moves the shape by a vector.", |c| {
        let s = c.shape(0)?;
        let t = c.vec3(1)?;
        c.finish(s.translate_v(t))
    });
    b.op("rotate_x", |c| {
        let s = c.shape(0)?;
        let a = c.float(1)?;
        c.finish(s.rotate_x(a))
    });
    b.op("rotate_y", |c| {
        let s = c.shape(0)?;
        let a = c.float(1)?;
        c.finish(s.rotate_y(a))
    });
    b.op("rotate_z", |c| {
        let s = c.shape(0)?;
        let a = c.float(1)?;
        c.finish(s.rotate_z(a))
    });
    b.op("rotate", |c| {
        let s = c.shape(0)?;
        let axis = c.vec3(1)?;
        if axis.length_squared() == 0.0 {
            return Err(c.value_err(1, "must not be the zero vector"));
        }
        let a = c.float(2)?;
        c.finish(s.rotate(axis, a))
    });
    b.op("scale", |c| {
        let s = c.shape(0)?;
        let f = c.nonzero(1)?;
        let t = checked(c, 1, s.try_transform(Affine3A::from_scale(Vec3::splat(f))))?;
        c.finish(t)
    });
    b.overload(
        "scale",
        &[("factors", Ty::Vec3, "per-axis factors [sx, sy, sz], nonzero")],
        "Non-uniform scale, the same as `scale_xyz`: a bound, not an exact distance.",
        |c| {
            let s = c.shape(0)?;
            let v = nonzero_vec(c, 1)?;
            let t = checked(c, 1, s.try_transform(Affine3A::from_scale(v)))?;
            c.finish(t)
        },
    );
    b.op("scale_xyz", |c| {
        let s = c.shape(0)?;
        let v = nonzero_vec(c, 1)?;
        let t = checked(c, 1, s.try_transform(Affine3A::from_scale(v)))?;
        c.finish(t)
    });
    b.overload(
        "scale_xyz",
        &[
            ("sx", Ty::Float, "factor along x"),
            ("sy", Ty::Float, "factor along y"),
            ("sz", Ty::Float, "factor along z"),
        ],
        "Non-uniform scale with three numbers.",
        |c| {
            let s = c.shape(0)?;
            let v = Vec3::new(c.nonzero(1)?, c.nonzero(2)?, c.nonzero(3)?);
            let t = checked(c, 1, s.try_transform(Affine3A::from_scale(v)))?;
            c.finish(t)
        },
    );
    b.op("transform", |c| {
        let s = c.shape(0)?;
        let m = matrix(c, 1)?;
        let t = checked(c, 1, s.try_transform(m))?;
        c.finish(t)
    });
}

/// A transformed shape, or a value error about argument `i` saying why the
/// core refused the transform (rather than the empty space it would give).
fn checked(c: &Call, i: usize, t: Result<Shape, spheretrace_core::TransformError>) -> Result<Shape, HostError> {
    t.map_err(|e| c.value_err(i, format!("must be invertible at its own scale: {e}")))
}

fn nonzero_vec(c: &Call, i: usize) -> Result<Vec3, HostError> {
    let v = c.vec3(i)?;
    if v.cmpeq(Vec3::ZERO).any() {
        return Err(c.value_err(i, format!("components must be nonzero, got [{}, {}, {}]", v.x, v.y, v.z)));
    }
    Ok(v)
}

/// An affine matrix: 3 or 4 rows of 4 numbers (row-major, the last row
/// `[0, 0, 0, 1]`), or the same flattened to 12 or 16 numbers.
fn matrix(c: &Call, i: usize) -> Result<Affine3A, HostError> {
    let v = c.raw(i);
    let bad = |what: String| c.type_err(i, format!("must be a matrix: 3 or 4 rows of 4 numbers; {what}"));
    let a = v.as_array_ref().map_err(|_| bad(format!("got {}", describe(v))))?;
    let mut nums: Vec<f32> = Vec::new();
    if a.iter().all(|e| e.is_array()) {
        for (r, row) in a.iter().enumerate() {
            let row = row.as_array_ref().map_err(|_| bad(format!("row {r} is not an array")))?;
            if row.len() != 4 {
                return Err(bad(format!("row {r} has {} elements", row.len())));
            }
            for e in row.iter() {
                nums.push(value::to_f32(e).map_err(|m| bad(format!("row {r}: element {m}")))?);
            }
        }
    } else {
        for (k, e) in a.iter().enumerate() {
            nums.push(value::to_f32(e).map_err(|m| bad(format!("element {k} {m}")))?);
        }
    }
    if nums.len() != 12 && nums.len() != 16 {
        return Err(bad(format!("got {} numbers", nums.len())));
    }
    if nums.len() == 16 && nums[12..] != [0.0, 0.0, 0.0, 1.0] {
        return Err(c.value_err(i, "the last row must be [0, 0, 0, 1] (projective maps are not distance fields)"));
    }
    let row = |r: usize| &nums[4 * r..4 * r + 4];
    let (r0, r1, r2) = (row(0), row(1), row(2));
    let m3 =
        Mat3::from_cols(Vec3::new(r0[0], r1[0], r2[0]), Vec3::new(r0[1], r1[1], r2[1]), Vec3::new(r0[2], r1[2], r2[2]));
    Ok(Affine3A::from_mat3_translation(m3, Vec3::new(r0[3], r1[3], r2[3])))
}

/// Largest `polar` count: every evaluation loops over the copies.
pub const MAX_POLAR: i64 = 4096;

fn domain(b: &mut Builder) {
    b.op("twist", |c| {
        let s = c.shape(0)?;
        let k = c.float(1)?;
        c.finish(s.twist(k))
    });
    b.op("bend", |c| {
        let s = c.shape(0)?;
        let k = c.float(1)?;
        c.finish(s.bend(k))
    });
    b.op("repeat", |c| {
        let s = c.shape(0)?;
        let p = c.vec3_nonneg(1)?;
        c.finish(s.repeat(p))
    });
    b.overload(
        "repeat",
        &[
            ("px", Ty::Float, "period along x"),
            ("py", Ty::Float, "period along y"),
            ("pz", Ty::Float, "period along z"),
        ],
        "Infinite repetition with the periods as three numbers.",
        |c| {
            let s = c.shape(0)?;
            let p = c.three_nonneg(1)?;
            c.finish(s.repeat(p))
        },
    );
    b.op("repeat_limited", |c| {
        let s = c.shape(0)?;
        let p = c.vec3_nonneg(1)?;
        let n = c.vec3_nonneg(2)?;
        if n.fract() != Vec3::ZERO {
            return Err(c.value_err(2, format!("must be whole numbers, got [{}, {}, {}]", n.x, n.y, n.z)));
        }
        c.finish(s.repeat_limited(p, n))
    });
    b.op("mirror", |c| {
        let s = c.shape(0)?;
        let (x, y, z) = (c.bool(1)?, c.bool(2)?, c.bool(3)?);
        c.finish(s.mirror(x, y, z))
    });
    b.overload(
        "mirror",
        &[("axes", Ty::Str, "the axes to mirror across, e.g. \"x\" or \"xz\"")],
        "Mirror across the planes of the named axes.",
        |c| {
            let s = c.shape(0)?;
            let axes = c.string(1)?;
            if axes.is_empty() || !axes.chars().all(|a| matches!(a, 'x' | 'y' | 'z')) {
                return Err(c.value_err(1, format!("must name axes with the letters x, y and z, got \"{axes}\"")));
            }
            c.finish(s.mirror(axes.contains('x'), axes.contains('y'), axes.contains('z')))
        },
    );
    b.op("polar", |c| {
        let s = c.shape(0)?;
        let n = c.int(1)?;
        if !(1..=MAX_POLAR).contains(&n) {
            return Err(c.value_err(1, format!("must be in 1..={MAX_POLAR}, got {n}")));
        }
        c.finish(s.polar(n as u32))
    });
    b.op("elongate", |c| {
        let s = c.shape(0)?;
        let h = c.vec3_nonneg(1)?;
        c.finish(s.elongate(h))
    });
    b.overload(
        "elongate",
        &[
            ("hx", Ty::Float, "half length along x"),
            ("hy", Ty::Float, "half length along y"),
            ("hz", Ty::Float, "half length along z"),
        ],
        "Elongation with three numbers.",
        |c| {
            let s = c.shape(0)?;
            let h = c.three_nonneg(1)?;
            c.finish(s.elongate(h))
        },
    );
    b.op("round", |c| {
        let s = c.shape(0)?;
        let r = c.nonneg(1)?;
        c.finish(s.round(r))
    });
    b.op("onion", |c| {
        let s = c.shape(0)?;
        let t = c.nonneg(1)?;
        c.finish(s.onion(t))
    });
    b.op("displace", |c| {
        let s = c.shape(0)?;
        let name = c.string(1)?;
        let pattern = Pattern::from_name(&name)
            .ok_or_else(|| c.value_err(1, format!("must be \"sines\" or \"waves\", got \"{name}\"")))?;
        let a = c.float(2)?;
        let f = c.nonneg(3)?;
        c.finish(s.displace(pattern, a, f))
    });
}

fn materials(b: &mut Builder) {
    b.op("color", |c| {
        let s = c.shape(0)?;
        let rgb = Vec3::new(c.float(1)?, c.float(2)?, c.float(3)?);
        let rgb = check_unit_color(rgb).map_err(|m| c.value_err(1, m))?;
        c.finish(s.color(rgb.x, rgb.y, rgb.z))
    });
    b.overload("color", &[("rgb", Ty::Color, "[r, g, b], linear 0..1")], "Colour given as a vector.", |c| {
        let s = c.shape(0)?;
        let rgb = c.unit_color(1)?;
        c.finish(s.color(rgb.x, rgb.y, rgb.z))
    });
    b.extra(
        "material",
        Group::Material,
        true,
        &[("options", Ty::Map, "the keys below; missing keys keep the defaults")],
        "shape",
        "Gives the subtree a material: colour and Blinn-Phong shading parameters. Distances are unchanged; inner tags win.",
        |c| {
            let s = c.shape(0)?;
            let m = c.map(1)?;
            let mat = scene_fns::material(&m)?;
            c.finish(s.material(mat))
        },
    );
}

fn helpers(b: &mut Builder) {
    b.extra(
        "empty",
        Group::Helper,
        false,
        &[],
        "shape",
        "Empty space (a union of nothing): a starting value for loops that add shapes with `|`.",
        |c| c.finish(spheretrace_core::union(std::iter::empty())),
    );
    b.extra(
        "hsv",
        Group::Helper,
        false,
        &[
            ("h", Ty::Float, "hue in turns, not degrees: 0..1 is once around the colour wheel, and it wraps"),
            ("s", Ty::Float, "saturation 0..1"),
            ("v", Ty::Float, "value 0..1"),
        ],
        "colour",
        "A linear RGB colour `[r, g, b]` from hue, saturation and value, for colouring shapes in loops.",
        |c| {
            let (h, s, v) = (c.float(0)?, c.float(1)?.clamp(0.0, 1.0), c.float(2)?.clamp(0.0, 1.0));
            Ok(value::vec3_to_dynamic(hsv(h, s, v)))
        },
    );
    b.extra(
        "distance",
        Group::Helper,
        true,
        &[("p", Ty::Vec3, "a point [x, y, z]")],
        "float",
        "The shape's distance (or bound) at point `p`, e.g. to rest objects on a surface.",
        |c| {
            let s = c.shape(0)?;
            let p = c.vec3(1)?;
            Ok(Dynamic::from_float(s.distance(p) as f64))
        },
    );
    b.extra(
        "bounds",
        Group::Helper,
        true,
        &[],
        "map",
        "The shape's bounding box `#{ min: [..], max: [..] }` (components may be infinite).",
        |c| {
            let s = c.shape(0)?;
            let bb = s.bounds();
            let mut m = Map::new();
            m.insert("min".into(), value::vec3_to_dynamic(bb.min));
            m.insert("max".into(), value::vec3_to_dynamic(bb.max));
            Ok(Dynamic::from_map(m))
        },
    );
    b.extra("node_count", Group::Helper, true, &[], "int", "Number of nodes in the shape's tree.", |c| {
        let s = c.shape(0)?;
        Ok(Dynamic::from_int(s.node_count() as i64))
    });
}

/// HSV to RGB, with the hue in turns.
fn hsv(h: f32, s: f32, v: f32) -> Vec3 {
    let h = h.rem_euclid(1.0) * 6.0;
    let f = |n: f32| {
        let k = (n + h).rem_euclid(6.0);
        v - v * s * k.min(4.0 - k).clamp(0.0, 1.0)
    };
    Vec3::new(f(5.0), f(3.0), f(1.0))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Catalogue items with no script function yet, and why.
    const NOT_SCRIPTED: &[(&str, &str)] = &[];

    #[test]
    fn every_catalogue_item_is_registered_with_its_parameters() {
        let r = registry();
        for info in catalog::all() {
            if NOT_SCRIPTED.iter().any(|(n, _)| *n == info.name) {
                continue;
            }
            let e = r
                .entries
                .iter()
                .find(|e| e.info.is_some_and(|i| std::ptr::eq(i, info)) && e.params.len() == info.params.len())
                .unwrap_or_else(|| panic!("catalogue item `{}` has no script function", info.name));
            for (p, q) in e.params.iter().zip(info.params) {
                assert_eq!(p.name, q.name, "{}", info.name);
                assert_eq!(p.ty, Ty::from_catalog(q.ty), "{}", info.name);
            }
            assert_eq!(e.signature(), info.signature(), "{}", info.name);
        }
    }

    #[test]
    fn hsv_primaries() {
        assert!((hsv(0.0, 1.0, 1.0) - Vec3::new(1.0, 0.0, 0.0)).length() < 1e-6);
        assert!((hsv(1.0 / 3.0, 1.0, 1.0) - Vec3::new(0.0, 1.0, 0.0)).length() < 1e-5);
        assert!((hsv(0.5, 0.0, 0.5) - Vec3::splat(0.5)).length() < 1e-6);
    }

    #[test]
    fn expectations_name_signatures() {
        let r = registry();
        assert_eq!(r.expectation("sphere").unwrap(), "sphere(radius) expects (float)");
        assert!(r.expectation("box").unwrap().contains("box(half) expects (vec3)"));
        assert_eq!(
            r.expectation("translate").unwrap().split(" or ").next().unwrap(),
            "shape.translate(x, y, z) expects (float, float, float)"
        );
    }
}
