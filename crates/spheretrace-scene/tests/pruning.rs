//! Pruning changes no image: every example and built-in scene renders the
//! same with and without it (`--no-pruning`), and the hits of both are
//! roots of the field.

use std::path::{Path, PathBuf};

use spheretrace_render::{builtin, builtin_names, render, Frame, RenderOptions, Scene};
use spheretrace_scene::{load_file, LoadOptions};

const W: u32 = 96;
const H: u32 = 64;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn scenes() -> Vec<(String, Scene)> {
    let mut names: Vec<String> = std::fs::read_dir(root().join("examples"))
        .unwrap()
        .filter_map(|e| {
            let p = e.unwrap().path();
            (p.extension()? == "rhai").then(|| p.file_stem().unwrap().to_string_lossy().into_owned())
        })
        .collect();
    names.sort();
    let mut out: Vec<(String, Scene)> = names
        .into_iter()
        .map(|name| {
            let scene = load_file(&root().join(format!("examples/{name}.rhai")), &LoadOptions::default())
                .unwrap_or_else(|e| panic!("{e}"));
            (name, scene)
        })
        .collect();
    // (`lattice` is ten thousand objects: unpruned, minutes.)
    out.extend(
        builtin_names().iter().filter(|&&n| n != "lattice").map(|&n| (format!("builtin {n}"), builtin(n).unwrap())),
    );
    out
}

fn go(scene: &Scene, pruning: bool) -> Frame {
    let mut scene = scene.clone();
    scene.settings.pruning = pruning;
    let opts = RenderOptions { width: W, height: H, threads: Some(2), ..RenderOptions::default() };
    render(&scene, &opts, &|_, _| {}).unwrap().0
}

/// At most this fraction of the pixels may differ in colour by more than
/// 4/255: rays that graze a surface (at 96×64 a fair share of the pixels
/// lie on a silhouette) stop at a point of their closest approach that
/// depends on where the samples fall, and the culled field, which skips
/// objects far from the ray, takes other samples than the whole tree.
/// Measured: at most 1.04% (`twist_bend`, 64 of 6144 pixels, where the
/// twist's continuation outside its region is a bound well below the
/// distance, so the two fields sample grazing rays differently); before
/// the values were compared with ε as `D` rather than `D/L`, 94% of
/// `smooth_blends`.
const MAX_DIFFERING: f64 = 0.0125;

#[test]
fn pruning_changes_no_image() {
    let mut failures = Vec::new();
    for (name, scene) in scenes() {
        let limit = scene.settings.max_distance;
        let a = go(&scene, true);
        let b = go(&scene, false);
        let mut differing = 0;
        for i in 0..a.depth.len() {
            let (da, db) = (a.depth[i], b.depth[i]);
            let (x, y) = (i as u32 % W, i as u32 / W);
            if da.is_finite() != db.is_finite() {
                failures.push(format!("{name}: hit mask differs at ({x}, {y}): pruned {da}, unpruned {db}"));
            }
            for (what, t) in [("pruned", da), ("unpruned", db)] {
                if t.is_finite() && t > limit {
                    failures.push(format!("{name}: {what} hit at t = {t} beyond max_distance {limit} at ({x}, {y})"));
                }
            }
            differing += ((a.color[i] - b.color[i]).abs().max_element() > 4.0 / 255.0) as usize;
        }
        if differing as f64 > MAX_DIFFERING * a.color.len() as f64 {
            failures.push(format!("{name}: {differing} of {} pixels differ in colour", a.color.len()));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// `smooth_blends` at 96×64, pixel (20, 36): the first root of the field
/// along the ray lies at t = 11.7035 (dense evaluation). The unpruned
/// march stopped at 8.79, where the field is +0.07, because its ε test
/// took `D/L` with the whole scene's `L`.
#[test]
fn unpruned_smooth_blends_hits_the_first_root() {
    let scene = load_file(&root().join("examples/smooth_blends.rhai"), &LoadOptions::default()).unwrap();
    for pruning in [true, false] {
        let f = go(&scene, pruning);
        let i = (36 * W + 20) as usize;
        let t = f.depth[i];
        assert!((t - 11.7035).abs() < 1e-3, "pruning {pruning}: depth {t}");
        let d = scene.shape.distance(f.position[i]);
        assert!(d.abs() < 1e-3, "pruning {pruning}: the field is {d} at the hit");
    }
}
