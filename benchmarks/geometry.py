"""Projection and back-projection throughput on one core, over every pixel of a
4608 x 3464 image (the table 3.1 camera, 16 M points), against CameraTransform measured in
the same run.

    python benchmarks/geometry.py [--quick]

seacam's figures include everything it models: lens distortion (k1, k2, p1, p2), the
curved sea and refraction (k = 0.13); ``*_pinhole`` are the same without distortion. The
peer is CameraTransform's ``imageFromSpace`` and ``spaceFromImage(Z=0)`` on a flat plane
without distortion (its rectilinear camera; the harder comparison for seacam), on the
same pixels in the same chunks. Both run single-threaded (numba's kernels are serial;
BLAS/OpenMP/OpenCV threads set to 1); each figure is the best of five rounds, the rounds
alternating between seacam and the peer (on a shared machine the best round is the one
least disturbed, for both).

The peer is optional. CameraTransform's own requirements pull ``opencv-python``, which
would shadow the ``opencv-contrib-python-headless`` seacam needs (cv2.bgsegm), so the
``bench`` extra lists only its other runtime needs and CameraTransform goes in without
its requirements:

    pip install -e .[bench]          # pandas, tqdm
    pip install --no-deps cameratransform==1.2.1

Without it the peer's figures and ratios are null.

Last line: JSON with project_points_per_s, backproject_pixels_per_s,
peer_project_points_per_s, peer_backproject_pixels_per_s, project_ratio,
backproject_ratio and round_trip_max_err_px (over all points).
"""

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "NUMBA_NUM_THREADS"):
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
LAT, LON, ALT_M = 69.6, 18.9, 120.0
YAW_DEG, PITCH_DEG, ROLL_DEG = 30.0, -35.0, 1.0
LENS = Distortion(-0.05, 0.01, 0.0005, -0.0005, 0.0)


def pixel_grid(width, height, step):
    u, v = np.meshgrid(np.arange(0, width, step, dtype=float), np.arange(0, height, step, dtype=float))
    return np.column_stack([u.ravel(), v.ravel()])


def chunked(function, items):
    return np.vstack([function(items[i : i + CHUNK]) for i in range(0, len(items), CHUNK)])


def seconds(function, items):
    """CPU seconds of this process for one pass over ``items`` in chunks (CPU time: other
    load on a shared machine does not count)."""
    start = time.process_time()
    for i in range(0, len(items), CHUNK):
        function(items[i : i + CHUNK])
    return time.process_time() - start


def seacam_camera(spec, distortion):
    camera = Camera.from_pose(replace(spec, distortion=distortion), LAT, LON, ALT_M,
                              camera_attitude(YAW_DEG, PITCH_DEG, ROLL_DEG))
    camera.project_ned(camera.back_project_sea(np.zeros((16, 2))))  # compile outside the timing
    return camera


def peer_camera(spec):
    """CameraTransform's camera with the same intrinsics and pose, or None."""
    try:
        import cameratransform as ct
    except ImportError:
        return None
    k = spec.intrinsics
    return ct.Camera(
        ct.RectilinearProjection(focallength_x_px=k.fx, focallength_y_px=k.fy, center_x_px=k.cx,
                                 center_y_px=k.cy, image=(k.width, k.height)),
        ct.SpatialOrientation(elevation_m=ALT_M, tilt_deg=90.0 + PITCH_DEG, heading_deg=YAW_DEG, roll_deg=ROLL_DEG),
    )


def timings(cases, pixels, repeats):
    """Best items per CPU second of each case's (project, back-project) over ``repeats``
    rounds; the rounds alternate between the cases, so that seacam and the peer see the
    same machine. Also returns each case's sea points."""
    points = {name: chunked(back, pixels) for name, (_, back) in cases.items()}
    best = {name: [np.inf, np.inf] for name in cases}
    for _ in range(repeats):
        for name, (project, back) in cases.items():
            best[name][1] = min(best[name][1], seconds(back, pixels))
            best[name][0] = min(best[name][0], seconds(project, points[name]))
    return {name: (len(pixels) / b[0], len(pixels) / b[1]) for name, b in best.items()}, points


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--quick", action="store_true", help="a quarter of the pixels (every other row and column)")
    args = parser.parse_args()
    spec = load_camera("lumix-gf6-45mm")
    step = 2 if args.quick else 1
    pixels = pixel_grid(spec.intrinsics.width, spec.intrinsics.height, step)
    k = spec.intrinsics
    print(f"{len(pixels):,} points ({k.width} x {k.height} px / {step}^2), one core; "
          f"camera {ALT_M:g} m up, pitch {PITCH_DEG:g} deg, curved sea, refraction 0.13")
    figures = {"n_points": len(pixels)}
    cameras = {"": seacam_camera(spec, LENS), "_pinhole": seacam_camera(spec, Distortion())}
    cases = {label: (camera.project_ned, camera.back_project_sea) for label, camera in cameras.items()}
    peer = peer_camera(spec)
    if peer is not None:
        cases["peer"] = (peer.imageFromSpace, lambda p: peer.spaceFromImage(p, Z=0))
    rates, points = timings(cases, pixels, repeats=5)
    for label, camera in cameras.items():
        forward, back = rates[label]
        error = np.abs(chunked(camera.project_ned, points[label]) - pixels).max(axis=1)
        finite = np.isfinite(error)
        figures[f"project_points_per_s{label}"] = forward
        figures[f"backproject_pixels_per_s{label}"] = back
        figures[f"round_trip_max_err_px{label}"] = float(error[finite].max())
        figures[f"round_trip_n_points{label}"] = int(finite.sum())
        name = "seacam, pinhole" if label else "seacam, distorted"
        print(f"  {name:<22} project {forward / 1e6:7.2f} M points/s   back-project {back / 1e6:7.2f} M pixels/s"
              f"   round trip max error {error[finite].max():.2e} px over {finite.sum():,} points")
    if peer is None:
        print("  CameraTransform not installed (pip install --no-deps cameratransform): no peer figures")
        figures.update(peer_project_points_per_s=None, peer_backproject_pixels_per_s=None,
                       project_ratio=None, backproject_ratio=None, peer=None)
    else:
        import cameratransform

        forward, back = rates["peer"]
        version = cameratransform.__version__
        figures.update(peer_project_points_per_s=forward, peer_backproject_pixels_per_s=back,
                       project_ratio=figures["project_points_per_s"] / forward,
                       backproject_ratio=figures["backproject_pixels_per_s"] / back,
                       peer=f"cameratransform {version}")
        print(f"  {'CameraTransform ' + version:<22} project {forward / 1e6:7.2f} M points/s   "
              f"back-project {back / 1e6:7.2f} M pixels/s   (flat plane, no distortion)")
        print(f"  seacam / peer: project {figures['project_ratio']:.1f}x, "
              f"back-project {figures['backproject_ratio']:.1f}x")
    print(json.dumps(figures))


if __name__ == "__main__":
    main()
