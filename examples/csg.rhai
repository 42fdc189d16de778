// The classic constructive-solid-geometry piece: a sphere intersected with
// a box, drilled through along all three axes. The drills carry their own
// colour, so the faces they cut show it.

camera(#{ eye: [3.4, 2.8, 4.4], target: [0, 1, 0], fov: 38 });
sun(#{ direction: [-0.6, -1, -0.3], softness: 0.03 });
light(#{ position: [-4, 3, 5], color: [0.5, 0.6, 0.9], intensity: 0.35 });

let body = (sphere(1.35) & box(1, 1, 1)).color(0.25, 0.45, 0.8);
let drill = cylinder(0.55, 2).color(0.9, 0.75, 0.3);
let holes = union(drill, drill.rotate_x(90), drill.rotate_z(90));
let piece = (body - holes).translate(0, 1, 0);

piece | plane([0, 1, 0], 0).color(0.6, 0.6, 0.6)
