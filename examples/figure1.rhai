// Figure 1 of Hart's "Sphere tracing" paper: a sphere above a plane. In
// the z=0 slice it is the paper's 2D scene, a circle and a straight line;
// `spheretrace diagram` traces one ray that hits the circle, drawing every
// step with its unbounding circle of radius D/L (the first is limited by
// the line, the next ones by the circle).
//
//     spheretrace render examples/figure1.rhai -o figure1.png
//     spheretrace diagram examples/figure1.rhai -o figure1.svg --plane z=0 --ray=-3,1.5,0:1,-0.1,0

camera(#{ eye: [0, 1.4, 5], target: [0, 0.9, 0], fov: 40 });
sun(#{ direction: [-0.5, -1, -0.6], color: [1, 0.95, 0.85], intensity: 1.1, softness: 0.04 });
light(#{ position: [4, 3, 4], color: [0.55, 0.65, 0.9], intensity: 0.3 });

let ball = sphere(1).translate(0, 1, 0).color(0.8, 0.2, 0.15);
let ground = plane([0, 1, 0], 0).color(0.7, 0.7, 0.68);
ball | ground
