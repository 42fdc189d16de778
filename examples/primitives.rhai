// Every primitive of the library, on a 5 x 4 grid, each resting on the
// ground and coloured by its place in the grid.

camera(#{ eye: [0, 6, 7.5], target: [0, 0.2, -0.2], fov: 45 });
sun(#{ direction: [-0.4, -1, -0.6], softness: 0.03 });

let shapes = [
    sphere(0.5),
    box(0.4, 0.4, 0.4),
    round_box(0.4, 0.4, 0.4, 0.12),
    box_frame(0.45, 0.45, 0.45, 0.06),
    torus(0.4, 0.12).rotate_x(90),
    capped_torus(110, 0.4, 0.1).rotate_x(90),
    link(0.25, 0.25, 0.09).rotate_z(90),
    cylinder(0.35, 0.45),
    capsule([-0.3, -0.3, 0], [0.3, 0.3, 0], 0.18),
    cone(0.4, 0.9).translate(0, -0.45, 0),
    capped_cone(0.45, 0.45, 0.15),
    round_cone(0.3, 0.12, 0.55).translate(0, -0.25, 0),
    ellipsoid(0.55, 0.3, 0.4),
    octahedron(0.55),
    pyramid(0.45, 0.9).translate(0, -0.45, 0),
    hex_prism(0.35, 0.45),
    tri_prism(0.45, 0.45),
    infinite_cylinder(0.2) & box(1, 0.45, 1),
    sphere(0.5).onion(0.04) - box(1, 0.5, 1).translate(0, 0.5, 0),
    box(0.35, 0.35, 0.35).elongate(0.15, 0, 0).round(0.05),
];
let placed = [];
for i in 0..shapes.len() {
    let col = i % 5;
    let row = i / 5;
    let s = shapes[i];
    // Rest each shape on the ground: its bounding box tells how low it goes.
    let lift = -s.bounds().min[1];
    placed.push(s.translate((col - 2) * 1.5, lift, (row - 1.5) * 1.5).color(hsv(i / 20.0, 0.55, 0.85)));
}
union(placed) | plane([0, 1, 0], 0).color(0.72, 0.72, 0.72)
