//! The output writers: every AOV in every format read back with an
//! independent reader, sRGB encoding, and atomic writes.

use std::fs;
use std::io::{Cursor, Write};
use std::path::Path;

use glam::Vec3;
use spheretrace_render::output::{
    check_writable, srgb8, srgb_encode, visualize_aov, write_aov, write_atomic, write_beauty, write_png, EncodeError,
    ImageFormat, OutputError,
};
use spheretrace_render::{Aov, Frame};

const W: u32 = 5;
const H: u32 = 3;

/// A small frame with hits everywhere except pixel (0, 0) and the last
/// pixel, with distinct values per pixel so that layout errors show.
fn test_frame() -> Frame {
    let n = (W * H) as usize;
    let miss = |k: usize| k == 0 || k == n - 1;
    let mut f = Frame { width: W, height: H, ..Frame::default() };
    for k in 0..n {
        let x = k as f32;
        f.color.push(Vec3::new(x / n as f32, 0.5, 1.0 - x / n as f32));
        f.steps.push(k as u32 * 3);
        if miss(k) {
            f.depth.push(f32::INFINITY);
            f.normal.push(Vec3::ZERO);
            f.position.push(Vec3::INFINITY);
            f.material.push(Vec3::ZERO);
        } else {
            f.depth.push(1.0 + x);
            f.normal.push(Vec3::new(x, 1.0, -2.0).normalize());
            f.position.push(Vec3::new(x, -x, 0.25 * x));
            f.material.push(Vec3::new(0.1, 0.2 + 0.01 * x, 0.9));
        }
    }
    f
}

fn names_in(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> =
        fs::read_dir(dir).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into()).collect();
    v.sort();
    v
}

fn read_png(path: &Path) -> (u32, u32, png::ColorType, Vec<u8>) {
    let bytes = fs::read(path).unwrap();
    let mut reader = png::Decoder::new(Cursor::new(bytes)).read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size().unwrap()];
    let info = reader.next_frame(&mut buf).unwrap();
    buf.truncate(info.buffer_size());
    (info.width, info.height, info.color_type, buf)
}

/// Bitwise comparison, so that +inf and the exact values must survive.
fn assert_same_f32(got: &[f32], want: &[f32], what: &str) {
    assert_eq!(got.len(), want.len(), "{what}: length");
    for (k, (g, w)) in got.iter().zip(want).enumerate() {
        assert_eq!(g.to_bits(), w.to_bits(), "{what}[{k}]: got {g}, want {w}");
    }
}

#[test]
fn npy_round_trip_every_aov() {
    let dir = tempfile::tempdir().unwrap();
    let frame = test_frame();
    for aov in Aov::ALL {
        let path = dir.path().join(format!("{}.npy", aov.name()));
        write_aov(&path, &frame, aov).unwrap();
        let npy = npyz::NpyFile::new(Cursor::new(fs::read(&path).unwrap())).unwrap();
        let want_shape: Vec<u64> =
            if aov.channels() == 1 { vec![H as u64, W as u64] } else { vec![H as u64, W as u64, 3] };
        assert_eq!(npy.shape(), want_shape.as_slice(), "{aov:?} shape");
        assert_eq!(npy.dtype().descr(), "'<f4'", "{aov:?} dtype");
        assert_eq!(npy.order(), npyz::Order::C, "{aov:?} order");
        let values: Vec<f32> = npy.into_vec().unwrap();
        assert_same_f32(&values, &frame.aov_f32(aov), aov.name());
    }
}

#[test]
fn npy_miss_values() {
    let dir = tempfile::tempdir().unwrap();
    let frame = test_frame();
    let read = |aov: Aov| -> Vec<f32> {
        let path = dir.path().join(format!("{}.npy", aov.name()));
        write_aov(&path, &frame, aov).unwrap();
        npyz::NpyFile::new(fs::read(&path).unwrap().as_slice()).unwrap().into_vec().unwrap()
    };
    let depth = read(Aov::Depth);
    assert_eq!(depth[0], f32::INFINITY);
    assert_eq!(depth[1], 2.0);
    let normal = read(Aov::Normal);
    assert_eq!(&normal[0..3], &[0.0, 0.0, 0.0]);
    // Row 1, column 2 is pixel 7: C order puts it at (1·W + 2)·3.
    let k = (W as usize + 2) * 3;
    let n7 = Vec3::new(7.0, 1.0, -2.0).normalize();
    assert_eq!(&normal[k..k + 3], &n7.to_array());
    let position = read(Aov::Position);
    assert!(position[0..3].iter().all(|v| *v == f32::INFINITY));
    let steps = read(Aov::Steps);
    assert_eq!(steps[4], 12.0);
}

