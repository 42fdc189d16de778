//! Built-in scenes, by name: [`builtin`] and [`builtin_names`].
//!
//! | name      | contents |
//! |-----------|----------|
//! | `default` | a sphere, a rounded box, a smooth blob, a CSG piece, a capsule, a torus and a mirror ball on a ground plane; soft shadows, AO, a reflection and fog; looks right at 1280×720 |
//! | `spheres` | a sphere of radius 1 and a box beside it |
//! | `ball_on_plane` | a sphere above a ground plane, like Figure 1 of the paper (the example `examples/figure1.rhai` is its own scene) |
//! | `csg_piece` | a sphere intersected with a box, minus three cylinders along the axes (not `examples/csg.rhai`, which has a ground plane) |
//! | `many`    | benchmark (b): 64 spheres of radius 0.15 at {−1, −⅓, ⅓, 1}³, a plain union |
//! | `lattice` | benchmark (c): 10,000 primitives (spheres and boxes) in two staggered 100 × 50 layers |
//!
//! Every scene uses two lights, a warm key (directional, the sun) and a cool
//! fill (point).

use glam::Vec3;
use spheretrace_core::{capsule, cuboid, cylinder, plane, round_box, sphere, torus, union, Material, Shape};

use crate::scene::{Background, Camera, Light, Projection, Scene, Settings};

/// The names accepted by [`builtin`], `default` first.
pub fn builtin_names() -> &'static [&'static str] {
    &["default", "spheres", "ball_on_plane", "csg_piece", "many", "lattice"]
}

/// The built-in scene called `name`, or `None`.
pub fn builtin(name: &str) -> Option<Scene> {
    match name {
        "default" => Some(default_scene()),
        "spheres" => Some(spheres()),
        "ball_on_plane" => Some(figure1()),
        "csg_piece" => Some(csg()),
        "many" => Some(many()),
        "lattice" => Some(lattice()),
        _ => None,
    }
}

/// A warm sun from the upper left and a cool point fill from the right
/// front.
fn two_lights(sun_softness: f32) -> Vec<Light> {
    vec![
        Light::Directional {
            direction: Vec3::new(0.65, -0.8, -0.1),
            color: Vec3::new(1.0, 0.92, 0.8),
            intensity: 1.25,
            softness: sun_softness,
        },
        Light::Point {
            position: Vec3::new(5.0, 3.0, 6.0),
            color: Vec3::new(0.55, 0.7, 1.0),
            intensity: 0.25,
            softness: 0.08,
            falloff: false,
        },
    ]
}

/// The settings every built-in scene starts from: the defaults with a
/// brighter ambient, so that the sides the two lights miss are not black.
fn settings() -> Settings {
    Settings { ambient: Vec3::new(0.2, 0.22, 0.25), ..Settings::default() }
}

fn look(eye: Vec3, target: Vec3, fov_degrees: f32) -> Camera {
    Camera { eye, target, up: Vec3::Y, projection: Projection::Perspective { fov_degrees } }
}

fn ground() -> Shape {
    plane(Vec3::Y, 0.0).material(Material { specular: 0.05, ..Material::from_color(Vec3::new(0.36, 0.35, 0.33)) })
}

/// A cylinder of radius `r` along y, long enough to go through the piece.
fn drill(r: f32, s: f32) -> Shape {
    cylinder(r, 2.0 * s)
}

/// The `csg` piece: sphere ∩ box, minus three drills, centred at the origin
/// with half size `s`.
fn csg_piece(s: f32) -> Shape {
    let body = sphere(1.3 * s) & cuboid(Vec3::splat(s));
    let r = 0.5 * s;
    let holes = drill(r, s) | drill(r, s).rotate_x(90.0) | drill(r, s).rotate_z(90.0);
    body - holes
}

