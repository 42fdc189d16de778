// Settings: a sky gradient, distance fog, tetrahedron normals, ambient
// occlusion and marching limits. Two rows of columns recede into the fog.

camera(#{ eye: [0, 1.7, 7], target: [0, 2.2, -10], fov: 50 });
sun(#{ direction: [-0.4, -1, 0.3], color: [1, 0.85, 0.7], softness: 0.02 });
settings(#{
    background: #{ horizon: [0.95, 0.8, 0.65], zenith: [0.3, 0.45, 0.75] },
    fog: #{ color: [0.95, 0.8, 0.65], density: 0.045 },
    max_steps: 300,
    max_distance: 120,
    epsilon: #{ footprint: 0.5, min: 0.0001 },
    normal: "tetrahedron",
    ao: #{ samples: 4, step: 0.1, strength: 0.7 },
    ambient: [0.2, 0.18, 0.15],
});

let column = cylinder(0.3, 1.6).translate(0, 1.6, 0) | box(0.45, 0.12, 0.45).translate(0, 3.3, 0);
// Two rows (x = -2, 2) of 13 columns, every 3 units along z.
let rows = column.translate(2, 0, 0).repeat_limited([0, 0, 3], [0, 0, 6]).mirror("x").translate(0, 0, -9);
rows.color(0.85, 0.8, 0.7) | plane([0, 1, 0], 0).color(0.6, 0.55, 0.5)
