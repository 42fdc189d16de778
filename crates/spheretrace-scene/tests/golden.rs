//! Golden images of the examples: each `examples/NAME.rhai` is rendered
//! small and compared, with a tolerance, with `tests/golden/NAME.png`.
//!
//! After checking that a change is intended, regenerate the references
//! with `UPDATE_GOLDEN=1 cargo test -p spheretrace-scene --test golden`
//! and look at them. They are never rewritten silently: a missing
//! reference is a failure. On a mismatch the new render is written to the
//! system temporary directory for comparison.
//!
//! The pictures of the README and `examples/README.md` are larger renders
//! of the same scenes, `examples/gallery/NAME.png` ([`GALLERY_W`] ×
//! [`GALLERY_H`], [`GALLERY_SPP`]² samples a pixel), written by
//! `UPDATE_GALLERY=1 cargo test -p spheretrace-scene --test golden gallery`.

use std::path::{Path, PathBuf};

use spheretrace_render::{output, render, RenderOptions};
use spheretrace_scene::{load_file, LoadOptions};

pub const W: u32 = 192;
pub const H: u32 = 128;

/// The size and supersampling of the gallery pictures.
pub const GALLERY_W: u32 = 480;
pub const GALLERY_H: u32 = 320;
pub const GALLERY_SPP: u32 = 3;

/// Mean absolute difference allowed, in 8-bit units per channel.
const MEAN_TOLERANCE: f64 = 1.0;
/// A channel differing by more than this is an outlier...
const OUTLIER_DIFF: u8 = 24;
/// ...and at most this fraction of the pixels may have one.
const MAX_OUTLIER_FRACTION: f64 = 0.005;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn read_png(path: &Path) -> Option<(Vec<u8>, u32, u32)> {
    let file = std::io::BufReader::new(std::fs::File::open(path).ok()?);
    let mut reader = png::Decoder::new(file).read_info().expect("png header");
    let mut buf = vec![0; reader.output_buffer_size().expect("png size")];
    let info = reader.next_frame(&mut buf).expect("png data");
    assert_eq!((info.color_type, info.bit_depth), (png::ColorType::Rgb, png::BitDepth::Eight), "{path:?}");
    buf.truncate(info.buffer_size());
    Some((buf, info.width, info.height))
}

fn srgb(frame: &spheretrace_render::Frame) -> Vec<u8> {
    frame.color.iter().flat_map(|c| output::srgb8_rgb(*c)).collect()
}

/// The names of `examples/*.rhai`, sorted.
fn example_names() -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(root().join("examples"))
        .unwrap()
        .filter_map(|e| {
            let p = e.unwrap().path();
            (p.extension()? == "rhai").then(|| p.file_stem().unwrap().to_string_lossy().into_owned())
        })
        .collect();
    names.sort();
    names
}

/// Every example has a gallery picture, large enough to judge; with
/// `UPDATE_GALLERY=1` they are rendered anew.
#[test]
fn gallery_pictures_are_large_and_antialiased() {
    let update = std::env::var_os("UPDATE_GALLERY").is_some_and(|v| v == "1");
    let opts = RenderOptions { width: GALLERY_W, height: GALLERY_H, spp: GALLERY_SPP, ..RenderOptions::default() };
    for name in example_names() {
        let path = root().join(format!("examples/gallery/{name}.png"));
        if update {
            let scene = load_file(&root().join(format!("examples/{name}.rhai")), &LoadOptions::default())
                .unwrap_or_else(|e| panic!("{e}"));
            let (frame, _) = render(&scene, &opts, &|_, _| {}).expect("render");
            std::fs::create_dir_all(path.parent().unwrap()).unwrap();
            output::write_png(&path, &frame).unwrap();
        }
        let (_, w, h) = read_png(&path)
            .unwrap_or_else(|| panic!("{name}: no gallery picture {path:?}; render it with UPDATE_GALLERY=1"));
        assert_eq!((w, h), (GALLERY_W, GALLERY_H), "{name}: the gallery picture has another size");
    }
}

#[test]
fn examples_match_their_golden_images() {
    let update = std::env::var_os("UPDATE_GOLDEN").is_some_and(|v| v == "1");
    let names = example_names();
    let opts = RenderOptions { width: W, height: H, spp: 1, ..RenderOptions::default() };
    let mut failures = Vec::new();
    for name in &names {
        let scene = load_file(&root().join(format!("examples/{name}.rhai")), &LoadOptions::default())
            .unwrap_or_else(|e| panic!("{e}"));
        let (frame, _) = render(&scene, &opts, &|_, _| {}).expect("render");
        let reference = Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("tests/golden/{name}.png"));
        if update {
            std::fs::create_dir_all(reference.parent().unwrap()).unwrap();
            output::write_png(&reference, &frame).unwrap();
            continue;
        }
        let Some((want, w, h)) = read_png(&reference) else {
            failures.push(format!("{name}: no reference {reference:?}; render it with UPDATE_GOLDEN=1 and look at it"));
            continue;
        };
        assert_eq!((w, h), (W, H), "{name}: the reference has another size");
        let got = srgb(&frame);
        let mut total = 0u64;
        let mut outliers = 0usize;
        for (a, b) in got.chunks(3).zip(want.chunks(3)) {
            let d: Vec<u8> = a.iter().zip(b).map(|(x, y)| x.abs_diff(*y)).collect();
            total += d.iter().map(|&x| u64::from(x)).sum::<u64>();
            outliers += usize::from(d.iter().any(|&x| x > OUTLIER_DIFF));
        }
        let mean = total as f64 / got.len() as f64;
        let max_outliers = (MAX_OUTLIER_FRACTION * f64::from(W * H)).ceil() as usize;
        if mean > MEAN_TOLERANCE || outliers > max_outliers {
            let out = std::env::temp_dir().join(format!("spheretrace-scene-golden-{name}.png"));
            let _ = output::write_png(&out, &frame);
            failures.push(format!(
                "{name}: mean difference {mean:.3} (allowed {MEAN_TOLERANCE}), {outliers} outlier pixels (allowed {max_outliers}); new render at {}",
                out.display()
            ));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}
