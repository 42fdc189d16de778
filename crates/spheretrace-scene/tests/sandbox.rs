//! The sandbox: every runaway script ends fast with a clear error, and
//! scripts cannot reach files, processes or the network.

use std::time::{Duration, Instant};

use spheretrace_scene::{load_str, ErrorKind, Limits, LoadOptions, SceneError};

/// Loads `src` with `opts`, expecting a sandbox error within `secs`.
#[track_caller]
fn limited(src: &str, opts: &LoadOptions, kind: ErrorKind, text: &str, secs: f64) -> SceneError {
    let t = Instant::now();
    let e = match load_str(src, "evil.rhai", opts) {
        Ok(_) => panic!("expected an error from:\n{src}"),
        Err(e) => e,
    };
    let took = t.elapsed().as_secs_f64();
    assert!(took < secs, "took {took:.2} s: {e}");
    assert_eq!(e.kind(), kind, "{e}");
    assert!(e.message().contains(text), "message {:?} lacks {text:?}", e.message());
    assert!(e.line().is_some(), "{e}");
    e
}

fn default() -> LoadOptions {
    LoadOptions::default()
}

#[test]
fn an_infinite_loop_hits_the_operation_limit() {
    limited("loop { }", &default(), ErrorKind::Limit, "more than 10000000 operations", 3.0);
    limited("let i = 0;\nwhile true { i += 1; }", &default(), ErrorKind::Limit, "an endless loop?", 3.0);
}

#[test]
fn the_time_limit_ends_slow_scripts() {
    // A generous operation budget: only the clock can stop it.
    let opts = LoadOptions {
        limits: Limits { max_operations: 0, time_limit: Duration::from_millis(300), ..Limits::default() },
        ..LoadOptions::default()
    };
    limited("loop { }", &opts, ErrorKind::Limit, "longer than the time limit of 0.3 s", 3.0);
}

#[test]
fn runaway_recursion_hits_the_call_depth_limit() {
    let e = limited("fn f(n) { f(n + 1) }\nf(0)", &default(), ErrorKind::Limit, "nested more than 64 deep", 3.0);
    assert_eq!(e.line(), Some(2));
    // A shape-building recursion too.
    limited("fn tree(n) { tree(n + 1) | sphere(1) }\ntree(0)", &default(), ErrorKind::Limit, "runaway recursion", 3.0);
}

#[test]
fn a_huge_array_hits_the_array_limit() {
    limited("let a = [];\nloop { a.push(1); }", &default(), ErrorKind::Limit, "limit of 20000 elements", 3.0);
    limited(
        "let a = [];\na.pad(100000000, 0);\nsphere(1)",
        &default(),
        ErrorKind::Limit,
        "limit of 20000 elements",
        3.0,
    );
    // Nested arrays count in full.
    limited(
        "let a = [[0, 0, 0, 0, 0, 0, 0, 0, 0, 0]];\nloop { a += a; }",
        &default(),
        ErrorKind::Limit,
        "limit of 20000 elements",
        3.0,
    );
}

#[test]
fn a_huge_string_hits_the_string_limit() {
    limited("let s = \"x\";\nloop { s += s; }", &default(), ErrorKind::Limit, "limit of 1048576 bytes", 3.0);
}

#[test]
fn a_huge_map_hits_the_map_limit() {
    limited(
        "let m = #{};\nlet i = 0;\nloop { m[`k${i}`] = i; i += 1; }",
        &default(),
        ErrorKind::Limit,
        "limit of 4096 entries",
        3.0,
    );
}

#[test]
fn a_huge_tree_hits_the_node_limit() {
    // Doubling a shared subtree: memory stays small but evaluation would not.
    limited(
        "let s = sphere(1);\nloop { s = s | s.translate(1, 0, 0); }",
        &default(),
        ErrorKind::Limit,
        "more than the limit of 100000",
        3.0,
    );
}

#[test]
fn a_deep_tree_hits_the_depth_limit() {
    let e = limited(
        "let s = sphere(1);\nloop { s = s.round(0.001); }",
        &default(),
        ErrorKind::Limit,
        "more than 256 levels deep",
        3.0,
    );
    assert_eq!((e.line(), e.column()), (Some(2), Some(14)));
}

#[test]
fn building_and_dropping_many_shapes_hits_the_build_budget() {
    let e = limited(
        "let s = empty();\nfor i in 0..100000 { s = s | sphere(0.1).translate(i, 0, 0); }\ns",
        &default(),
        ErrorKind::Limit,
        "shape nodes and links in all",
        5.0,
    );
    assert!(e.notes()[0].contains("union(array)"), "{e}");
}

#[test]
fn flattened_unions_stay_shallow() {
    // 1000 shapes added one at a time form one union of depth 3, under
    // every limit.
    let scene = load_str(
        "let s = empty();\nfor i in 0..1000 { s = s | sphere(0.1).translate(i, 0, 0); }\ns",
        "ok.rhai",
        &default(),
    )
    .unwrap();
    assert_eq!(scene.shape.node_count(), 2001);
}

#[test]
fn custom_node_limits_apply() {
    let opts = LoadOptions { limits: Limits { max_nodes: 10, ..Limits::default() }, ..LoadOptions::default() };
    limited(
        "let a = [];\nfor i in 0..20 { a.push(sphere(1)); }\nunion(a)",
        &opts,
        ErrorKind::Limit,
        "21 nodes, more than the limit of 10",
        3.0,
    );
}

#[test]
fn import_and_eval_are_not_available() {
    limited("import \"std\" as s;\nsphere(1)", &default(), ErrorKind::Sandbox, "`import` is not available", 3.0);
    limited("let x = eval(\"1\");\nsphere(1)", &default(), ErrorKind::Sandbox, "`eval` is not available", 3.0);
}

#[test]
fn deep_expressions_are_refused_when_parsing() {
    let src = format!("{}1{}", "(".repeat(200), ")".repeat(200));
    limited(&src, &default(), ErrorKind::Limit, "nested too deeply", 3.0);
}

#[test]
fn oversized_scripts_are_refused() {
    let opts = LoadOptions { limits: Limits { max_source_len: 100, ..Limits::default() }, ..LoadOptions::default() };
    let e = load_str(&format!("{}sphere(1)", " ".repeat(200)), "big.rhai", &opts).unwrap_err();
    assert_eq!(e.kind(), ErrorKind::Limit);
    assert!(e.message().contains("more than the limit of 100"), "{e}");
}

#[test]
fn scripts_have_no_file_or_process_functions() {
    for src in ["open_file(\"/etc/passwd\")", "read_file(\"x\")", "system(\"ls\")", "exec(\"ls\")", "timestamp()"] {
        let e = load_str(src, "evil.rhai", &default()).unwrap_err();
        assert_eq!(e.kind(), ErrorKind::UnknownFunction, "{src}: {e}");
    }
}

#[test]
fn loading_works_from_threads_with_small_stacks() {
    // The loader runs on its own big-stack thread, so a caller's small
    // stack does not limit recursion depth.
    let h = std::thread::Builder::new()
        .stack_size(256 << 10)
        .spawn(|| {
            let src = "fn f(n) { if n == 0 { sphere(1) } else { f(n - 1).translate(0.01, 0, 0) } }\nf(60)";
            load_str(src, "deep.rhai", &LoadOptions::default()).map(|s| s.shape.node_count())
        })
        .unwrap();
    assert_eq!(h.join().unwrap().unwrap(), 2);
}
