// Several lights: a dim sun and five coloured point lights around a white
// object, with inverse-square falloff on the point lights.

camera(#{ eye: [0, 3, 6.5], target: [0, 0.8, 0], fov: 45 });
settings(#{ ambient: 0.05, background: [0.02, 0.02, 0.03] });
sun(#{ direction: [0, -1, -0.3], intensity: 0.15 });

let n = 5;
for i in 0..n {
    let t = i.to_float() / n;
    let a = t * 2 * PI();
    light(#{
        position: [2.4 * cos(a), 1.8, 2.4 * sin(a)],
        color: hsv(t, 0.8, 1),
        intensity: 3,
        softness: 0.08,
        falloff: true,
    });
}

let knot = torus(0.7, 0.22).rotate_x(70).translate(0, 1.1, 0).smooth_union(sphere(0.45).translate(0, 0.45, 0), 0.3);
knot.color(0.9, 0.9, 0.9) | plane([0, 1, 0], 0).color(0.8, 0.8, 0.8)
