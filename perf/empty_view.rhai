// The frame floor of benchmark (b): the 64 spheres of `many`, moved 50
// units to the side of an orthographic view of the same size, so every
// ray misses. What a 1024² depth-and-normal render of this costs is the
// cost of the frame itself (allocation, tiles, writes):
//
//     spheretrace bench --scene perf/empty_view.rhai --geometry --width 1024 --height 1024 \
//         --engine packet --march hart --no-eval --threads 1
camera(#{ eye: [0, 0, 5], target: [0, 0, 0], height: 2.3 });
let v = [];
for z in [-1.0, -1.0 / 3.0, 1.0 / 3.0, 1.0] {
    for y in [-1.0, -1.0 / 3.0, 1.0 / 3.0, 1.0] {
        for x in [-1.0, -1.0 / 3.0, 1.0 / 3.0, 1.0] {
            v.push(sphere(0.15).translate(x + 50.0, y, z));
        }
    }
}
union(v)
