// Displacement: the surface moves by amplitude * pattern(frequency * p).
// That breaks the distance bound; stepping is slowed by the Lipschitz
// factor L = 1 + amplitude * frequency * G (see `spheretrace check`).

camera(#{ eye: [0, 1.8, 6.5], target: [0, 1, 0], fov: 40 });
sun(#{ direction: [-0.6, -1, -0.5], softness: 0.05 });
light(#{ position: [-3, 3, 4], color: [0.6, 0.7, 1], intensity: 0.35 });

let a = param("amplitude", 0.08);
let waves = sphere(0.9).displace("waves", a, 4).translate(-1.1, 1, 0).color(0.75, 0.3, 0.25);
let sines = box(0.7, 0.7, 0.7).round(0.1).displace("sines", a * 0.6, 10).rotate_y(30).translate(1.2, 0.85, 0).color(0.3, 0.55, 0.8);

waves | sines | plane([0, 1, 0], 0).color(0.7, 0.7, 0.7)
