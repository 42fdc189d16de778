//! `docs/scenes.md`, generated from the registry, the option-map keys and
//! the default limits, after the hand-written introduction in
//! `scenes_intro.md`. The test `tests/docs.rs` fails when the committed
//! page is stale; `UPDATE_DOCS=1` rewrites it.

use std::fmt::Write as _;

use crate::keys::{self, MapSpec};
use crate::registry::{registry, Entry, Group};
use crate::Limits;

const INTRO: &str = include_str!("scenes_intro.md");

/// The scene-language reference page (Markdown).
pub fn reference_markdown() -> String {
    let mut s = String::new();
    s.push_str("<!-- Generated from crates/spheretrace-scene (src/registry.rs, src/keys.rs, src/scenes_intro.md)\n");
    s.push_str("     by `UPDATE_DOCS=1 cargo test -p spheretrace-scene --test docs`. Do not edit by hand. -->\n\n");
    s.push_str(INTRO.trim_end());
    s.push('\n');

    let reg = registry();
    for group in Group::ALL {
        let entries: Vec<&Entry> = reg.entries.iter().filter(|e| e.group == group).collect();
        if entries.is_empty() {
            continue;
        }
        let _ = write!(s, "\n## {}\n", group.heading());
        if let Some(intro) = group_intro(group) {
            let _ = write!(s, "\n{intro}\n");
        }
        let mut done: Vec<&str> = Vec::new();
        for e in &entries {
            if done.contains(&e.name) {
                continue;
            }
            done.push(e.name);
            let overloads: Vec<&&Entry> = entries.iter().filter(|o| o.name == e.name).collect();
            let _ = write!(s, "\n### `{}`\n\n{}\n", e.signature(), e.summary);
            params_table(&mut s, e);
            if let Some(info) = e.info {
                let _ = writeln!(s, "\n- formula: `{}`", info.formula);
                let _ = writeln!(s, "- distance: {}", info.exactness.label());
                let _ = writeln!(s, "- Lipschitz factor: {}", info.lipschitz);
            } else if e.returns != "()" {
                let _ = writeln!(s, "\n- returns: {}", e.returns);
            }
            for o in overloads.iter().skip(1) {
                let _ = write!(s, "\nAlso `{}`: {}\n", o.signature(), o.summary);
                params_table(&mut s, o);
            }
            if let Some(spec) = map_of(e.name) {
                keys_table(&mut s, spec);
                if e.name == "settings" {
                    for sub in [&keys::SKY, &keys::EPSILON, &keys::NORMAL, &keys::AO, &keys::FOG] {
                        let _ = write!(s, "\n`{}` as a map:\n", sub.context);
                        keys_table(&mut s, sub);
                    }
                }
            }
        }
    }
    limits_section(&mut s);
    s
}

fn group_intro(g: Group) -> Option<&'static str> {
    Some(match g {
        Group::Scene => "Everything but the shape. Maps take only the keys listed; an unknown key is an error that names the valid ones.",
        Group::Primitive => "Centred at the origin; move them with transforms.",
        Group::Combinator => "`union` and `intersection` take 1 to 16 shapes as arguments, or one array of any number of shapes: `union(a, b, c)`, `union(shapes)`. All of them can also be called as methods: `a.smooth_union(b, 0.3)`.",
        Group::Operator => "Binary operators on two shapes. `a |= b` and friends work too.",
        Group::Transform => "Methods on a shape (`s.translate(1, 0, 0)`), also callable as functions (`translate(s, 1, 0, 0)`). Chained calls apply in reading order. Angles are in degrees, right-handed.",
        Group::Domain => "Methods on a shape that remap space or offset the field. `twist` and `bend` take radians per unit of length, not degrees.",
        Group::Material => "Materials tag a subtree; the innermost tag wins. Colours are linear RGB in 0..1.",
        Group::Helper => "Functions for building scenes; they do not make shapes (except `empty`).",
    })
}

