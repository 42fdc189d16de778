//! Tiny renders as ASCII art: which pixels see which object, readable in
//! the test source. `o` is the sphere, `#` the box, `.` nothing.

use glam::Vec3;
use spheretrace_core::{cuboid, sphere};
use spheretrace_render::{render, Camera, Projection, RenderOptions, Scene, Settings};

fn ascii(scene: &Scene, width: u32, height: u32) -> String {
    let opts = RenderOptions { width, height, ..RenderOptions::default() };
    let (frame, _) = render(scene, &opts, &|_, _| {}).unwrap();
    let mut s = String::new();
    for j in 0..height {
        for i in 0..width {
            let k = frame.index(i, j);
            s.push(match frame.material[k] {
                m if m == Vec3::ZERO => '.',
                m if m.x > m.z => 'o',
                _ => '#',
            });
        }
        s.push('\n');
    }
    s
}

#[test]
fn sphere_and_box_from_the_front() {
    // Orthographic, 6 × 3 world units over 24 × 12 pixels: 4 pixels a unit.
    // Sphere of radius 1 at x = -1.5, box of half size 0.75 at x = +1.5.
    let scene = Scene {
        shape: sphere(1.0).translate(-1.5, 0.0, 0.0).color(1.0, 0.0, 0.0)
            | cuboid(Vec3::splat(0.75)).translate(1.5, 0.0, 0.0).color(0.0, 0.0, 1.0),
        camera: Camera {
            eye: Vec3::new(0.0, 0.0, 5.0),
            target: Vec3::ZERO,
            up: Vec3::Y,
            projection: Projection::Orthographic { height: 3.0 },
        },
        lights: vec![],
        settings: Settings { epsilon: spheretrace_render::Epsilon::Absolute(1e-5), ..Settings::default() },
    };
    // Sphere: columns 2..10 and rows 2..10 (centre column 6, row 6);
    // box: columns 15..21 and rows 3..9.
    let expect = "\
........................
........................
....oooo................
...oooooo......######...
..oooooooo.....######...
..oooooooo.....######...
..oooooooo.....######...
..oooooooo.....######...
...oooooo......######...
....oooo................
........................
........................
";
    assert_eq!(ascii(&scene, 24, 12), expect);
}