#[test]
fn exr_round_trip_every_aov() {
    use exr::prelude::*;
    let dir = tempfile::tempdir().unwrap();
    let frame = test_frame();
    for aov in Aov::ALL {
        let path = dir.path().join(format!("{}.exr", aov.name()));
        write_aov(&path, &frame, aov).unwrap();
        let image = read()
            .no_deep_data()
            .largest_resolution_level()
            .all_channels()
            .all_layers()
            .all_attributes()
            .from_file(&path)
            .unwrap();
        assert_eq!(image.layer_data.len(), 1);
        let layer = &image.layer_data[0];
        assert_eq!(layer.size, Vec2(W as usize, H as usize), "{aov:?} size");
        let names: Vec<String> = layer.channel_data.list.iter().map(|c| c.name.to_string()).collect();
        let want_names: &[&str] = match aov {
            Aov::Depth => &["Z"],
            Aov::Steps => &["Y"],
            _ => &["B", "G", "R"], // stored sorted by name
        };
        assert_eq!(names, want_names, "{aov:?} channels");
        let all = frame.aov_f32(aov);
        for channel in &layer.channel_data.list {
            let FlatSamples::F32(samples) = &channel.sample_data else { panic!("{aov:?}: not f32") };
            let c = match channel.name.to_string().as_str() {
                "R" | "Y" | "Z" => 0,
                "G" => 1,
                _ => 2,
            };
            let want: Vec<f32> = all.iter().skip(c).step_by(aov.channels()).copied().collect();
            assert_same_f32(samples, &want, &format!("{}.{}", aov.name(), channel.name));
        }
    }
}

#[test]
fn beauty_in_every_format() {
    let dir = tempfile::tempdir().unwrap();
    let frame = test_frame();
    let png_path = dir.path().join("beauty.png");
    write_beauty(&png_path, &frame).unwrap();
    let (w, h, color, data) = read_png(&png_path);
    assert_eq!((w, h, color), (W, H, png::ColorType::Rgb));
    assert_eq!(&data[0..3], &[0, 188, 255]);

    let npy_path = dir.path().join("beauty.npy");
    write_beauty(&npy_path, &frame).unwrap();
    let npy = npyz::NpyFile::new(Cursor::new(fs::read(&npy_path).unwrap())).unwrap();
    assert_eq!(npy.shape(), &[H as u64, W as u64, 3]);
    let values: Vec<f32> = npy.into_vec().unwrap();
    let linear: Vec<f32> = frame.color.iter().flat_map(|c| c.to_array()).collect();
    assert_same_f32(&values, &linear, "beauty");

    let exr_path = dir.path().join("beauty.exr");
    write_beauty(&exr_path, &frame).unwrap();
    let image = exr::prelude::read_first_rgba_layer_from_file(
        &exr_path,
        |res, _| vec![[0.0f32; 4]; res.area()],
        |buf, pos, (r, g, b, a): (f32, f32, f32, f32)| buf[pos.y() * W as usize + pos.x()] = [r, g, b, a],
    )
    .unwrap();
    let pixels = &image.layer_data.channel_data.pixels;
    assert_eq!(pixels.len(), (W * H) as usize);
    assert_eq!(pixels[7], [frame.color[7].x, frame.color[7].y, frame.color[7].z, 1.0]);
}

#[test]
fn png_visualisations() {
    let dir = tempfile::tempdir().unwrap();
    let frame = test_frame();
    let n = (W * H) as usize;
    for aov in Aov::ALL {
        let path = dir.path().join(format!("{}.png", aov.name()));
        write_aov(&path, &frame, aov).unwrap();
        let (w, h, color, data) = read_png(&path);
        assert_eq!((w, h, color), (W, H, png::ColorType::Rgb), "{aov:?}");
        assert_eq!(data, visualize_aov(&frame, aov), "{aov:?}");
        if aov != Aov::Steps {
            assert_eq!(&data[0..3], &[0, 0, 0], "{aov:?}: a miss is black");
        }
    }
    let depth = visualize_aov(&frame, Aov::Depth);
    assert_eq!(&depth[3..6], &[255; 3], "nearest hit is white");
    let far = &depth[(n - 2) * 3..(n - 1) * 3];
    assert!(far[0] > 0 && far[0] < 64 && far[0] == far[1] && far[1] == far[2], "farthest hit is dark grey: {far:?}");
    let normal = visualize_aov(&frame, Aov::Normal);
    let n1 = Vec3::new(1.0, 1.0, -2.0).normalize();
    let want: Vec<u8> = n1.to_array().iter().map(|c| ((0.5 + 0.5 * c) * 255.0).round() as u8).collect();
    assert_eq!(&normal[3..6], want.as_slice());
    let steps = visualize_aov(&frame, Aov::Steps);
    assert_ne!(&steps[0..3], &steps[(n - 1) * 3..], "steps 0 and max differ in colour");
    let material = visualize_aov(&frame, Aov::Material);
    assert_eq!(material[5], srgb8(0.9));
}

