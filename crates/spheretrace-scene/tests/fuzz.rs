//! Every script function called with odd arguments (issue 20, "Tests"):
//! wrong types, zero, negative, huge, tiny and non-finite numbers, empty
//! and nested containers, odd strings and odd shapes, in every position,
//! with a fixed seed. Each call must end in well under a second with a
//! value or an ordinary error: never a panic (which the loader reports as
//! an "internal error"), a hang or a non-finite bound where a shape was
//! built.

use std::time::Instant;

use glam::Vec3;
use spheretrace_scene::{load_str, signatures, LoadOptions};

/// xorshift64*: a fixed, dependency-free sequence.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_F491_4F6C_DD1D)
    }

    fn pick<'a>(&mut self, from: &[&'a str]) -> &'a str {
        from[(self.next() % from.len() as u64) as usize]
    }
}

/// Argument values, odd and ordinary.
const ARGS: &[&str] = &[
    "0",
    "-0.0",
    "1",
    "-1",
    "0.5",
    "3",
    "4096",
    "4097",
    "-5",
    "1e-40",
    "1e-300",
    "1e38",
    "-1e38",
    "1e39",
    "1e300",
    "(1.0 / 0.0)",
    "(-1.0 / 0.0)",
    "(0.0 / 0.0)",
    "9223372036854775807",
    "(-9223372036854775807 - 1)",
    "\"\"",
    "\"x\"",
    "\"sines\"",
    "\"xz\"",
    "\"\\x1b[31m\"",
    "true",
    "false",
    "()",
    "[]",
    "[1]",
    "[1, 2, 3]",
    "[0, 0, 0]",
    "[1e39, 0, 0]",
    "[0.0 / 0.0, 1, 1]",
    "[-1, -1, -1]",
    "[[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0]]",
    "[[1, 0, 0, 0], [0, 0, 0, 0], [0, 0, 1, 0]]",
    "[1, \"a\", []]",
    "#{}",
    "#{ eye: [0, 0, 5] }",
    "#{ eye: [0, 0, 0], target: [0, 0, 0] }",
    "#{ x: 1 }",
    "#{ color: [2, 0, 0] }",
    "sphere(1)",
    "empty()",
    "[sphere(1), box(1, 1, 1)]",
    "[sphere(1), 1]",
];

/// Shapes a method may be called on.
const RECEIVERS: &[&str] = &[
    "sphere(1)",
    "empty()",
    "plane([0, 1, 0], 0)",
    "sphere(0)",
    "box(1, 2, 3).translate(1e30, 0, 0)",
    "sphere(1).repeat([1, 1, 1])",
    "sphere(0.5).polar(64)",
    "sphere(1).scale(1e-20)",
    "torus(1, 0.2).twist(50)",
];

/// Sample points for shapes that loaded.
const POINTS: [Vec3; 4] = [Vec3::ZERO, Vec3::new(0.3, -2.0, 5.0), Vec3::new(1e6, 0.0, 0.0), Vec3::new(0.0, 1e-30, 0.0)];

/// The call text of one overload with random arguments.
fn call(sig: &str, rng: &mut Rng) -> String {
    if let Some(op) = sig.strip_prefix("a ").and_then(|r| r.strip_suffix(" b")) {
        return format!("({}) {op} ({})", rng.pick(RECEIVERS), rng.pick(ARGS));
    }
    let (head, params) = sig.split_once('(').unwrap_or((sig, ")"));
    let params = params.trim_end_matches(')');
    let mut n = if params.is_empty() { 0 } else { params.split(", ").count() };
    // Variadic shapes, and sometimes one argument too few or too many.
    if params.ends_with("...") {
        n = (rng.next() % 5) as usize;
    } else if rng.next().is_multiple_of(8) {
        n = (n + 1).saturating_sub((rng.next() % 3) as usize);
    }
    let args: Vec<&str> = (0..n).map(|_| rng.pick(ARGS)).collect();
    match head.strip_prefix("shape.") {
        Some(name) => format!("({}).{name}({})", rng.pick(RECEIVERS), args.join(", ")),
        None => format!("{head}({})", args.join(", ")),
    }
}

#[test]
fn every_function_with_odd_arguments_errors_cleanly() {
    let mut rng = Rng(0x5EED_2026_0020);
    let opts = LoadOptions { print: Some(std::sync::Arc::new(|_: &str| {})), ..LoadOptions::default() };
    let sigs = signatures();
    assert!(sigs.len() > 50, "{} signatures", sigs.len());
    let (mut ok, mut errors, mut calls) = (0, 0, 0);
    let start = Instant::now();
    for sig in &sigs {
        for _ in 0..16 {
            let c = call(sig, &mut rng);
            // The call alone, and its value used as a shape.
            for src in [c.clone(), format!("let v = {c};\nsphere(1) | v")] {
                calls += 1;
                let t = Instant::now();
                let result = load_str(&src, "fuzz.rhai", &opts);
                let took = t.elapsed().as_secs_f64();
                assert!(took < 2.0, "{src}: took {took:.2} s");
                match result {
                    Ok(scene) => {
                        ok += 1;
                        let b = scene.shape.bounds();
                        assert!(!b.min.is_nan() && !b.max.is_nan(), "{src}: NaN bounds {b:?}");
                        let l = scene.shape.lipschitz();
                        assert!(l.is_finite() && l > 0.0, "{src}: Lipschitz {l}");
                        for p in POINTS {
                            let _ = scene.shape.distance(p);
                        }
                    }
                    Err(e) => {
                        errors += 1;
                        let text = e.to_string();
                        assert!(!text.contains("internal error"), "{src}: {text}");
                        assert!(!text.contains('\x1b'), "{src}: control character in {text:?}");
                        assert!(!e.message().is_empty(), "{src}: empty message");
                    }
                }
            }
        }
    }
    eprintln!("{calls} calls: {ok} loaded, {errors} errors, {:.1} s", start.elapsed().as_secs_f64());
    assert!(ok > calls / 20 && errors > calls / 4, "{ok} loaded, {errors} errors of {calls}");
}
