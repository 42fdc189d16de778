"""spheretrace mesh against fogleman/sdf's maintained fork sdfcad.

Meshes the same model, the built-in scene `spheres` (a sphere of radius 1
at the origin and a box of half size 0.7 at x = 2.2), over the same cube
at the same resolution, with sdfcad's `sdf.mesh.generate` (marching cubes
on a sparse grid of batches, numpy) and with `spheretrace mesh`, on 1 and
2 threads (sdfcad's `workers`, our `--threads`), and prints the times and
triangle counts.

    python3 -m venv /tmp/sdfvenv && /tmp/sdfvenv/bin/pip install sdfcad
    /tmp/sdfvenv/bin/python perf/sdfcad/bench.py target/release/spheretrace [--resolution 128] [--reps 3]

Our time is the wall time of the whole command (process start, scene
loading, meshing and writing the STL file); sdfcad's is the `generate`
call alone (no file written).
"""

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time

import numpy as np
import sdf

CENTER = np.array([0.95, 0.0, 0.0])
HALF = 1.95 * 1.02


def model():
    return sdf.sphere(1.0) | sdf.box(1.4, center=(2.2, 0.0, 0.0))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("spheretrace", help="the spheretrace binary (release build)")
    ap.add_argument("--resolution", type=int, default=128)
    ap.add_argument("--reps", type=int, default=3)
    ap.add_argument("--threads", default="1,2")
    a = ap.parse_args()
    lo, hi = CENTER - HALF, CENTER + HALF
    step = 2 * HALF / a.resolution
    f = model()
    bounds_arg = "--bounds=%g,%g,%g:%g,%g,%g" % (*lo, *hi)
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        out = os.path.join(tmp, "ours.stl")
        for threads in [int(t) for t in a.threads.split(",")]:
            ts, to = [], []
            tris = 0
            for rep in range(a.reps + 1):
                t = time.perf_counter()
                points = sdf.mesh.generate(f, step=step, bounds=(tuple(lo), tuple(hi)), workers=threads, verbose=False)
                dt = time.perf_counter() - t
                cmd = [a.spheretrace, "mesh", "spheres", "-o", out, bounds_arg,
                       "--resolution", str(a.resolution), "--threads", str(threads), "-q"]
                t = time.perf_counter()
                subprocess.run(cmd, check=True)
                do = time.perf_counter() - t
                if rep > 0:  # the first round is a warm-up
                    ts.append(dt)
                    to.append(do)
                tris = len(points) // 3
                pts = np.asarray(points)
            err = np.abs(f(pts)).max() / step
            ours_tris = (os.path.getsize(out) - 84) // 50
            rows.append((threads, statistics.median(ts), statistics.median(to), tris, ours_tris, err))
    print("load average: %s" % open("/proc/loadavg").read().split()[0])
    print("| threads | sdfcad s | sdfcad triangles | sdfcad max |D| (cells) | spheretrace s | spheretrace triangles | ratio |")
    print("|---|---|---|---|---|---|---|")
    for threads, ts, to, tris, ours_tris, err in rows:
        print("| %d | %.3f | %d | %.3f | %.3f | %d | %.1f |" % (threads, ts, tris, err, to, ours_tris, ts / to))


if __name__ == "__main__":
    sys.exit(main())
