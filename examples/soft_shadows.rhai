// Soft shadows: three suns of growing angular size cast shadows of the
// same pillars. `softness` is the tangent of the light's angular radius;
// 0 gives hard shadows. `settings.shadows` picks the penumbra estimate.

camera(#{ eye: [0, 6, 6], target: [0, 0, -0.5], fov: 45 });
settings(#{ shadows: param("mode", "soft"), shadow_steps: 160, ao: #{ samples: 5, step: 0.06, strength: 0.8 } });

sun(#{ direction: [-1, -1.2, -0.4], color: [1, 0.55, 0.45], intensity: 0.6, softness: 0.0 });
sun(#{ direction: [0.2, -1.2, -1], color: [0.45, 1, 0.55], intensity: 0.6, softness: 0.05 });
sun(#{ direction: [1, -1.2, -0.4], color: [0.5, 0.6, 1], intensity: 0.6, softness: 0.15 });

let pillar = cylinder(0.18, 0.8).translate(0, 0.8, 0).color(0.85, 0.85, 0.85);
let pillars = [pillar, pillar.translate(-1.2, 0, 0.6), pillar.translate(1.2, 0, 0.6), sphere(0.4).translate(0, 0.4, 1.4).color(0.85, 0.85, 0.85)];
union(pillars) | plane([0, 1, 0], 0).color(0.8, 0.8, 0.8)
