//! Error messages: kind, line, column and text, and the printed report.

use spheretrace_scene::{load_file, load_str, ErrorKind, LoadOptions, SceneError};

fn err(src: &str) -> SceneError {
    match load_str(src, "scene.rhai", &LoadOptions::default()) {
        Ok(_) => panic!("expected an error from:\n{src}"),
        Err(e) => e,
    }
}

/// Checks kind, position and that the message contains `text`.
#[track_caller]
fn expect(src: &str, kind: ErrorKind, line: usize, column: usize, text: &str) -> SceneError {
    let e = err(src);
    assert_eq!(e.kind(), kind, "{e}");
    assert_eq!((e.line(), e.column()), (Some(line), Some(column)), "{e}");
    assert!(e.message().contains(text), "message {:?} lacks {text:?}", e.message());
    e
}

#[test]
fn unknown_function_suggests_the_closest_name_and_prints_a_caret() {
    let e = expect(
        "// a comment\nlet s = spher(1.0);\ns",
        ErrorKind::UnknownFunction,
        2,
        9,
        "unknown function `spher`; did you mean `sphere`?",
    );
    assert_eq!(
        e.to_string(),
        "error: unknown function `spher`; did you mean `sphere`?\n --> scene.rhai:2:9\n  |\n2 | let s = spher(1.0);\n  |         ^^^^^"
    );
}

#[test]
fn unknown_methods_and_script_functions_are_suggested() {
    expect("let s = sphere(1);\ns.translte(1, 2, 3)", ErrorKind::UnknownFunction, 2, 3, "did you mean `translate`?");
    expect("sphere(1).rotatex(30)", ErrorKind::UnknownFunction, 1, 11, "did you mean `rotate_x`?");
    expect("fn pillar(h) { box(1, h, 1) }\npilar(2)", ErrorKind::UnknownFunction, 2, 1, "did you mean `pillar`?");
    let e = expect("teapot(1)", ErrorKind::UnknownFunction, 1, 1, "unknown function `teapot`");
    assert!(!e.message().contains("did you mean"), "{e}");
}

#[test]
fn wrong_argument_types_name_the_signature() {
    expect(
        "sphere(\"big\")",
        ErrorKind::Type,
        1,
        1,
        "sphere(radius) expects (float): `radius` must be a number, got a string",
    );
    expect("sphere(1, 2)", ErrorKind::Type, 1, 1, "sphere(radius) expects (float), got (int, int)");
    expect(
        "let s = sphere(1);\n\n  s.translate([1, 2])",
        ErrorKind::Type,
        3,
        5,
        "shape.translate(offset) expects (vec3)",
    );
    expect("sphere(1).translate(1, \"2\", 3)", ErrorKind::Type, 1, 11, "`y` must be a number, got a string");
    expect("5.translate(1, 2, 3)", ErrorKind::Type, 1, 3, "`translate` must be called on a shape, not on int");
    expect("box([1, 2, \"x\"])", ErrorKind::Type, 1, 1, "element 2 must be a number");
    expect(
        "sphere(1).scale(\"x\")",
        ErrorKind::Type,
        1,
        11,
        "shape.scale(s) expects (float) or shape.scale(factors) expects (vec3), got (string)",
    );
    expect(
        "union(sphere(1), 3)",
        ErrorKind::Type,
        1,
        1,
        "union(shapes...) expects (shape, shape, ...), got (shape, int)",
    );
    expect("union([sphere(1), 3])", ErrorKind::Type, 1, 1, "element 1 of the array is an int, not a shape");
    expect("sphere(1).mirror(1, 0, 0)", ErrorKind::Type, 1, 11, "`x` must be true or false");
}

#[test]
fn operators_on_non_shapes_say_what_they_do() {
    expect(
        "sphere(1) | 2",
        ErrorKind::Type,
        1,
        11,
        "operator `|` expects two shapes (`a | b` is the union of `a` and `b`",
    );
    expect("sphere(1) + sphere(2)", ErrorKind::Type, 1, 11, "shapes combine with `|` (union)");
    expect("sphere(1) == sphere(1)", ErrorKind::Type, 1, 11, "operator `==` is not defined for (shape, shape)");
    expect("sphere(sin(\"x\"))", ErrorKind::Type, 1, 8, "no version of `sin` takes (string)");
}

