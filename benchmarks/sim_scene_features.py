"""Cost of the scene features of seacam.sim on one core: the coast's land (the ray march
and every pixel's ray, seacam.sim.coast.land_view) for three cameras, a brash-ice frame
(1500 pieces, each its own object) against the same frame without the brash, and the
per-frame MJPEG compression against the frame's render.

    python benchmarks/sim_scene_features.py [--quick]

The coast needs the real-data folder's dem/N69E018.hgt (the built-in coast-tromso).
Last line: JSON of the milliseconds (CPU time of this process: the machine is shared).
"""

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "NUMBA_NUM_THREADS"):
    os.environ[_var] = "1"

import argparse  # noqa: E402
import dataclasses  # noqa: E402
import json  # noqa: E402
import time  # noqa: E402

import cv2  # noqa: E402

from seacam.geometry import load_camera  # noqa: E402
from seacam.sim.coast import land_view  # noqa: E402
from seacam.sim.render import SceneRenderer  # noqa: E402
from seacam.sim.scene_file import load_scene  # noqa: E402
from seacam.sim.video import Compression, compress  # noqa: E402

cv2.setNumThreads(1)


def cpu_ms(function, repeats):
    function()  # compile and warm
    start = time.process_time()
    for _ in range(repeats):
        function()
    return 1000.0 * (time.process_time() - start) / repeats


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="one repeat each")
    repeats = 1 if parser.parse_args().quick else 3
    result = {}
    coast = load_scene("coast-tromso")
    for name in ("flir-tau2-19mm", "flir-cm3-kowa-8.5mm", "dji-fc350"):
        scene = dataclasses.replace(coast, camera=load_camera(name))
        camera = scene.camera_at(0.0, 0)
        k = camera.intrinsics
        ms = cpu_ms(lambda: land_view(scene.terrain, camera), repeats)
        result[f"land_{k.width}x{k.height}_ms"] = round(ms, 1)
        print(f"coast land {name:<20} {k.width} x {k.height}: {ms:8.1f} ms")
    brash = load_scene("brash-ice")
    bare = dataclasses.replace(brash, objects=tuple(o for o in brash.objects if o.cls != "brash"))
    pieces = len(brash.objects) - len(bare.objects)
    with_brash = cpu_ms(lambda: SceneRenderer(brash).render(0), 1)
    without = cpu_ms(lambda: SceneRenderer(bare).render(0), 1)
    result.update(brash_frame_ms=round(with_brash, 1), no_brash_frame_ms=round(without, 1), brash_pieces=pieces)
    print(f"brash-ice frame (2048 x 1536): {with_brash:.0f} ms with {pieces} pieces, {without:.0f} ms without")
    frame = SceneRenderer(bare).render(0).image
    jpeg = cpu_ms(lambda: compress(frame, Compression("mjpeg", 75)), repeats * 5)
    result.update(mjpeg_2048x1536_ms=round(jpeg, 1))
    print(f"MJPEG round trip (2048 x 1536 RGB, quality 75): {jpeg:.1f} ms against {without:.0f} ms to render")
    print(json.dumps(result))


if __name__ == "__main__":
    main()
