//! Writing a [`Frame`] to files: the beauty image and the AOVs.
//!
//! The file format follows the extension of the target path
//! ([`ImageFormat::from_path`]):
//!
//! | extension | beauty (colour)               | AOV                                          |
//! |-----------|-------------------------------|----------------------------------------------|
//! | `.png`    | 8-bit sRGB                    | an 8-bit visualisation (see below)           |
//! | `.npy`    | float32 H×W×3, linear RGB     | float32, H×W (depth, steps) or H×W×3         |
//! | `.exr`    | float32 `R`,`G`,`B`, linear   | float32, one channel or `R`,`G`,`B`          |
//!
//! **NPY** arrays are little-endian `<f4`, C order (row 0 is the top row,
//! then columns, then channels), exactly the values of
//! [`Frame::aov_f32`]: a miss is `+inf` in depth and position and `0` in
//! normal and material.
//!
//! **EXR** files are single-part, scanline, ZIP-compressed (lossless)
//! float32 images. Depth is one channel named `Z` (the OpenEXR convention
//! for depth), steps one channel named `Y`. Three-channel AOVs (normal,
//! position, material) use channels `R`, `G`, `B` holding x, y, z (or r,
//! g, b), so that every EXR viewer displays them.
//!
//! **PNG** visualisations of the AOVs (for looking at, not for data):
//! - depth: grey by inverse depth (disparity), `0.15 + 0.85·(1/t − 1/far)
//!   / (1/near − 1/far)` in display space, where near is the nearest hit
//!   (white) and far the farthest (dark grey, 38/255); misses black. The
//!   inverse keeps contrast on near objects in front of a far ground.
//! - normal: `0.5 + 0.5·n` per channel, stored directly (not sRGB-encoded,
//!   as normal maps are); misses (n = 0) black.
//! - steps: the viridis colour map (dark purple → teal → yellow) of
//!   `steps / max_steps`, where `max_steps` is the largest step count in the
//!   frame; piecewise linear through nine viridis samples. Images at least
//!   [`STEPS_BAR_MIN_WIDTH`] wide get a colour bar below the heatmap with
//!   the step scale (ticks labelled in steps), so the PNG is
//!   [`steps_bar_height`] rows taller than the frame
//!   ([`visualize_steps_with_bar`]).
//! - position: each axis scaled to 0..1 between the 1st and 99th
//!   percentiles of the hit positions on that axis (so that a far ground
//!   plane does not flatten everything else), clamped, stored directly;
//!   misses black.
//! - material: the albedo, sRGB-encoded; misses black.
//!
//! Every file is written **atomically** through
//! [`spheretrace_files::output`]: into a temporary file in the target's
//! folder, flushed and synced, then renamed over the target, keeping an
//! existing target's permissions. A failure at any point removes the
//! temporary file and leaves an existing target untouched
//! ([`write_atomic`]). The `stage_*` functions stop before the rename, so
//! that a run with several outputs renames them only once all are written
//! ([`commit`]): all or nothing.

use std::fs::File;
use std::io::{self, BufWriter};
use std::path::{Path, PathBuf};

use spheretrace_files::output;
pub use spheretrace_files::output::Staged;

use glam::Vec3;

use crate::frame::{Aov, Frame};

/// A file format, chosen by the file extension.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum ImageFormat {
    /// `.png`: 8-bit RGB (sRGB colour, or an AOV visualisation).
    Png,
    /// `.npy`: NumPy float32 array.
    Npy,
    /// `.exr`: OpenEXR float32 channels.
    Exr,
}

impl ImageFormat {
    /// Every supported format, in the order listed in messages.
    pub const ALL: [ImageFormat; 3] = [ImageFormat::Png, ImageFormat::Exr, ImageFormat::Npy];

    /// The extension without the dot, lower case.
    pub fn extension(self) -> &'static str {
        match self {
            ImageFormat::Png => "png",
            ImageFormat::Npy => "npy",
            ImageFormat::Exr => "exr",
        }
    }

    /// The format for `ext` (without the dot, case-insensitive).
    pub fn from_extension(ext: &str) -> Option<ImageFormat> {
        ImageFormat::ALL.into_iter().find(|f| f.extension().eq_ignore_ascii_case(ext))
    }

    /// The format of `path`, from its extension; an error names the
    /// extension and the supported ones.
    pub fn from_path(path: &Path) -> Result<ImageFormat, OutputError> {
        let ext = path.extension().map(|e| e.to_string_lossy().into_owned());
        ext.as_deref().and_then(ImageFormat::from_extension).ok_or_else(|| OutputError::UnsupportedFormat {
            path: path.to_path_buf(),
            ext: match ext {
                Some(e) => format!("'.{e}'"),
                None => "(none)".to_string(),
            },
        })
    }
}

