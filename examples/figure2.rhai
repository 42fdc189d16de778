// Figure 2 of Hart's paper: a ray passing close to a surface. The ray
// skims 0.03 above the ball, where D/L is small, so the steps crowd
// together before it moves on to the column. A larger hit threshold ε
// (the paper's d_max) ends the crawl early, at the price of a false hit on
// the ball: compare `--epsilon 0.05`. The column also keeps the ray inside
// the scene's bounding box, which would otherwise let it skip the ball.
//
//     spheretrace render examples/figure2.rhai -o figure2.png
//     spheretrace diagram examples/figure2.rhai -o figure2.svg --plane z=0 --ray=-3,2.03,0:1,0,0
//     spheretrace diagram examples/figure2.rhai -o figure2-eps.svg --plane z=0 --ray=-3,2.03,0:1,0,0 --epsilon 0.05

camera(#{ eye: [0.6, 2.2, 7], target: [0.6, 1.2, 0], fov: 42 });
sun(#{ direction: [-0.5, -1, -0.6], color: [1, 0.95, 0.85], intensity: 1.1, softness: 0.04 });
light(#{ position: [4, 3, 4], color: [0.55, 0.65, 0.9], intensity: 0.3 });

let ball = sphere(1).translate(0, 1, 0).color(0.8, 0.2, 0.15);
let column = cylinder(0.4, 1.5).translate(2.6, 1.5, 0).color(0.3, 0.5, 0.75);
let ground = plane([0, 1, 0], 0).color(0.7, 0.7, 0.68);
ball | column | ground
