// Materials: colour, diffuse, specular, shininess and reflectivity. From
// left to right: matte, plastic, glossy, metal-like, and a mirror.

camera(#{ eye: [0, 2, 7], target: [0, 0.7, 0], fov: 40 });
sun(#{ direction: [-0.5, -1, -0.8], softness: 0.04 });
light(#{ position: [4, 4, 3], color: [0.7, 0.8, 1], intensity: 0.4 });
settings(#{ max_bounces: 3 });

let looks = [
    #{ color: [0.8, 0.25, 0.2], specular: 0, diffuse: 1 },
    #{ color: [0.2, 0.6, 0.3], specular: 0.5, shininess: 24 },
    #{ color: [0.2, 0.35, 0.8], specular: 1, shininess: 96 },
    #{ color: [0.85, 0.7, 0.35], diffuse: 0.4, specular: 1, shininess: 200, reflectivity: 0.3 },
    #{ color: [0.9, 0.9, 0.9], diffuse: 0.1, specular: 1, shininess: 400, reflectivity: 0.9 },
];
let balls = [];
for i in 0..looks.len() {
    balls.push(sphere(0.55).translate((i - 2) * 1.3, 0.55, 0).material(looks[i]));
}
let floor = plane([0, 1, 0], 0).material(#{ color: [0.6, 0.6, 0.6], specular: 0.1, reflectivity: 0.15 });
union(balls) | floor
