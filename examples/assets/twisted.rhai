// The source of twisted.npy, the grid that examples/offline.rhai loads: a
// twisted, rippled rounded column (twist and displacement make the field
// slow to march analytically; the grid stores it once). Baked with
//
//     spheretrace bake examples/assets/twisted.rhai -o examples/assets/twisted.npy --resolution 56
//
// (56 samples along the column's height, 46×56×46 float32 samples, 474 KB;
// bounds padded by 10%, written with the sidecar twisted.npy.json).

box(0.5, 1.0, 0.5).round(0.08).twist(1.2).displace("sines", 0.025, 7)
