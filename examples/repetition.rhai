// Repetition without copies in the tree: an infinite field of posts, a
// limited grid of cubes, a polar ring and a mirrored pair. Each stays a
// single node however many copies it shows.

camera(#{ eye: [0, 4, 9], target: [0, 0.6, 0], fov: 45 });
sun(#{ direction: [-0.4, -1, -0.6], softness: 0.04 });
settings(#{ fog: #{ color: [0.75, 0.82, 0.9], density: 0.03 }, max_distance: 80 });

// An endless field of short posts behind the scene.
let posts = cylinder(0.08, 0.3).translate(0, 0.3, 0).repeat([1.5, 0, 1.5]);
let field = posts & box(100, 1, 100).translate(0, 0, -106);

// 5 x 3 cubes.
let cubes = box(0.2, 0.2, 0.2).round(0.03).repeat_limited([0.6, 0.6, 0], [2, 1, 0]).translate(0, 1.0, -1.5).color(0.3, 0.6, 0.85);

// Eight spheres in a ring.
let ring = sphere(0.25).translate(1.6, 0.25, 0).polar(8).translate(-2.4, 0, 1.2).color(0.85, 0.4, 0.25);

// One capsule, mirrored across x = 0.
let arch = capsule([0.6, 0, 0], [1.2, 1.4, 0], 0.15).mirror("x").translate(2.6, 0, 1.2).color(0.4, 0.75, 0.35);

union(field, cubes, ring, arch) | plane([0, 1, 0], 0).color(0.68, 0.68, 0.66)