#[test]
fn bad_values_are_errors_at_the_call() {
    expect("sphere(-1)", ErrorKind::Value, 1, 1, "sphere(radius): `radius` must be >= 0, got -1");
    expect("\n  box(1, 1, 1).scale(0)", ErrorKind::Value, 2, 16, "`s` must not be 0");
    expect("sphere(1).color(2, 0, 0)", ErrorKind::Value, 1, 11, "must be a linear colour in 0..1");
    expect("sphere(1).polar(0)", ErrorKind::Value, 1, 11, "`count` must be in 1..=4096");
    expect("sphere(1).displace(\"noise\", 0.1, 2)", ErrorKind::Value, 1, 11, "must be \"sines\" or \"waves\"");
    expect("plane([0, 0, 0], 1)", ErrorKind::Value, 1, 1, "must not be the zero vector");
    expect("sphere(1).mirror(\"xw\")", ErrorKind::Value, 1, 11, "letters x, y and z");
    expect(
        "sphere(1).transform([[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 0, 0]])",
        ErrorKind::Value,
        1,
        11,
        "must be invertible",
    );
    expect("sphere(1).transform([1, 2, 3])", ErrorKind::Type, 1, 11, "must be a matrix");
    expect("sphere(1).repeat_limited([1, 1, 1], [1.5, 0, 0])", ErrorKind::Value, 1, 11, "whole numbers");
}

#[test]
fn errors_inside_script_functions_point_inside_and_note_the_call() {
    let e = expect(
        "fn mk(r) {\n    sphere(r, 1)\n}\nlet x = 1;\nmk(2)",
        ErrorKind::Type,
        2,
        5,
        "sphere(radius) expects (float)",
    );
    assert_eq!(e.notes(), ["note: in function `mk`, called at line 5, column 1"]);
    assert!(e.to_string().ends_with("  = note: in function `mk`, called at line 5, column 1"), "{e}");
}

#[test]
fn errors_inside_closures_are_located() {
    let e = expect("[1, 2, -3].map(|r| sphere(r))", ErrorKind::Value, 1, 20, "must be >= 0, got -3");
    assert!(e.notes().iter().any(|n| n.contains("closure")), "{e}");
}

#[test]
fn unknown_keys_name_the_valid_ones() {
    expect(
        "camera(#{ eye: [0, 0, 5], fvo: 30 });\nsphere(1)",
        ErrorKind::Value,
        1,
        1,
        "unknown key `fvo` in camera; did you mean `fov`? (valid keys: eye, target, up, fov, ortho, height)",
    );
    expect("light(#{ positon: [1, 2, 3] }); sphere(1)", ErrorKind::Value, 1, 1, "did you mean `position`?");
    expect("sun(#{ direction: [0, -1, 0], colour: 1 }); sphere(1)", ErrorKind::Value, 1, 1, "did you mean `color`?");
    expect("settings(#{ max_step: 10 }); sphere(1)", ErrorKind::Value, 1, 1, "did you mean `max_steps`?");
    expect(
        "settings(#{ fog: #{ density: 0.1, colr: 1 } }); sphere(1)",
        ErrorKind::Value,
        1,
        1,
        "unknown key `colr` in settings.fog",
    );
    expect(
        "settings(#{ background: #{ top: [1, 1, 1] } }); sphere(1)",
        ErrorKind::Value,
        1,
        1,
        "in settings.background",
    );
    expect("sphere(1).material(#{ shine: 3 })", ErrorKind::Value, 1, 11, "unknown key `shine` in material");
}

