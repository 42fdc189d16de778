// Offsets of the field: `round` grows a shape by r (rounding its edges),
// `onion` hollows it into a shell. Cut open to show the walls.

camera(#{ eye: [0, 3.2, 6], target: [0, 0.7, 0], fov: 40 });
sun(#{ direction: [-0.6, -1, -0.5], softness: 0.04 });

// Removes the upper front quarter of a shape centred at the origin.
let cut = box(1, 1, 1).translate(0, 1.1, 1);
let sharp = box(0.5, 0.5, 0.5).translate(-1.8, 0.5, 0).color(0.8, 0.4, 0.3);
let rounded = box(0.4, 0.4, 0.4).round(0.1).translate(-0.6, 0.5, 0).color(0.8, 0.6, 0.3);
let shell = (sphere(0.55).onion(0.05) - cut).translate(0.6, 0.55, 0).color(0.3, 0.6, 0.8);
let layers = (sphere(0.55).onion(0.15).onion(0.04) - cut).translate(1.8, 0.55, 0).color(0.4, 0.75, 0.4);

union(sharp, rounded, shell, layers) | plane([0, 1, 0], 0).color(0.7, 0.7, 0.7)
