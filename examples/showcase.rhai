// Showcase: a little courtyard using much of the language: functions,
// loops, CSG, smooth blends, polar and limited repetition, mirror, onion,
// materials with reflections, several lights, soft shadows, fog and a sky.
// Everything here keeps the field a distance bound (L = 1, see `spheretrace
// check`), so rays take full steps.

camera(#{ eye: [6.5, 4.6, 8.5], target: [0, 0.8, 0], fov: 40 });
sun(#{ direction: [-0.55, -1, -0.35], color: [1, 0.9, 0.75], intensity: 1.1, softness: 0.03 });
light(#{ position: [-4, 3, 4], color: [0.5, 0.6, 0.9], intensity: 0.35, softness: 0.1 });
settings(#{
    background: #{ horizon: [0.85, 0.85, 0.9], zenith: [0.35, 0.5, 0.8] },
    fog: #{ color: [0.85, 0.85, 0.9], density: 0.015 },
    max_bounces: 2,
});

let stone = #{ color: [0.75, 0.72, 0.66], specular: 0.1 };
let mirror = #{ color: [0.9, 0.9, 0.95], diffuse: 0.05, specular: 1, shininess: 300, reflectivity: 0.85 };

// A fluted column: a cylinder with grooves cut by a polar array.
fn column(h) {
    let shaft = cylinder(0.28, h);
    let grooves = cylinder(0.05, h + 1).translate(0.3, 0, 0).polar(8);
    let base = box(0.4, 0.08, 0.4).round(0.02).translate(0, -h, 0);
    let cap = box(0.4, 0.08, 0.4).round(0.02).translate(0, h, 0);
    ((shaft - grooves) | base | cap).translate(0, h + 0.08, 0)
}

// Columns around the courtyard.
let ring = column(0.9).translate(3.6, 0, 0).polar(8).material(stone);

// The centrepiece: a smoothly blended fountain with a mirror ball.
let basin = (cylinder(1.1, 0.25).round(0.05) - cylinder(0.95, 0.3).translate(0, 0.2, 0)).translate(0, 0.3, 0);
let stem = round_cone(0.3, 0.12, 1.0).translate(0, 0.4, 0);
let fountain = basin.smooth_union(stem, 0.2).material(stone);
let ball = sphere(0.4).translate(0, 1.8, 0).material(mirror);

// A heap of rocks blended into one, and a row of bollards.
let rocks = sphere(0.5);
for r in [[0.55, -0.1, 0.2, 0.35], [-0.3, -0.15, 0.45, 0.3], [0.2, 0.3, -0.2, 0.3]] {
    rocks = rocks.smooth_union(sphere(r[3]).translate(r[0], r[1], r[2]), 0.2);
}
let boulder = rocks.translate(-2.2, 0.4, 2.2).color(0.45, 0.4, 0.35);
let bollards = capsule([0, 0.2, 0], [0, 0.6, 0], 0.12).repeat_limited([0.7, 0, 0], [3, 0, 0]).translate(1.0, 0, 3.3).color(hsv(0.02, 0.6, 0.7));

// A tiled floor: alternating colours from two offset repetitions.
let tile = box(0.48, 0.05, 0.48).round(0.01);
let tiles_a = tile.repeat([2, 0, 2]).color(0.62, 0.6, 0.56);
let tiles_b = tile.translate(1, 0, 1).repeat([2, 0, 2]).color(0.5, 0.48, 0.45);
let floor = ((tiles_a | tiles_b) & box(4.5, 1, 4.5)) | plane([0, 1, 0], -0.05).color(0.35, 0.4, 0.3);

union(ring, fountain, ball, boulder, bollards, floor)
