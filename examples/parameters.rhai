// Parameters from the command line: a ring of `count` beads of radius
// `radius`, optionally hollow.
//
//     spheretrace render examples/parameters.rhai -o ring.png --set count=12 --set radius=0.2
//     spheretrace render examples/parameters.rhai -o hollow.png --set hollow=true --set tint=0.2,0.6,0.9

let count = param("count", 7);
let radius = param("radius", 0.3);
let hollow = param("hollow", false);
let tint = param("tint", [0.85, 0.55, 0.2]);

camera(#{ eye: [0, 3.5, 5], target: [0, 0.3, 0], fov: 40 });
sun(#{ direction: [-0.5, -1, -0.4], softness: 0.04 });

let bead = sphere(radius).translate(1.5, radius, 0);
if hollow {
    bead = bead.onion(radius * 0.12) - box(3, radius, 3).translate(0, 2.0 * radius, 0);
}
bead.polar(count).color(tint) | plane([0, 1, 0], 0).color(0.7, 0.7, 0.7)