fn default_scene() -> Scene {
    let plastic = |r: f32, g: f32, b: f32| Material {
        specular: 0.5,
        shininess: 48.0,
        ..Material::from_color(Vec3::new(r, g, b))
    };
    let red_ball = sphere(1.0).translate(-2.4, 1.0, -0.4).material(plastic(0.8, 0.12, 0.1));
    let blue_box = round_box(Vec3::splat(0.67), 0.12)
        .rotate_y(30.0)
        .translate(-0.35, 0.67, -1.8)
        .material(plastic(0.1, 0.3, 0.85));
    let blob = sphere(0.55)
        .translate(0.0, 0.55, 0.0)
        .smooth_union(&sphere(0.38).translate(0.25, 1.15, 0.1), 0.35)
        .smooth_union(&sphere(0.25).translate(-0.2, 1.55, -0.05), 0.25)
        .translate(0.55, 0.0, 0.5)
        .material(Material { specular: 0.7, shininess: 64.0, ..Material::from_color(Vec3::new(0.95, 0.65, 0.12)) });
    let piece = csg_piece(0.6).rotate_y(-25.0).translate(2.45, 0.6, -0.9).material(plastic(0.2, 0.7, 0.3));
    let capsule = capsule(Vec3::new(-0.6, 0.0, 0.0), Vec3::new(0.6, 0.0, 0.0), 0.25)
        .rotate_y(-40.0)
        .translate(2.0, 0.25, 1.5)
        .material(plastic(0.75, 0.3, 0.75));
    let ring =
        torus(0.42, 0.13).rotate_x(90.0).rotate_y(-35.0).translate(0.75, 0.55, 2.5).material(plastic(0.1, 0.65, 0.7));
    let mirror = sphere(0.45).translate(-1.1, 0.45, 1.5).material(Material {
        color: Vec3::splat(0.9),
        diffuse: 0.15,
        specular: 1.0,
        shininess: 128.0,
        reflectivity: 0.65,
        ..Material::DEFAULT
    });
    let shape = spheretrace_core::union([ground(), red_ball, blue_box, blob, piece, capsule, ring, mirror]);
    Scene {
        shape,
        camera: look(Vec3::new(0.6, 2.6, 7.2), Vec3::new(0.0, 0.7, 0.0), 40.0),
        lights: two_lights(0.06),
        settings: Settings {
            background: Background::Sky { horizon: Vec3::new(0.78, 0.84, 0.92), zenith: Vec3::new(0.25, 0.45, 0.82) },
            fog: Some(crate::scene::Fog { color: Vec3::new(0.78, 0.84, 0.92), density: 0.02 }),
            ..settings()
        },
    }
}

fn spheres() -> Scene {
    let shape = sphere(1.0).color(0.85, 0.2, 0.15)
        | cuboid(Vec3::new(0.7, 0.7, 0.7)).translate(2.2, 0.0, 0.0).color(0.2, 0.4, 0.9);
    Scene {
        shape,
        camera: look(Vec3::new(1.1, 1.5, 6.0), Vec3::new(1.1, 0.0, 0.0), 40.0),
        lights: two_lights(0.05),
        settings: settings(),
    }
}

fn figure1() -> Scene {
    let shape = sphere(1.0).translate(0.0, 1.5, 0.0).color(0.85, 0.2, 0.15) | ground();
    Scene {
        shape,
        camera: look(Vec3::new(0.0, 2.0, 6.0), Vec3::new(0.0, 1.0, 0.0), 45.0),
        lights: two_lights(0.05),
        settings: settings(),
    }
}

fn csg() -> Scene {
    let shape = csg_piece(1.0).rotate_y(30.0).rotate_x(-20.0).color(0.2, 0.7, 0.3);
    Scene {
        shape,
        camera: look(Vec3::new(0.0, 1.5, 5.0), Vec3::ZERO, 40.0),
        lights: two_lights(0.05),
        settings: settings(),
    }
}

/// The shape of benchmark (b): 64 spheres of radius 0.15 centred at
/// {−1, −⅓, ⅓, 1}³, one flat union (no hierarchy to help the renderer).
pub fn many_shape() -> Shape {
    let c = [-1.0, -1.0 / 3.0, 1.0 / 3.0, 1.0];
    let mut v = Vec::with_capacity(64);
    for &z in &c {
        for &y in &c {
            for &x in &c {
                v.push(sphere(0.15).translate(x, y, z));
            }
        }
    }
    union(v)
}

fn many() -> Scene {
    Scene {
        shape: many_shape().color(0.85, 0.45, 0.15),
        camera: look(Vec3::new(2.6, 2.0, 4.2), Vec3::ZERO, 40.0),
        lights: two_lights(0.05),
        settings: settings(),
    }
}

/// The shape of benchmark (c): 10,000 primitives in one flat union, two
/// layers of 100 × 50 at spacing 0.04 in x and y, the back layer (z = −0.03)
/// shifted by half a cell so that it fills the gaps of the front one
/// (z = 0.03). Spheres (radius 0.022) and boxes (half size 0.016)
/// alternate like a checkerboard. The whole lattice lies in
/// [−2.02, 2.02] × [−1.02, 1.02] × [−0.06, 0.06].
pub fn lattice_shape() -> Shape {
    let mut v = Vec::with_capacity(10_000);
    for layer in 0..2 {
        let (shift, z) = if layer == 0 { (0.0, 0.03) } else { (0.02, -0.03) };
        for j in 0..50 {
            for i in 0..100 {
                let x = -1.98 + 0.04 * i as f32 + shift;
                let y = -0.98 + 0.04 * j as f32 + shift;
                let s = if (i + j + layer) % 2 == 0 { sphere(0.022) } else { cuboid(Vec3::splat(0.016)) };
                v.push(s.translate(x, y, z));
            }
        }
    }
    union(v)
}

fn lattice() -> Scene {
    Scene {
        shape: lattice_shape().color(0.3, 0.55, 0.85),
        camera: look(Vec3::new(0.8, -0.9, 3.2), Vec3::ZERO, 50.0),
        lights: two_lights(0.05),
        settings: settings(),
    }
}
