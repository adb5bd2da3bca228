"""Projection and back-projection throughput on one core, for a 4608 x 3464 image's worth
of points (the table 3.1 camera), with and without lens distortion.

    python benchmarks/geometry.py [--quick]

Last line: JSON with project_points_per_s and backproject_pixels_per_s.
"""

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[_var] = "1"

import argparse  # noqa: E402
import json  # noqa: E402
import time  # noqa: E402
from dataclasses import replace  # noqa: E402

import cv2  # noqa: E402
import numpy as np  # noqa: E402

from seacam.geometry import Camera, Distortion, camera_attitude, load_camera  # noqa: E402

cv2.setNumThreads(1)
CHUNK = 1 << 20


def pixel_grid(width, height, step):
    u, v = np.meshgrid(np.arange(0, width, step, dtype=float), np.arange(0, height, step, dtype=float))
    return np.column_stack([u.ravel(), v.ravel()])


def rate(function, items, repeats=1):
    best = np.inf
    for _ in range(repeats):
        start = time.perf_counter()
        for i in range(0, len(items), CHUNK):
            function(items[i : i + CHUNK])
        best = min(best, time.perf_counter() - start)
    return len(items) / best


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--quick", action="store_true", help="a quarter of the pixels (every other row and column)")
    args = parser.parse_args()
    spec = load_camera("lumix-gf6-45mm")
    step = 2 if args.quick else 1
    pixels = pixel_grid(spec.intrinsics.width, spec.intrinsics.height, step)
    figures = {"n_points": len(pixels)}
    print(f"{len(pixels):,} points ({spec.intrinsics.width} x {spec.intrinsics.height} px / {step}^2), one core")
    for label, distortion in (("", Distortion()), ("_distorted", Distortion(-0.05, 0.01, 0.0005, -0.0005, 0.0))):
        camera = Camera.from_pose(replace(spec, distortion=distortion), 69.6, 18.9, 120.0, camera_attitude(30.0, -35.0, 1.0))
        points = np.vstack([camera.back_project_sea(pixels[i : i + CHUNK]) for i in range(0, len(pixels), CHUNK)])
        back = rate(camera.back_project_sea, pixels)
        forward = rate(camera.project_ned, points)
        error = np.nanmax(np.abs(camera.project_ned(points[:CHUNK]) - pixels[:CHUNK]))
        figures[f"project_points_per_s{label}"] = forward
        figures[f"backproject_pixels_per_s{label}"] = back
        figures[f"round_trip_max_err_px{label}"] = float(error)
        name = "with distortion" if label else "no distortion"
        print(f"  {name:<16} project {forward / 1e6:6.2f} M points/s   back-project {back / 1e6:6.2f} M pixels/s"
              f"   round trip max error {error:.2e} px")
    print(json.dumps(figures))


if __name__ == "__main__":
    main()
