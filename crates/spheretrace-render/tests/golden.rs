//! Golden images: small renders compared with committed sRGB PNG references
//! in `tests/golden/`, with a tolerance (floating-point details such as
//! `powf` may differ across platforms; real regressions move many pixels).
//!
//! Regenerate the references, after checking that a change is intended,
//! with `UPDATE_GOLDEN=1 cargo test -p spheretrace-render --test golden`.
//! They are never rewritten silently: a missing reference is a failure.
//! On a mismatch the rendered image is written next to the test binary's
//! temporary directory for comparison.

use std::path::{Path, PathBuf};

use glam::Vec3;
use spheretrace_core::{cuboid, plane, sphere, Material};
use spheretrace_render::{
    builtin, render, Background, Camera, Fog, Light, NormalMethod, Projection, RenderOptions, Scene, Settings,
    ShadowMode,
};

const W: u32 = 96;
const H: u32 = 64;

/// Mean absolute difference allowed, in 8-bit units per channel.
const MEAN_TOLERANCE: f64 = 0.5;
/// A channel differing by more than this is an outlier...
const OUTLIER_DIFF: u8 = 24;
/// ...and at most this many pixels may have one.
const MAX_OUTLIERS: usize = 6;

fn srgb8(c: f32) -> u8 {
    let c = c.clamp(0.0, 1.0);
    let s = if c <= 0.003_130_8 { 12.92 * c } else { 1.055 * c.powf(1.0 / 2.4) - 0.055 };
    (s * 255.0 + 0.5) as u8
}

fn encode(color: &[Vec3]) -> Vec<u8> {
    color.iter().flat_map(|c| [srgb8(c.x), srgb8(c.y), srgb8(c.z)]).collect()
}

fn write_png(path: &Path, rgb: &[u8], w: u32, h: u32) {
    let file = std::io::BufWriter::new(std::fs::File::create(path).expect("create png"));
    let mut enc = png::Encoder::new(file, w, h);
    enc.set_color(png::ColorType::Rgb);
    enc.set_depth(png::BitDepth::Eight);
    enc.write_header().and_then(|mut wr| wr.write_image_data(rgb)).expect("write png");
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

fn golden_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests").join("golden")
}

fn check(name: &str, scene: &Scene, spp: u32) {
    let opts = RenderOptions { width: W, height: H, spp, ..RenderOptions::default() };
    let (frame, _) = render(scene, &opts, &|_, _| {}).expect("render");
    let got = encode(&frame.color);
    let path = golden_dir().join(format!("{name}.png"));
    if std::env::var_os("UPDATE_GOLDEN").is_some_and(|v| v == "1") {
        std::fs::create_dir_all(golden_dir()).unwrap();
        write_png(&path, &got, W, H);
        return;
    }
    let Some((want, w, h)) = read_png(&path) else {
        panic!("no reference {path:?}; render it with UPDATE_GOLDEN=1 and look at it before committing");
    };
    assert_eq!((w, h), (W, H), "{name}: reference has another size");
    let mut total = 0u64;
    let mut outliers = 0;
    for (a, b) in got.chunks(3).zip(want.chunks(3)) {
        let d: Vec<u8> = a.iter().zip(b).map(|(x, y)| x.abs_diff(*y)).collect();
        total += d.iter().map(|&x| x as u64).sum::<u64>();
        outliers += d.iter().any(|&x| x > OUTLIER_DIFF) as usize;
    }
    let mean = total as f64 / got.len() as f64;
    if mean > MEAN_TOLERANCE || outliers > MAX_OUTLIERS {
        let out = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("golden-{name}.png"));
        write_png(&out, &got, W, H);
        panic!(
            "{name}: differs from {path:?} (mean abs diff {mean:.3}/255, {outliers} outlier pixels); \
             rendered image written to {out:?}"
        );
    }
}

#[test]
fn golden_spheres() {
    check("spheres", &builtin("spheres").unwrap(), 1);
}

#[test]
fn golden_figure1() {
    check("ball_on_plane", &builtin("ball_on_plane").unwrap(), 1);
}

#[test]
fn golden_csg() {
    check("csg_piece", &builtin("csg_piece").unwrap(), 1);
}

#[test]
fn golden_default_supersampled() {
    check("default-spp2", &builtin("default").unwrap(), 2);
}

/// Hard shadows, tetrahedron normals, an orthographic camera, fog, a solid
/// background and a falling-off point light: the paths the built-in scenes
/// do not take.
#[test]
fn golden_hard_ortho_fog() {
    let shape = plane(Vec3::Y, 0.0).color(0.6, 0.6, 0.6)
        | cuboid(Vec3::new(0.5, 0.8, 0.5)).rotate_y(20.0).translate(-0.8, 0.8, 0.0).color(0.9, 0.5, 0.1)
        | sphere(0.6).translate(0.9, 0.6, 0.4).material(Material {
            shininess: 8.0,
            specular: 0.8,
            ..Material::from_color(Vec3::new(0.2, 0.5, 0.9))
        });
    let scene = Scene {
        shape,
        camera: Camera {
            eye: Vec3::new(4.0, 4.0, 6.0),
            target: Vec3::new(0.0, 0.5, 0.0),
            up: Vec3::Y,
            projection: Projection::Orthographic { height: 4.0 },
        },
        lights: vec![
            Light::Point {
                position: Vec3::new(-2.0, 4.0, 3.0),
                color: Vec3::ONE,
                intensity: 20.0,
                softness: 0.0,
                falloff: true,
            },
            Light::Directional {
                direction: Vec3::new(-1.0, -2.0, 0.5),
                color: Vec3::ONE,
                intensity: 0.3,
                softness: 0.1,
            },
        ],
        settings: Settings {
            shadows: ShadowMode::Hard,
            normal: NormalMethod::Tetrahedron { delta: 1e-3 },
            fog: Some(Fog { color: Vec3::new(0.5, 0.5, 0.55), density: 0.08 }),
            background: Background::Solid(Vec3::new(0.05, 0.05, 0.08)),
            ao: None,
            ..Settings::default()
        },
    };
    check("hard-ortho-fog", &scene, 1);
}

/// The classic soft-shadow estimate and strong AO.
#[test]
fn golden_soft_classic_ao() {
    let mut scene = builtin("ball_on_plane").unwrap();
    scene.settings.shadows = ShadowMode::SoftClassic;
    scene.settings.ao = Some(spheretrace_render::AmbientOcclusion { samples: 6, step: 0.15, strength: 2.0 });
    scene.shape = scene.shape | sphere(0.4).translate(1.3, 0.4, 0.5).color(0.9, 0.9, 0.2);
    check("soft-classic-ao", &scene, 1);
}
