// Offline and online fields in one tree (§1.5): the twisted column is a
// grid baked from assets/twisted.rhai (46×56×46 samples, see that file for
// the `spheretrace bake` command), evaluated by trilinear interpolation.
// It is drilled by an analytic cylinder, smoothly joined to an analytic
// sphere and stands on an analytic floor. Grid paths are relative to the
// scene file and must stay inside its folder.

camera(#{ eye: [2.6, 2.4, 5.2], target: [0, 1.05, 0], fov: 38 });
sun(#{ direction: [-0.6, -1, -0.45], softness: 0.04 });
light(#{ position: [-3, 3, 4], color: [0.55, 0.65, 1], intensity: 0.35, softness: 0 });

let column = grid("assets/twisted.npy").color(0.85, 0.45, 0.25);
let drill = cylinder(0.28, 2).rotate_x(90).translate(0, 0.25, 0).color(0.9, 0.8, 0.4);
let ball = sphere(0.42).translate(0, 1.25, 0).color(0.3, 0.55, 0.85);

let piece = (column - drill).smooth_union(ball, 0.18).translate(0, 1.08, 0);

piece | plane([0, 1, 0], 0).color(0.7, 0.7, 0.7)