/// Why a file could not be written. Every variant names the target path;
/// the underlying cause, if any, is the error's `source()`.
#[derive(Debug, thiserror::Error)]
pub enum OutputError {
    #[error("{}: unsupported file extension {ext} (supported: .png, .exr, .npy)", path.display())]
    UnsupportedFormat { path: PathBuf, ext: String },
    #[error("cannot write {}: the output directory {} does not exist", path.display(), dir.display())]
    NoDirectory { path: PathBuf, dir: PathBuf },
    #[error("cannot write {}: it is a directory", path.display())]
    IsDirectory { path: PathBuf },
    #[error("cannot write {}: invalid image size {width}x{height}", path.display())]
    BadSize { path: PathBuf, width: u32, height: u32 },
    #[error("cannot write {}: the frame's {what} buffer has {len} values, expected {expected}", path.display())]
    BadFrame { path: PathBuf, what: &'static str, len: usize, expected: usize },
    /// The render left the channel out (`RenderOptions::channels`).
    #[error("cannot write {}: the frame has no {what} channel (the render was not asked for it)", path.display())]
    MissingChannel { path: PathBuf, what: &'static str },
    #[error("cannot write {}", path.display())]
    Write {
        path: PathBuf,
        #[source]
        source: EncodeError,
    },
}

/// A failure while encoding into, or creating, a file; wrapped with the
/// path by [`OutputError::Write`].
#[derive(Debug, thiserror::Error)]
pub enum EncodeError {
    #[error(transparent)]
    Io(#[from] io::Error),
    #[error("PNG encoder")]
    Png(#[source] png::EncodingError),
    #[error("EXR encoder")]
    Exr(#[source] exr::error::Error),
}

impl From<png::EncodingError> for EncodeError {
    fn from(e: png::EncodingError) -> Self {
        match e {
            png::EncodingError::IoError(io) => EncodeError::Io(io),
            other => EncodeError::Png(other),
        }
    }
}

impl From<exr::error::Error> for EncodeError {
    fn from(e: exr::error::Error) -> Self {
        match e {
            exr::error::Error::Io(io) => EncodeError::Io(io),
            other => EncodeError::Exr(other),
        }
    }
}

// ---------------------------------------------------------------------------
// sRGB

/// The sRGB transfer function (IEC 61966-2-1) of a linear value in 0..=1:
/// `12.92·x` for `x ≤ 0.0031308`, else `1.055·x^(1/2.4) − 0.055`.
/// Values outside 0..=1 are clamped; NaN gives 0.
pub fn srgb_encode(linear: f32) -> f32 {
    if linear.is_nan() {
        return 0.0;
    }
    let x = linear.clamp(0.0, 1.0);
    if x <= 0.003_130_8 {
        12.92 * x
    } else {
        1.055 * x.powf(1.0 / 2.4) - 0.055
    }
}

/// A linear value to an 8-bit sRGB code: [`srgb_encode`], then round to
/// nearest (0 → 0, 0.5 → 188, 1 → 255).
pub fn srgb8(linear: f32) -> u8 {
    unit_to_u8(srgb_encode(linear))
}

/// A linear colour to 8-bit sRGB.
pub fn srgb8_rgb(linear: Vec3) -> [u8; 3] {
    [srgb8(linear.x), srgb8(linear.y), srgb8(linear.z)]
}

/// A display-space value in 0..=1 to 8 bits (clamped, rounded; NaN → 0).
fn unit_to_u8(v: f32) -> u8 {
    if v.is_nan() {
        0
    } else {
        (v.clamp(0.0, 1.0) * 255.0).round() as u8
    }
}

// ---------------------------------------------------------------------------
// Visualisations

/// Nine samples of matplotlib's viridis colour map, 8-bit sRGB, at
/// t = 0, 1/8, …, 1.
const VIRIDIS: [[u8; 3]; 9] = [
    [68, 1, 84],
    [71, 45, 123],
    [59, 82, 139],
    [44, 114, 142],
    [33, 145, 140],
    [40, 174, 128],
    [94, 201, 98],
    [173, 220, 48],
    [253, 231, 37],
];

/// The viridis colour map at `t` (clamped to 0..=1; NaN → 0), 8-bit sRGB.
pub fn viridis(t: f32) -> [u8; 3] {
    let t = if t.is_nan() { 0.0 } else { t.clamp(0.0, 1.0) };
    let x = t * (VIRIDIS.len() - 1) as f32;
    let i = (x.floor() as usize).min(VIRIDIS.len() - 2);
    let f = x - i as f32;
    let (a, b) = (VIRIDIS[i], VIRIDIS[i + 1]);
    std::array::from_fn(|c| (a[c] as f32 + (b[c] as f32 - a[c] as f32) * f).round() as u8)
}

/// The 8-bit RGB visualisation of `aov` written by the PNG writer
/// (documented in the module docs), row-major, 3 bytes a pixel. The
/// frame's buffers must have `width × height` entries.
pub fn visualize_aov(frame: &Frame, aov: Aov) -> Vec<u8> {
    let mut out = Vec::with_capacity(frame.color.len() * 3);
    match aov {
        Aov::Depth => {
            // Depth 0 (a ray starting on a surface) would make 1/t infinite.
            let inv = |t: f32| 1.0 / t.max(1e-6);
            let (near, far) = finite_range(frame.depth.iter().copied());
            for &t in &frame.depth {
                let g = if t.is_finite() {
                    let s = if far > near { (inv(t) - inv(far)) / (inv(near) - inv(far)) } else { 1.0 };
                    unit_to_u8(0.15 + 0.85 * s)
                } else {
                    0
                };
                out.extend([g; 3]);
            }
        }
        Aov::Normal => {
            for n in &frame.normal {
                if *n == Vec3::ZERO || !n.is_finite() {
                    out.extend([0; 3]);
                } else {
                    out.extend(n.to_array().map(|c| unit_to_u8(0.5 + 0.5 * c)));
                }
            }
        }
        Aov::Steps => {
            let max = frame.steps.iter().copied().max().unwrap_or(0);
            for &s in &frame.steps {
                let t = if max > 0 { s as f32 / max as f32 } else { 0.0 };
                out.extend(viridis(t));
            }
        }
        Aov::Position => {
            let ranges: [(f32, f32); 3] = std::array::from_fn(|axis| {
                let mut v: Vec<f32> = frame.position.iter().filter(|p| p.is_finite()).map(|p| p[axis]).collect();
                (percentile(&mut v, 0.01), percentile(&mut v, 0.99))
            });
            for p in &frame.position {
                if !p.is_finite() {
                    out.extend([0; 3]);
                    continue;
                }
                out.extend(std::array::from_fn::<u8, 3, _>(|axis| {
                    let (lo, hi) = ranges[axis];
                    unit_to_u8(if hi > lo { (p[axis] - lo) / (hi - lo) } else { 0.5 })
                }));
            }
        }
        Aov::Material => {
            for m in &frame.material {
                out.extend(srgb8_rgb(*m));
            }
        }
    }
    out
}

/// The narrowest steps heatmap that gets a colour bar: below this there is
/// no room for the tick labels.
pub const STEPS_BAR_MIN_WIDTH: u32 = 64;

/// The rows added below a steps heatmap `width` pixels wide for its colour
/// bar: 0 below [`STEPS_BAR_MIN_WIDTH`]; the bar and its labels are drawn
/// at twice the size from 480 pixels on.
pub fn steps_bar_height(width: u32) -> u32 {
    match width {
        w if w < STEPS_BAR_MIN_WIDTH => 0,
        w if w < 480 => STEPS_BAR_ROWS,
        _ => 2 * STEPS_BAR_ROWS,
    }
}

/// Rows of the colour bar strip at scale 1: 4 margin, 8 bar, 3 tick, 7
/// label, 4 margin.
const STEPS_BAR_ROWS: u32 = 26;
/// Background of the colour bar strip.
const BAR_BACKGROUND: [u8; 3] = [24, 24, 28];
/// Ticks and labels of the colour bar.
const BAR_INK: [u8; 3] = [230, 230, 230];

/// The steps heatmap ([`visualize_aov`] of [`Aov::Steps`]) with its colour
/// bar below: `(width, height, rgb)`, height being the frame's plus
/// [`steps_bar_height`]. The bar runs from 0 steps (left) to the frame's
/// largest step count (right) in the same colours as the heatmap, with
/// ticks at round step counts labelled in steps.
pub fn visualize_steps_with_bar(frame: &Frame) -> (u32, u32, Vec<u8>) {
    let (w, h) = (frame.width, frame.height);
    let mut rgb = visualize_aov(frame, Aov::Steps);
    let bar = steps_bar_height(w);
    if bar == 0 {
        return (w, h, rgb);
    }
    let scale = bar / STEPS_BAR_ROWS;
    let max = frame.steps.iter().copied().max().unwrap_or(0);
    let strip = (w * bar) as usize;
    rgb.reserve(strip * 3);
    for _ in 0..strip {
        rgb.extend(BAR_BACKGROUND);
    }
    let mut put = |x: u32, y: u32, c: [u8; 3]| {
        if x < w && y < h + bar {
            let i = ((y * w + x) * 3) as usize;
            rgb[i..i + 3].copy_from_slice(&c);
        }
    };
    // The gradient: pixel column x of the bar shows step count
    // x0..=x1 mapped linearly onto 0..=max.
    let margin = 8 * scale;
    let (x0, x1) = (margin, w - 1 - margin);
    let top = h + 4 * scale;
    for x in x0..=x1 {
        let t = (x - x0) as f32 / (x1 - x0) as f32;
        for y in top..top + 8 * scale {
            put(x, y, viridis(t));
        }
    }
    // Ticks at multiples of a round step, as many as the labels allow.
    let label_width = |v: u32| crate::font::text_size(&v.to_string()).0 * scale;
    let room = (x1 - x0) as f32 / (label_width(max.max(1)) + 6 * scale) as f32;
    let step = nice_step(max.max(1) as f32 / room.max(1.0)).max(1.0) as u32;
    let tick_x = |v: u32| x0 + ((x1 - x0) as f32 * v as f32 / max.max(1) as f32).round() as u32;
    let mut ticks: Vec<u32> = (0..=max).step_by(step as usize).collect();
    // The largest count is always labelled; drop a round tick too close to it.
    if ticks.last() != Some(&max) {
        if let Some(&last) = ticks.last() {
            if tick_x(max) - tick_x(last) < label_width(max) + label_width(last) / 2 + 4 * scale {
                ticks.pop();
            }
        }
        ticks.push(max);
    }
    for v in ticks {
        let x = tick_x(v);
        for y in top + 8 * scale..top + 11 * scale {
            for dx in 0..scale {
                put(x + dx, y, BAR_INK);
            }
        }
        let text = v.to_string();
        let lw = label_width(v);
        let lx = x.saturating_sub(lw / 2).clamp(x0.saturating_sub(margin / 2), w.saturating_sub(lw + margin / 2));
        let ly = top + 12 * scale;
        crate::font::for_each_pixel(&text, |gx, gy| {
            for sy in 0..scale {
                for sx in 0..scale {
                    put(lx + gx * scale + sx, ly + gy * scale + sy, BAR_INK);
                }
            }
        });
    }
    (w, h + bar, rgb)
}

/// The smallest of 1, 2 or 5 times a power of ten that is at least `x`.
fn nice_step(x: f32) -> f32 {
    let p = 10f32.powf(x.max(1e-6).log10().floor());
    [1.0, 2.0, 5.0, 10.0].into_iter().map(|m| m * p).find(|s| *s >= x).unwrap_or(10.0 * p)
}

/// The `p`-quantile (0..=1, nearest rank) of `values`, which it reorders;
/// 0 for no values.
fn percentile(values: &mut [f32], p: f32) -> f32 {
    if values.is_empty() {
        return 0.0;
    }
    let k = ((values.len() - 1) as f32 * p).round() as usize;
    *values.select_nth_unstable_by(k, f32::total_cmp).1
}

/// The smallest and largest finite value (`(inf, -inf)` if none).
fn finite_range(values: impl Iterator<Item = f32>) -> (f32, f32) {
    values.filter(|v| v.is_finite()).fold((f32::INFINITY, f32::NEG_INFINITY), |(lo, hi), v| (lo.min(v), hi.max(v)))
}

// ---------------------------------------------------------------------------
// Writers

/// Writes the beauty image (the frame's colour) to `path` in the format of
/// its extension: `.png` 8-bit sRGB, `.exr` / `.npy` linear float32 RGB.
pub fn write_beauty(path: &Path, frame: &Frame) -> Result<(), OutputError> {
    commit(vec![stage_beauty(path, frame)?])
}

/// [`write_beauty`] up to the rename (see [`commit`]).
pub fn stage_beauty(path: &Path, frame: &Frame) -> Result<Staged, OutputError> {
    match ImageFormat::from_path(path)? {
        ImageFormat::Png => stage_png(path, frame),
        format => {
            let (w, h) = check_frame(path, frame, "color", frame.color.len())?;
            let data: Vec<f32> = frame.color.iter().flat_map(|c| c.to_array()).collect();
            match format {
                ImageFormat::Npy => stage_npy(path, w, h, 3, &data),
                _ => stage_exr(path, w, h, &data, &["R", "G", "B"]),
            }
        }
    }
}

/// Writes the frame's colour, sRGB-encoded, as an 8-bit RGB PNG (whatever
/// the extension of `path`).
pub fn write_png(path: &Path, frame: &Frame) -> Result<(), OutputError> {
    commit(vec![stage_png(path, frame)?])
}

fn stage_png(path: &Path, frame: &Frame) -> Result<Staged, OutputError> {
    let (w, h) = check_frame(path, frame, "color", frame.color.len())?;
    let rgb: Vec<u8> = frame.color.iter().flat_map(|c| srgb8_rgb(*c)).collect();
    stage_rgb8_png(path, w, h, &rgb)
}

/// Writes one AOV to `path` in the format of its extension (see the module
/// docs for the layout of each).
pub fn write_aov(path: &Path, frame: &Frame, aov: Aov) -> Result<(), OutputError> {
    commit(vec![stage_aov(path, frame, aov)?])
}

/// [`write_aov`] up to the rename (see [`commit`]).
pub fn stage_aov(path: &Path, frame: &Frame, aov: Aov) -> Result<Staged, OutputError> {
    let format = ImageFormat::from_path(path)?;
    let len = match aov {
        Aov::Depth => frame.depth.len(),
        Aov::Normal => frame.normal.len(),
        Aov::Steps => frame.steps.len(),
        Aov::Position => frame.position.len(),
        Aov::Material => frame.material.len(),
    };
    let (w, h) = check_frame(path, frame, aov.name(), len)?;
    match format {
        ImageFormat::Png if aov == Aov::Steps => {
            let (w, h, rgb) = visualize_steps_with_bar(frame);
            stage_rgb8_png(path, w as usize, h as usize, &rgb)
        }
        ImageFormat::Png => stage_rgb8_png(path, w, h, &visualize_aov(frame, aov)),
        ImageFormat::Npy => stage_npy(path, w, h, aov.channels(), &frame.aov_f32(aov)),
        ImageFormat::Exr => {
            let names: &[&str] = match aov {
                Aov::Depth => &["Z"],
                Aov::Steps => &["Y"],
                Aov::Normal | Aov::Position | Aov::Material => &["R", "G", "B"],
            };
            stage_exr(path, w, h, &frame.aov_f32(aov), names)
        }
    }
}

/// Checks that the image size is valid and that a buffer of `len` values
/// (named `what`) matches it; returns the size as `usize`s.
fn check_frame(path: &Path, frame: &Frame, what: &'static str, len: usize) -> Result<(usize, usize), OutputError> {
    let (w, h) = (frame.width as usize, frame.height as usize);
    let bad_size = || OutputError::BadSize { path: path.to_path_buf(), width: frame.width, height: frame.height };
    // PNG stores sizes as 31-bit integers; EXR as i32 coordinates.
    if w == 0 || h == 0 || frame.width > i32::MAX as u32 || frame.height > i32::MAX as u32 {
        return Err(bad_size());
    }
    let expected = w.checked_mul(h).filter(|n| n.checked_mul(3 * 4).is_some()).ok_or_else(bad_size)?;
    if len == 0 {
        return Err(OutputError::MissingChannel { path: path.to_path_buf(), what });
    }
    if len != expected {
        return Err(OutputError::BadFrame { path: path.to_path_buf(), what, len, expected });
    }
    Ok((w, h))
}

fn stage_rgb8_png(path: &Path, w: usize, h: usize, rgb: &[u8]) -> Result<Staged, OutputError> {
    stage_file(path, |out| {
        let mut encoder = png::Encoder::new(out, w as u32, h as u32);
        encoder.set_color(png::ColorType::Rgb);
        encoder.set_depth(png::BitDepth::Eight);
        encoder.set_source_srgb(png::SrgbRenderingIntent::Perceptual);
        let mut writer = encoder.write_header()?;
        writer.write_image_data(rgb)?;
        writer.finish()?;
        Ok(())
    })
}

/// Writes an H×W (one channel) or H×W×C float32 array, `data` row-major
/// with interleaved channels.
fn stage_npy(path: &Path, w: usize, h: usize, channels: usize, data: &[f32]) -> Result<Staged, OutputError> {
    debug_assert_eq!(data.len(), w * h * channels);
    stage_file(path, |out| {
        use npyz::WriterBuilder;
        let mut shape = vec![h as u64, w as u64];
        if channels > 1 {
            shape.push(channels as u64);
        }
        let mut writer = npyz::WriteOptions::<f32>::new().default_dtype().shape(&shape).writer(out).begin_nd()?;
        writer.extend(data.iter().copied())?;
        writer.finish()?;
        Ok(())
    })
}

/// Writes one float32 channel per name; `data` is row-major with the
/// channels interleaved in the order of `names`.
fn stage_exr(path: &Path, w: usize, h: usize, data: &[f32], names: &[&str]) -> Result<Staged, OutputError> {
    use exr::prelude::*;
    let channels = names.len();
    debug_assert_eq!(data.len(), w * h * channels);
    let list: SmallVec<[AnyChannel<FlatSamples>; 4]> = names
        .iter()
        .enumerate()
        .map(|(c, name)| {
            let samples = data.iter().skip(c).step_by(channels).copied().collect();
            AnyChannel::new(*name, FlatSamples::F32(samples))
        })
        .collect();
    let layer = Layer::new((w, h), LayerAttributes::default(), Encoding::SMALL_LOSSLESS, AnyChannels::sort(list));
    let image = Image::from_layer(layer);
    stage_file(path, |out| {
        image.write().to_buffered(out)?;
        Ok(())
    })
}

/// Checks, without writing anything that remains, that a file can be
/// written at `path`: its directory exists and accepts new files, and
/// `path` is not a directory. Meant to run before a long render.
pub fn check_writable(path: &Path) -> Result<(), OutputError> {
    let dir = output::parent_dir(path);
    if !dir.is_dir() {
        return Err(OutputError::NoDirectory { path: path.to_path_buf(), dir: dir.to_path_buf() });
    }
    if path.is_dir() {
        return Err(OutputError::IsDirectory { path: path.to_path_buf() });
    }
    // The only reliable test of permissions (ACLs, read-only mounts) is to
    // try; the probe is deleted when dropped. Staging also removes stale
    // temporaries of `path` left by killed runs.
    stage_file(path, |_| Ok(())).map(drop)
}

/// Writes a file atomically: `write` fills a temporary file in the
/// directory of `path` (through a buffer), which is then flushed, synced
/// and renamed over `path`. If `write` or any later step fails, the
/// temporary file is removed and an existing file at `path` is left as it
/// was; no partially written file is ever visible at `path`.
pub fn write_atomic<F>(path: &Path, write: F) -> Result<(), OutputError>
where
    F: FnOnce(&mut BufWriter<&File>) -> Result<(), EncodeError>,
{
    commit(vec![stage_file(path, write)?])
}

/// [`write_atomic`] up to the rename: the file is complete in its
/// temporary, waiting for [`commit`].
pub fn stage_file<F>(path: &Path, write: F) -> Result<Staged, OutputError>
where
    F: FnOnce(&mut BufWriter<&File>) -> Result<(), EncodeError>,
{
    let dir = output::parent_dir(path);
    if !dir.is_dir() {
        return Err(OutputError::NoDirectory { path: path.to_path_buf(), dir: dir.to_path_buf() });
    }
    output::stage(path, write).map_err(|source| OutputError::Write { path: path.to_path_buf(), source })
}

/// Renames staged files over their targets, all of them once all are
/// written (see [`spheretrace_files::output::commit`]). Dropping staged
/// files instead removes them and leaves every target as it was.
pub fn commit(staged: Vec<Staged>) -> Result<(), OutputError> {
    output::commit(staged).map_err(|(path, e)| OutputError::Write { path, source: e.into() })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn srgb_known_values() {
        assert_eq!(srgb8(0.0), 0);
        assert_eq!(srgb8(1.0), 255);
        assert_eq!(srgb8(0.5), 188);
        assert_eq!(srgb8(-1.0), 0);
        assert_eq!(srgb8(7.0), 255);
        assert_eq!(srgb8(f32::NAN), 0);
        // The two branches meet at the threshold.
        let t = 0.003_130_8_f32;
        let curve = 1.055 * t.powf(1.0 / 2.4) - 0.055;
        assert!((srgb_encode(t) - curve).abs() < 1e-6);
    }

    #[test]
    fn viridis_ends() {
        assert_eq!(viridis(0.0), VIRIDIS[0]);
        assert_eq!(viridis(1.0), VIRIDIS[8]);
        assert_eq!(viridis(0.5), VIRIDIS[4]);
        assert_eq!(viridis(f32::NAN), VIRIDIS[0]);
        assert_eq!(viridis(2.0), VIRIDIS[8]);
    }

    fn steps_frame(w: u32, h: u32, steps: impl Fn(usize) -> u32) -> Frame {
        let n = (w * h) as usize;
        Frame {
            width: w,
            height: h,
            color: vec![Vec3::ZERO; n],
            depth: vec![f32::INFINITY; n],
            normal: vec![Vec3::ZERO; n],
            steps: (0..n).map(steps).collect(),
            position: vec![Vec3::INFINITY; n],
            material: vec![Vec3::ZERO; n],
        }
    }

    #[test]
    fn steps_colour_bar() {
        let (w, h) = (200u32, 20u32);
        let frame = steps_frame(w, h, |i| (i % w as usize) as u32);
        let (bw, bh, rgb) = visualize_steps_with_bar(&frame);
        assert_eq!((bw, bh), (w, h + steps_bar_height(w)));
        assert_eq!(rgb.len(), (bw * bh * 3) as usize);
        assert_eq!(&rgb[..(w * h * 3) as usize], visualize_aov(&frame, Aov::Steps).as_slice());
        // The middle row of the bar is the viridis ramp from 0 to max.
        let y = h + 8;
        let px = |x: u32| &rgb[((y * w + x) * 3) as usize..((y * w + x) * 3 + 3) as usize];
        assert_eq!(px(8), viridis(0.0));
        assert_eq!(px(w - 9), viridis(1.0));
        assert_eq!(px(w / 2), viridis((w / 2 - 8) as f32 / (w - 17) as f32));
        // Labels are drawn in the label row.
        let label_row = (h + 16..h + 23).any(|y| (0..w).any(|x| rgb[((y * w + x) * 3) as usize] == BAR_INK[0]));
        assert!(label_row);
        // Narrow images are left as they were.
        let narrow = steps_frame(32, 8, |_| 1);
        assert_eq!(visualize_steps_with_bar(&narrow).1, 8);
        assert_eq!(nice_step(3.0), 5.0);
        assert_eq!(nice_step(12.0), 20.0);
        assert_eq!(nice_step(1.0), 1.0);
    }

    #[test]
    fn formats_from_extension() {
        assert_eq!(ImageFormat::from_path(Path::new("a/b.PNG")).unwrap(), ImageFormat::Png);
        assert_eq!(ImageFormat::from_path(Path::new("b.npy")).unwrap(), ImageFormat::Npy);
        assert_eq!(ImageFormat::from_path(Path::new("b.exr")).unwrap(), ImageFormat::Exr);
        let err = ImageFormat::from_path(Path::new("b.jpg")).unwrap_err().to_string();
        assert!(err.contains("b.jpg") && err.contains("'.jpg'"), "{err}");
        assert!(ImageFormat::from_path(Path::new("noext")).is_err());
    }
}