fn map_of(name: &str) -> Option<&'static MapSpec> {
    Some(match name {
        "camera" => &keys::CAMERA,
        "light" => &keys::LIGHT,
        "sun" => &keys::SUN,
        "settings" => &keys::SETTINGS,
        "material" => &keys::MATERIAL,
        _ => return None,
    })
}

fn params_table(s: &mut String, e: &Entry) {
    if e.params.is_empty() || e.params.iter().all(|p| p.ty == crate::registry::Ty::Map) {
        return;
    }
    s.push_str("\n| parameter | type | meaning |\n|---|---|---|\n");
    for p in &e.params {
        let _ = writeln!(s, "| `{}` | {} | {} |", p.name, p.ty.name(), p.doc);
    }
}

fn keys_table(s: &mut String, spec: &MapSpec) {
    s.push_str("\n| key | type | default | meaning |\n|---|---|---|---|\n");
    for k in spec.keys {
        let _ = writeln!(s, "| `{}` | {} | {} | {} |", k.name, k.ty.replace('|', "or"), k.default.text(), k.doc);
    }
}

fn limits_section(s: &mut String) {
    let l = Limits::default();
    s.push_str("\n## Sandbox limits\n\n");
    s.push_str("Scene files come from other people, so scripts cannot write files, read any but the grids and\n");
    s.push_str("meshes inside the scene's folder, reach the network or start processes (`import` and `eval` are\n");
    s.push_str("disabled), and these limits (`Limits::default()`) end\n");
    s.push_str("runaway scripts with an error that names the limit:\n\n");
    s.push_str("| limit | default | what |\n|---|---|---|\n");
    let rows: [(&str, String, &str); 15] = [
        (
            "max_operations",
            l.max_operations.to_string(),
            "Rhai operations (an endless loop ends here, in well under a second)",
        ),
        ("time_limit", format!("{} s", l.time_limit.as_secs_f64()), "wall-clock time"),
        ("max_call_depth", l.max_call_depth.to_string(), "nested function calls (runaway recursion)"),
        ("max_expr_depth", l.max_expr_depth.to_string(), "nested expressions, when parsing"),
        ("max_string_len", l.max_string_len.to_string(), "bytes in a string"),
        ("max_array_len", l.max_array_len.to_string(), "elements in an array, nested arrays included"),
        ("max_map_len", l.max_map_len.to_string(), "entries in an object map"),
        ("max_nodes", l.max_nodes.to_string(), "nodes in one shape tree (a subtree used twice counts twice)"),
        ("max_depth", l.max_depth.to_string(), "depth of a shape tree"),
        ("max_built_nodes", l.max_built_nodes.to_string(), "shape nodes and child links built over the whole run"),
        (
            "max_eval_cost",
            l.max_eval_cost.to_string(),
            "leaf evaluations per evaluation of a shape (nested `repeat`, `repeat_limited` and `polar` multiply their copies)",
        ),
        ("max_script_bytes", l.max_script_bytes.to_string(), "bytes held by the script's variables in all (strings, 16 per array element and map entry)"),
        ("max_print_bytes", l.max_print_bytes.to_string(), "bytes `print` and `debug` write over the run; the rest is dropped, with a note"),
        ("asset_time_limit", format!("{} s", l.asset_time_limit.as_secs_f64()), "wall-clock time reading and baking the scene's files, in all"),
        ("max_source_len", l.max_source_len.to_string(), "bytes of script"),
    ];
    for (name, value, what) in rows {
        let _ = writeln!(s, "| `{name}` | {value} | {what} |");
    }
    s.push_str("\nText a script prints, and source lines quoted in errors, have terminal control characters\n");
    s.push_str("(escape sequences, bidirectional overrides) replaced by `\u{FFFD}`; quoted lines longer than\n");
    let _ = writeln!(s, "{} characters show a window around the error's column.", crate::error::ECHO_WIDTH);
}
