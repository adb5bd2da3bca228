"""Skyline / sea-horizon detection: accuracy on real infrared horizons, speed at 16 MP.

    python benchmarks/horizon.py [--quick]

1. Real thermal sea horizons (../shared/data/ir-horizon, 94 images 384 x 288): the sea
   method and the thesis method (3.2.2, Otsu threshold) measured in the same run. Per image
   the mean over its columns of |detected - true row|; the figures are the mean of that and
   the fraction of images within 3 px. The sea ranker is learned from these images, so it
   is scored only on images it was not trained on: 5-fold cross-validation split by time
   (contiguous blocks of the capture order, the ranker refitted per fold); ``--quick``: the
   stored ``even`` ranker on the 47 odd images. The default ``auto`` is scored the same way
   beside them (it must do at least as well as the sea method: issue 9, item 3). Its
   constants are not tuned on these images: the contrast spread a sea line needs to count
   without the ranker's belief (0.3) sits above every line cut through a terrain skyline
   in rendered mountain photos (<= 0.27), the step ratio (10) between the IR images' (<= 7.1)
   and a sky gradient's over a rendered skyline (50), and the test of a rising thesis skyline takes
   physical round figures (a quarter and half of the step, most of the columns).
2. Speed and sub-pixel accuracy on a synthetic 4608 x 3464 photo (the table 3.1 sensor) of a
   known skyline (terrain under a sky gradient, noise 2 grey levels, blur 0.8 px), grey and
   BGR: the thesis method (the extraction the attitude estimator uses), the sea method and
   "auto". Milliseconds per image, median of several runs, one core.
3. Roll and pitch from bare sea horizons drawn for the ir-640x480-7.5mm camera at 30 m
   (detected by the sea method, fitted by ``sea_horizon_attitude``): errors in degrees.

Last stdout line: one JSON object of the figures.
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "NUMBA_NUM_THREADS"):
    os.environ.setdefault(_var, "1")  # one core

import argparse  # noqa: E402
import json  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import cv2  # noqa: E402
import numpy as np  # noqa: E402

cv2.setNumThreads(1)

from seacam.attitude.skyline import SkylineDetectConfig, detect_skyline, threshold_skyline  # noqa: E402
from seacam.attitude.estimator.sea_horizon import predicted_horizon_rows, sea_horizon_attitude  # noqa: E402
from seacam.attitude.skyline.ir_eval import evaluate_ir_horizon, load_ir_horizons, skyline_error_px  # noqa: E402
from seacam.attitude.skyline.ranker import load_rankers  # noqa: E402
from seacam.attitude.skyline.sea import sea_horizon  # noqa: E402
from seacam.geometry import Camera, camera_attitude, load_camera  # noqa: E402
from seacam.io.data import data_dir  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
IR_DATA = data_dir() / "ir-horizon"  # $SEACAM_DATA, else ../shared/data


def log(text: str) -> None:
    print(text, flush=True)


def terrain_photo(width, height, rng):
    """A known wavy skyline: sky gradient above, textured terrain below (uint8)."""
    x = np.arange(width)
    curve = (height * 0.4 + height * 0.06 * np.sin(2 * np.pi * x / width * 1.5)
             + height * 0.02 * np.sin(2 * np.pi * x / width * 5.3))
    r = np.arange(height, dtype=np.float32)[:, None]
    sky_fraction = np.clip(curve[None, :].astype(np.float32) - (r - 0.5), 0.0, 1.0)
    texture = cv2.resize(rng.normal(0, 1, (height // 8 + 2, width // 8 + 2)).astype(np.float32),
                         (width, height), interpolation=cv2.INTER_CUBIC)
    image = sky_fraction * (170.0 + 40.0 * r / height) + (1.0 - sky_fraction) * (60.0 + 12.0 * texture)
    image = cv2.GaussianBlur(image, (0, 0), 0.8) + rng.normal(0, 2.0, image.shape).astype(np.float32)
    return np.clip(np.round(image), 0, 255).astype(np.uint8), curve


def _wave_fade(rows, boundary):
    """Wave contrast grows from 0 at the horizon (far, sub-pixel waves) to full 20 rows below."""
    return np.clip((rows - boundary[None, :]) / 20.0, 0.0, 1.0)


def sea_photo(width, height, curve, rng):
    """A thermal-looking sea horizon along ``curve`` (rows per column)."""
    r = np.arange(height)[:, None]
    sky_fraction = np.clip(curve[None, :] - (r - 0.5), 0.0, 1.0)
    sky = 0.35 + 0.2 * np.clip(r / curve[None, :], 0, 1) ** 2
    waves = cv2.resize(rng.normal(0, 1, (height // 4 + 2, width // 32 + 2)).astype(np.float32),
                       (width, height), interpolation=cv2.INTER_CUBIC)
    image = sky_fraction * sky + (1 - sky_fraction) * (0.62 + 0.04 * waves * _wave_fade(r, curve))
    image = cv2.GaussianBlur(image.astype(np.float32), (0, 0), 0.8) + rng.normal(0, 0.01, image.shape)
    return np.clip(np.round(image * 255), 0, 255).astype(np.uint8)


def timed(function, image, repeats):
    """Median wall-clock and CPU milliseconds of ``function(image)`` (single-threaded, so
    the CPU time is what an otherwise idle core would take when the machine is shared)."""
    function(image)  # warm (numba, caches)
    wall, cpu = [], []
    for _ in range(repeats):
        start, start_cpu = time.perf_counter(), time.process_time()
        result = function(image)
        wall.append(time.perf_counter() - start)
        cpu.append(time.process_time() - start_cpu)
    timed.cpu_ms = 1e3 * float(np.median(cpu))
    return 1e3 * float(np.median(wall)), result


def main(argv=None) -> dict:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="held-out half instead of 5-fold CV; fewer runs")
    parser.add_argument("--figures", action="store_true", help="write docs/figures/horizon_*.png and exit")
    args = parser.parse_args(argv)
    if args.figures:
        return figures()
    rng = np.random.default_rng(20261213)
    t_start = time.perf_counter()

    # 1. real infrared horizons
    t = time.perf_counter()
    if args.quick:
        items = load_ir_horizons(IR_DATA)[1::2]
        ranker = load_rankers()["even"]
        sea_err, base_err, auto_err, auto_sea, sea_ms = [], [], [], [], []
        for item in items:
            start = time.perf_counter()
            s = sea_horizon(item.image, model=ranker)
            sea_ms.append(1e3 * (time.perf_counter() - start))
            sea_err.append(skyline_error_px(s.columns, s.rows, item.truth_x, item.truth_y))
            b = threshold_skyline(item.image)
            base_err.append(skyline_error_px(b.columns, b.rows, item.truth_x, item.truth_y))
            a = detect_skyline(item.image, SkylineDetectConfig(method="auto"), model=ranker)
            auto_err.append(skyline_error_px(a.columns, a.rows, item.truth_x, item.truth_y))
            auto_sea.append(a.method == "sea")
        sea_err, base_err, auto_err = np.asarray(sea_err), np.asarray(base_err), np.asarray(auto_err)
        ir = {"ir_horizon_mean_abs_err_px": round(float(sea_err.mean()), 3),
              "ir_horizon_median_abs_err_px": round(float(np.median(sea_err)), 3),
              "ir_horizon_within_3px_rate": round(float(np.mean(sea_err <= 3)), 4),
              "ir_horizon_baseline_mean_abs_err_px": round(float(base_err.mean()), 3),
              "ir_horizon_baseline_median_abs_err_px": round(float(np.median(base_err)), 3),
              "ir_horizon_baseline_within_3px_rate": round(float(np.mean(base_err <= 3)), 4),
              "ir_horizon_auto_mean_abs_err_px": round(float(auto_err.mean()), 3),
              "ir_horizon_auto_median_abs_err_px": round(float(np.median(auto_err)), 3),
              "ir_horizon_auto_within_3px_rate": round(float(np.mean(auto_err <= 3)), 4),
              "ir_horizon_auto_sea_fraction": round(float(np.mean(auto_sea)), 4),
              "ir_horizon_n_images": len(items), "ir_horizon_ms_per_image": round(float(np.mean(sea_ms)), 2)}
        scheme = "stored 'even' ranker on the 47 held-out odd images"
    else:
        ir = evaluate_ir_horizon(IR_DATA)
        ir.pop("ir_horizon_per_image")
        scheme = (f"{ir.pop('ir_horizon_folds')}-fold cross-validation split by time (contiguous blocks "
                  "of capture order), ranker refitted per fold")
    log(f"real IR sea horizons ({ir['ir_horizon_n_images']} images, {scheme}; {time.perf_counter() - t:.0f} s):")
    log(f"  sea method    mean |err| {ir['ir_horizon_mean_abs_err_px']:6.2f} px, median "
        f"{ir['ir_horizon_median_abs_err_px']:.2f} px, within 3 px {ir['ir_horizon_within_3px_rate']:.3f} "
        f"({ir['ir_horizon_ms_per_image']:.0f} ms per 384 x 288 image)")
    log(f"  thesis 3.2.2  mean |err| {ir['ir_horizon_baseline_mean_abs_err_px']:6.2f} px, median "
        f"{ir['ir_horizon_baseline_median_abs_err_px']:.2f} px, within 3 px "
        f"{ir['ir_horizon_baseline_within_3px_rate']:.3f}")
    if "ir_horizon_auto_within_3px_rate" in ir:
        log(f"  auto          mean |err| {ir['ir_horizon_auto_mean_abs_err_px']:6.2f} px, median "
            f"{ir['ir_horizon_auto_median_abs_err_px']:.2f} px, within 3 px "
            f"{ir['ir_horizon_auto_within_3px_rate']:.3f} (chose the sea line in "
            f"{ir['ir_horizon_auto_sea_fraction']:.0%})")

    # 2. 16 MP speed and sub-pixel accuracy
    repeats = 3 if args.quick else 10
    image, curve = terrain_photo(4608, 3464, rng)
    colour = cv2.cvtColor(image, cv2.COLOR_GRAY2BGR)
    ms_grey, skyline = timed(threshold_skyline, image, repeats)
    cpu_grey = timed.cpu_ms
    ms_colour, _ = timed(threshold_skyline, colour, repeats)
    cpu_colour = timed.cpu_ms
    ms_sea, _ = timed(lambda im: sea_horizon(im), image, repeats)
    cpu_sea = timed.cpu_ms
    ms_auto, auto = timed(lambda im: detect_skyline(im, SkylineDetectConfig(method="auto")), image, repeats)
    cpu_auto = timed.cpu_ms
    error = skyline.rows - curve
    load = os.getloadavg()[0]
    log(f"16 MP (4608 x 3464) synthetic skyline, median of {repeats} runs, one thread "
        f"(load average {load:.1f} on {os.cpu_count()} cores; CPU time in brackets):")
    log(f"  thesis method {ms_grey:.1f} ({cpu_grey:.1f}) ms grey, {ms_colour:.1f} ({cpu_colour:.1f}) ms BGR; "
        f"|err| mean {np.abs(error).mean():.3f} px, bias {error.mean():+.3f} px, "
        f"99th percentile {np.percentile(np.abs(error), 99):.2f} px")
    log(f"  sea method {ms_sea:.1f} ({cpu_sea:.1f}) ms; auto {ms_auto:.1f} ({cpu_auto:.1f}) ms (chose {auto.method})")

    # 3. roll and pitch from bare sea horizons
    spec = load_camera("ir-640x480-7.5mm")
    level = Camera.from_pose(spec, 60.0, 5.0, 30.0, camera_attitude(0.0, 0.0, 0.0))
    n_sea = 5 if args.quick else 20
    roll_err, pitch_err = [], []
    columns = np.arange(spec.intrinsics.width, dtype=float)
    for _ in range(n_sea):
        roll, pitch = rng.uniform(-5, 5), rng.uniform(-4, 1)
        truth = level.with_attitude(camera_attitude(0.0, pitch, roll))
        rows = predicted_horizon_rows(truth, columns)
        if not np.all(np.isfinite(rows)):
            continue
        photo = sea_photo(spec.intrinsics.width, spec.intrinsics.height, rows, rng)
        fit_roll, fit_pitch, _ = sea_horizon_attitude(sea_horizon(photo), level)
        roll_err.append(fit_roll - roll)
        pitch_err.append(fit_pitch - pitch)
    roll_err, pitch_err = np.asarray(roll_err), np.asarray(pitch_err)
    pixel_deg = float(np.degrees(spec.intrinsics.pixel_angle_rad()))
    log(f"roll/pitch from {roll_err.size} drawn sea horizons (640 x 480, {pixel_deg:.3f} deg/px): "
        f"roll RMS {np.sqrt(np.mean(roll_err ** 2)):.4f} deg, pitch RMS {np.sqrt(np.mean(pitch_err ** 2)):.4f} deg")
    log(f"total {time.perf_counter() - t_start:.0f} s")

    summary = {
        **{k: v for k, v in ir.items()},
        "ir_horizon_evaluation": "held_out_odd_half" if args.quick else "5_fold_cv_by_time",
        "ms_per_image_extraction": round(ms_grey, 2),
        "ms_per_image_extraction_cpu": round(cpu_grey, 2),
        "ms_per_image_extraction_bgr": round(ms_colour, 2),
        "ms_per_image_extraction_bgr_cpu": round(cpu_colour, 2),
        "ms_per_image_sea_16mp": round(ms_sea, 2),
        "ms_per_image_sea_16mp_cpu": round(cpu_sea, 2),
        "ms_per_image_auto_16mp": round(ms_auto, 2),
        "ms_per_image_auto_16mp_cpu": round(cpu_auto, 2),
        "load_average": round(load, 2),
        "extraction_mean_abs_err_px": round(float(np.abs(error).mean()), 4),
        "extraction_bias_px": round(float(error.mean()), 4),
        "sea_attitude_roll_rms_deg": round(float(np.sqrt(np.mean(roll_err ** 2))), 5),
        "sea_attitude_pitch_rms_deg": round(float(np.sqrt(np.mean(pitch_err ** 2))), 5),
    }
    print(json.dumps(summary), flush=True)
    return summary


def figures() -> dict:
    """docs/figures/horizon_ir.png (held-out IR images: truth, sea method, thesis method)
    and docs/figures/horizon_terrain.png (a rendered photo of the Tromso mountains)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out = ROOT / "docs" / "figures"
    out.mkdir(parents=True, exist_ok=True)
    items = load_ir_horizons(IR_DATA)
    ranker = load_rankers()["even"]
    chosen = [5, 23, 61, 79, 89, 45]   # odd = held out from the "even" ranker; 45 is a failure
    figure, axes = plt.subplots(2, 3, figsize=(12, 6.4), dpi=70)
    for ax, index in zip(axes.ravel(), chosen):
        item = items[index]
        sea = sea_horizon(item.image, model=ranker)
        thesis = threshold_skyline(item.image)
        ax.imshow(item.image, cmap="gray")
        ax.plot(item.truth_x, item.truth_y, "o", color="lime", markersize=3, label="truth")
        ax.plot(sea.columns, sea.rows, color="red", linewidth=1.0, label="sea method")
        ax.plot(thesis.columns, thesis.rows, color="gold", linewidth=0.8, label="thesis 3.2.2")
        err = skyline_error_px(sea.columns, sea.rows, item.truth_x, item.truth_y)
        base = skyline_error_px(thesis.columns, thesis.rows, item.truth_x, item.truth_y)
        ax.set_title(f"{item.path.name}: sea {err:.1f} px, thesis {base:.1f} px", fontsize=8)
        ax.set_axis_off()
    axes[0, 0].legend(loc="lower left", fontsize=7, framealpha=0.8)
    figure.suptitle("Real LWIR sea horizons (InfML-HDD, MIT), images held out from the ranker's training", fontsize=10)
    figure.tight_layout()
    figure.savefig(out / "horizon_ir.png")
    plt.close(figure)

    from seacam.terrain import read_dsm
    from seacam.sim.skyline import render_skyline_photo

    dsm = read_dsm(data_dir() / "dem" / "N69E018.hgt")
    camera = Camera.from_pose(load_camera("flir-cm3-kowa-8.5mm"), 69.5919, 18.8214, 100.0,
                              camera_attitude(200.0, 1.0, 0.5))
    photo = render_skyline_photo(dsm, camera, rng=np.random.default_rng(0))
    skyline = detect_skyline(photo.image)
    figure, (whole, zoom) = plt.subplots(1, 2, figsize=(12, 4.2), dpi=80, gridspec_kw={"width_ratios": [1.6, 1]})
    whole.imshow(photo.image, cmap="gray")
    whole.plot(skyline.columns, skyline.rows, color="red", linewidth=0.8)
    whole.set_title(f"seacam.sim photo, Tromso DEM (2048 x 1536): detected skyline ({skyline.method})", fontsize=9)
    whole.set_axis_off()
    centre = int(np.argmin(skyline.rows))
    lo, hi = max(0, centre - 40), min(photo.image.shape[1], centre + 40)
    row = int(skyline.rows[centre])
    zoom.imshow(photo.image[max(0, row - 25): row + 25, lo:hi], cmap="gray", interpolation="nearest",
                extent=(lo - 0.5, hi - 0.5, row + 25 - 0.5, max(0, row - 25) - 0.5))
    zoom.plot(skyline.columns[lo:hi], skyline.rows[lo:hi], color="red", linewidth=1.0, label="detected")
    zoom.plot(np.arange(lo, hi), photo.skyline_rows[lo:hi], "--", color="cyan", linewidth=1.0, label="true")
    error = skyline.rows - photo.skyline_rows
    zoom.set_title(f"close-up; |error| mean {np.nanmean(np.abs(error)):.2f} px over the image", fontsize=9)
    zoom.legend(fontsize=8)
    figure.tight_layout()
    figure.savefig(out / "horizon_terrain.png")
    plt.close(figure)
    for name in ("horizon_ir.png", "horizon_terrain.png"):
        log(f"wrote docs/figures/{name} ({(out / name).stat().st_size // 1024} kB)")
    return {}


if __name__ == "__main__":
    main(sys.argv[1:])