#[test]
fn srgb_encoding_known_values() {
    assert_eq!(srgb8(0.0), 0);
    assert_eq!(srgb8(1.0), 255);
    assert_eq!(srgb8(0.5), 188);
    assert_eq!(srgb8(0.18), 118);
    assert_eq!(srgb8(-0.5), 0);
    assert_eq!(srgb8(3.0), 255);
    assert_eq!(srgb8(f32::NAN), 0);
    assert_eq!(srgb8(f32::INFINITY), 255);
    // The linear segment: exactly 12.92·x up to and including 0.0031308.
    let t = 0.003_130_8_f32;
    assert_eq!(srgb_encode(t), 12.92 * t);
    assert_eq!(srgb_encode(0.001), 12.92 * 0.001);
    // ... and the branches meet there, so the function is continuous.
    let above = f32::from_bits(t.to_bits() + 1);
    assert!((srgb_encode(above) - srgb_encode(t)).abs() < 1e-6);
    assert_eq!(srgb8(t), 10);
}

#[test]
fn unsupported_extension_is_an_error_and_writes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let frame = test_frame();
    for name in ["depth.jpg", "depth", "depth.npz"] {
        let path = dir.path().join(name);
        let err = write_aov(&path, &frame, Aov::Depth).unwrap_err();
        assert!(matches!(err, OutputError::UnsupportedFormat { .. }), "{err:?}");
        assert!(err.to_string().contains(name), "{err}");
        let err = write_beauty(&path, &frame).unwrap_err();
        assert!(matches!(err, OutputError::UnsupportedFormat { .. }), "{err:?}");
    }
    assert!(ImageFormat::from_path(Path::new("x.tiff")).is_err());
    assert!(names_in(dir.path()).is_empty());
}

#[test]
fn inconsistent_frame_is_an_error_not_a_panic() {
    let dir = tempfile::tempdir().unwrap();
    let mut frame = test_frame();
    frame.depth.pop();
    let path = dir.path().join("depth.npy");
    let err = write_aov(&path, &frame, Aov::Depth).unwrap_err();
    assert!(matches!(err, OutputError::BadFrame { what: "depth", .. }), "{err:?}");
    // The other buffers are still fine.
    write_aov(&dir.path().join("normal.npy"), &frame, Aov::Normal).unwrap();

    let empty = Frame::default();
    let err = write_png(&dir.path().join("empty.png"), &empty).unwrap_err();
    assert!(matches!(err, OutputError::BadSize { .. }), "{err:?}");
    assert_eq!(names_in(dir.path()), ["normal.npy"]);
}

#[test]
fn failed_write_keeps_the_old_file_and_leaves_no_temp_file() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("out.png");
    fs::write(&path, b"precious").unwrap();
    let err = write_atomic(&path, |w| {
        w.write_all(&[0u8; 100_000])?;
        Err(EncodeError::Io(std::io::Error::other("simulated failure")))
    })
    .unwrap_err();
    assert!(err.to_string().contains("out.png"), "{err}");
    let chain = std::error::Error::source(&err).map(|s| s.to_string()).unwrap_or_default();
    assert!(chain.contains("simulated failure"), "{chain}");
    assert_eq!(fs::read(&path).unwrap(), b"precious");
    assert_eq!(names_in(dir.path()), ["out.png"]);
}

#[test]
fn successful_write_replaces_the_file_and_leaves_no_temp_file() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("out.png");
    fs::write(&path, b"old").unwrap();
    write_png(&path, &test_frame()).unwrap();
    assert_eq!(read_png(&path).0, W);
    write_atomic(&path, |w| Ok(w.write_all(b"new")?)).unwrap();
    assert_eq!(fs::read(&path).unwrap(), b"new");
    assert_eq!(names_in(dir.path()), ["out.png"]);
}

#[cfg(unix)]
#[test]
fn written_files_get_ordinary_permissions() {
    use std::os::unix::fs::PermissionsExt;
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("out.npy");
    write_aov(&path, &test_frame(), Aov::Depth).unwrap();
    let mode = fs::metadata(&path).unwrap().permissions().mode();
    // At least owner read/write; group/other bits follow the umask (the
    // temporary file alone would have been 0600).
    assert_eq!(mode & 0o600, 0o600, "{mode:o}");
}

#[test]
fn missing_directory_and_directory_targets() {
    let dir = tempfile::tempdir().unwrap();
    let frame = test_frame();
    let missing = dir.path().join("no/such/dir/out.png");
    let err = write_png(&missing, &frame).unwrap_err();
    assert!(matches!(err, OutputError::NoDirectory { .. }), "{err:?}");
    assert!(err.to_string().contains("does not exist"), "{err}");
    assert!(matches!(check_writable(&missing), Err(OutputError::NoDirectory { .. })));

    let sub = dir.path().join("sub.png");
    fs::create_dir(&sub).unwrap();
    assert!(matches!(check_writable(&sub), Err(OutputError::IsDirectory { .. })));
    // Renaming a file over a directory fails; the directory survives and
    // no temporary file is left.
    assert!(write_png(&sub, &frame).is_err());
    assert!(sub.is_dir());
    assert_eq!(names_in(dir.path()), ["sub.png"]);

    let ok = dir.path().join("ok.png");
    check_writable(&ok).unwrap();
    assert_eq!(names_in(dir.path()), ["sub.png"], "the probe leaves nothing behind");
}
