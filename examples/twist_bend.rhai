// Domain distortion: a twisted column and a bent bar. Neither is a distance
// bound any more; the renderer divides by their Lipschitz factor, so they
// still render correctly (`spheretrace check` shows the factors).

camera(#{ eye: [0, 2.4, 7.5], target: [0, 1.3, 0], fov: 40 });
sun(#{ direction: [-0.5, -1, -0.7], softness: 0.04 });
light(#{ position: [3, 4, 5], color: [0.6, 0.7, 1], intensity: 0.3 });

let twisted = box(0.45, 1.3, 0.45).round(0.04).twist(1.1).translate(-1.6, 1.3, 0).color(0.8, 0.35, 0.25);
let bent = box(1.3, 0.22, 0.3).round(0.03).bend(0.55).translate(1.4, 1.0, 0).color(0.25, 0.55, 0.8);
let pillar = cylinder(0.12, 0.5).translate(1.4, 0.5, 0).color(0.5, 0.5, 0.5);

twisted | bent | pillar | plane([0, 1, 0], 0).color(0.7, 0.7, 0.7)