#[test]
fn bad_map_values_name_the_key() {
    expect(
        "camera(#{ eye: [0, 0] }); sphere(1)",
        ErrorKind::Value,
        1,
        1,
        "camera: `eye` must be a vector [x, y, z], got an array of 2 elements",
    );
    expect("camera(#{ eye: [0, 0, 0] }); sphere(1)", ErrorKind::Value, 1, 1, "`eye` and `target` must differ");
    expect("camera(#{ up: [0, 0, 1] }); sphere(1)", ErrorKind::Value, 1, 1, "parallel to the view direction");
    expect("camera(#{ fov: 200 }); sphere(1)", ErrorKind::Value, 1, 1, "`fov` must be between 0 and 180");
    expect("camera(#{}); camera(#{}); sphere(1)", ErrorKind::Value, 1, 14, "camera() is called twice");
    expect("light(#{ color: [1, 1, 1] }); sphere(1)", ErrorKind::Value, 1, 1, "light: `position` is required");
    expect(
        "settings(#{ shadows: \"soft-ish\" }); sphere(1)",
        ErrorKind::Value,
        1,
        1,
        "\"none\", \"hard\", \"soft\" or \"soft_classic\"",
    );
    expect("settings(#{ max_steps: 0 }); sphere(1)", ErrorKind::Value, 1, 1, "`max_steps` must be in 1..=100000");
    expect("camera(42); sphere(1)", ErrorKind::Type, 1, 1, "camera(options) expects (map): `options` must be a map");
}

#[test]
fn syntax_errors_are_located() {
    expect("let x = ;\nsphere(1)", ErrorKind::Syntax, 1, 9, "syntax error");
    expect("sphere(1", ErrorKind::Syntax, 1, 9, "syntax error");
}

#[test]
fn unknown_variables_are_caught_before_running() {
    let e = expect(
        "let radius = 1;\nsphere(radus)",
        ErrorKind::UnknownVariable,
        2,
        8,
        "unknown variable `radus`; did you mean `radius`?",
    );
    // Parse-time: nothing ran, so nothing was printed or built.
    assert!(e.notes().is_empty());
    expect("let s = sphere;\ns", ErrorKind::UnknownVariable, 1, 9, "`sphere` is a function: call it with arguments");
}

#[test]
fn a_final_value_that_is_not_a_shape_is_an_error() {
    let e = expect("let s = sphere(1);\n// done\n", ErrorKind::NotAShape, 1, 1, "must end with the shape to render");
    assert!(e.notes()[0].contains("without a `;`"), "{e}");
    expect("sphere(1);\n  42", ErrorKind::NotAShape, 2, 3, "its final value is an int");
    expect("[sphere(1), 2]", ErrorKind::NotAShape, 1, 1, "an array of 2 elements");
    let e = err("");
    assert_eq!(e.kind(), ErrorKind::NotAShape);
    assert_eq!(e.line(), None);
}

#[test]
fn scripts_can_throw_their_own_errors() {
    expect(
        "let n = 3;\nif n > 2 { throw \"too many\"; }\nsphere(1)",
        ErrorKind::Runtime,
        2,
        12,
        "script error: too many",
    );
}

#[test]
fn other_runtime_errors_keep_their_position() {
    expect("let a = [1, 2];\nsphere(a[5])", ErrorKind::Runtime, 2, 10, "index 5 out of bounds");
}

#[test]
fn missing_files_are_io_errors() {
    let e = load_file(std::path::Path::new("/nonexistent/scene.rhai"), &LoadOptions::default()).unwrap_err();
    assert_eq!(e.kind(), ErrorKind::Io);
    assert!(e.to_string().contains("/nonexistent/scene.rhai"), "{e}");
    assert!(std::error::Error::source(&e).is_some());
}

#[test]
fn tabs_keep_the_caret_aligned() {
    let e = expect("\tlet s = spher(1);\ns", ErrorKind::UnknownFunction, 1, 10, "spher");
    assert!(e.to_string().contains("\n  | \t        ^^^^^"), "{e}");
}

#[test]
fn union_of_seventeen_shapes_says_the_limit_and_the_array_form() {
    let args = vec!["sphere(1)"; 17].join(", ");
    let e = expect(
        &format!("union({args})"),
        ErrorKind::Type,
        1,
        1,
        "union() takes at most 16 shapes as separate arguments, got 17; pass any number as one array: union([a, b, ...])",
    );
    drop(e);
    let e = err(&format!("intersection({args})"));
    assert!(e.message().contains("intersection() takes at most 16 shapes"), "{e}");
    let list = vec!["sphere(1)"; 40].join(", ");
    assert!(load_str(&format!("union([{list}])"), "scene.rhai", &LoadOptions::default()).is_ok());
}
