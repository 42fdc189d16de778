// Smooth and chamfered booleans: each column blends a sphere and a box with
// a larger radius k, for union (front row), intersection (middle) and
// difference (back row); the last column is chamfered instead.

camera(#{ eye: [0, 5.5, 9], target: [0, 0.4, -1.2], fov: 40 });
sun(#{ direction: [-0.4, -1, -0.5], softness: 0.05 });

fn pair() {
    let b = box(0.45, 0.45, 0.45).color(0.85, 0.45, 0.2);
    let s = sphere(0.55).translate(0.35, 0.35, 0.3).color(0.2, 0.5, 0.85);
    [b, s]
}

let shapes = [];
let ks = [0.0, 0.15, 0.35];
for i in 0..ks.len() {
    let k = ks[i];
    let x = (i - 1.5) * 1.8;
    let p = pair();
    shapes.push(smooth_union(p[0], p[1], k).translate(x, 0.5, 1.6));
    shapes.push(smooth_intersection(p[0], p[1], k).translate(x, 0.5, -0.6));
    shapes.push(smooth_difference(p[0], p[1], k).translate(x, 0.5, -2.8));
}
let p = pair();
let x = 1.5 * 1.8;
shapes.push(chamfer_union(p[0], p[1], 0.2).translate(x, 0.5, 1.6));
shapes.push(chamfer_intersection(p[0], p[1], 0.2).translate(x, 0.5, -0.6));
shapes.push(chamfer_difference(p[0], p[1], 0.2).translate(x, 0.5, -2.8));

union(shapes) | plane([0, 1, 0], 0).color(0.65, 0.65, 0.62)
