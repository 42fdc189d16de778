// Transforms: translation, rotations about the axes and any axis, uniform
// and non-uniform scale, a general affine matrix (a shear) and elongation.
// Chained calls apply in reading order. The orthographic camera shows the
// shapes without perspective, like a technical drawing.

camera(#{ eye: [0, 4, 10], target: [0, 0.6, 0], ortho: true, height: 5.8 });
sun(#{ direction: [-0.5, -1, -0.6], softness: 0.04 });

let block = box(0.4, 0.4, 0.4).round(0.04);
let shapes = [
    block.rotate_y(45).rotate_x(30),
    block.rotate([1, 1, 1], 40),
    sphere(0.35).scale(1.4),
    sphere(0.5).scale_xyz(1, 0.5, 1),
    // A shear: x' = x + 0.6 y.
    block.transform([[1, 0.6, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0]]),
    sphere(0.3).elongate([0.3, 0, 0]),
];
let placed = [];
for i in 0..shapes.len() {
    let s = shapes[i];
    placed.push(s.translate((i - 2.5) * 1.4, -s.bounds().min[1], 0).color(hsv(0.1 + i / 8.0, 0.6, 0.85)));
}
union(placed) | plane([0, 1, 0], 0).color(0.7, 0.7, 0.7)
