"""The chapter-3 experiment on data made hard on purpose (issue 3, "What it must show").

    python benchmarks/attitude.py [--quick] [--dsm-seed N] [--cache DIR] [--no-cache] [--workers N]

Data: the table 3.1 camera (built-in ``lumix-gf6-45mm``: 4608 x 3464 px, 3.45 um, 45 mm)
on a pan-tilt unit 100 m above the sea on a generated 10 m coast (5000 x 5000 cells,
50 km, fjords and mountains to 1,200 m), a sweep like thesis fig. 3.7 of 600 images in six
blocks of 100:

    1   pan 0 -> 19.8 deg in 0.2 deg steps, tilt 0
    2   tilt 0 -> 3.96 deg in 0.04 deg steps, pan 19.8
    3   pan 19.8 -> 0, tilt 4
    4   tilt 4 -> -1.94 deg in 0.06 deg steps, pan 0
    5   pan 0 -> 19.8, tilt -2
    6   pan and tilt together, 19.8 -> 0 and -2 -> 2

with the PTU's base turned to a mount (wRp, eq. 3.12) of yaw = the most rugged sector,
pitch -0.27 deg, roll 0.23 deg (table 3.3's values). Each photo is rendered from the full
10 m DSM at full resolution with haze (0.03 / km), sensor noise (3 grey levels), blur (1.2 px)
and barrel distortion k1 = -0.01; its skyline is found by the thesis detector
(``seacam.attitude.skyline``, method "threshold"); the attitude is estimated with the DSM at
HALF resolution (20 m block means, ``downsample(dsm, 2)``, drawn as seacam draws any DSM of
cell means: the cubic spline with those means, ``seacam.terrain.dsm_surface``) and a camera
WITHOUT the distortion. ``--quick``: every tenth image of the sweep, same settings.
``--dsm-seed``: another generated coast (default 3, the one the figures are quoted for).

Figures: sigma and bias of the roll/pitch/yaw errors of the tracked sequence (first image
global, then tracking, as the thesis ran it); the global yaw search from scratch on every
image, right when within 0.1 deg; milliseconds per image for both (one core, numba's
single-threaded kernel, skyline extraction excluded), the extraction alone (timed in every run on
five photos rendered afresh: the cache keeps skylines, not photos); the skyline
elements of 2000 profiles over the 5000 x 5000 DSM; the IR horizon figures of
``seacam.attitude.skyline.evaluate_ir_horizon``; and, in the summary only, the tracked
sequence again with the full-resolution DSM (what the half resolution costs) and with the
half-resolution DSM the thesis's way (drawn bilinear, all points weighed alike), each change
alone too. The
rendered skylines (not the 16 MP
images; with their sides, which the verdict reads) are cached in a temporary folder keyed by every setting; without the cache
everything is regenerated.
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "NUMBA_NUM_THREADS"):
    os.environ.setdefault(_var, "1")  # "on one core"

import argparse  # noqa: E402
import hashlib  # noqa: E402
import json  # noqa: E402
import math  # noqa: E402
import sys  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402
from dataclasses import replace  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402
from scipy.spatial.transform import Rotation  # noqa: E402

from seacam.attitude.calibration import CalibrationConfig, calibrate_sweep, ptu_from_camera  # noqa: E402
from seacam.terrain import downsample, generate_dsm  # noqa: E402
from seacam.attitude.estimator.estimate import AttitudeEstimator, AttitudeGuess, EstimateConfig  # noqa: E402
from seacam.attitude.skyline import DetectedSkyline, SkylineDetectConfig, detect_skyline  # noqa: E402
from seacam.terrain.skyline_elements import SkylineConfig, skyline_elements  # noqa: E402
from seacam.geometry import Distortion, camera_attitude, camera_attitude_deg, crs_to_geodetic, load_camera  # noqa: E402
from seacam.errors import BadInputError  # noqa: E402
from seacam.geometry.camera import Camera  # noqa: E402
from seacam.sim.sensor import SensorModel  # noqa: E402
from seacam.sim.skyline import SkylineRenderer, SkylineScene  # noqa: E402
from seacam.io.data import data_dir  # noqa: E402

IR_DATA = data_dir() / "ir-horizon"  # $SEACAM_DATA, else ../shared/data
SETTINGS = {
    "dsm_size": 5000, "cell_m": 10.0, "dsm_seed": 3, "max_height_m": 1200.0, "alt_m": 100.0,
    "camera": "lumix-gf6-45mm", "haze_per_km": 0.03, "noise_std": 3.0, "blur_sigma_px": 1.2,
    "k1": -0.01, "mount_pitch_deg": -0.27, "mount_roll_deg": 0.23, "detector": "threshold",
    "refraction": 0.13, "min_skyline_km": 5.0, "version": 4,
}
YAW_SUCCESS_DEG = 0.1


def sweep_angles() -> tuple[np.ndarray, np.ndarray]:
    """(pan_deg, tilt_deg) of the 600 images, six blocks of 100 (module docstring)."""
    i = np.arange(100)
    blocks = [
        (0.2 * i, np.zeros(100)),
        (np.full(100, 19.8), 0.04 * i),
        (19.8 - 0.2 * i, np.full(100, 4.0)),
        (np.zeros(100), 4.0 - 0.06 * i),
        (0.2 * i, np.full(100, -2.0)),
        (19.8 - 0.2 * i, -2.0 + 0.04 * i),
    ]
    return np.concatenate([b[0] for b in blocks]), np.concatenate([b[1] for b in blocks])


def choose_view(dsm, hfov_deg: float, alt_m: float):
    """A sea cell and a heading like the thesis's site: looking over water at a skyline of
    fjords and mountains that stays in the 15-deg-high image over the whole sweep (skyline
    elevations within 5 deg of each other, below 7 deg) and has as much relief as possible.

    Returns (lat_deg, lon_deg, heading_deg of the pan-0 view, median skyline elevation_deg).
    """
    h = dsm.heights_m
    rows, cols = h.shape
    best = None
    config = SkylineConfig(n_lines=720, refraction=SETTINGS["refraction"])
    span = 19.8 + hfov_deg
    for r in range(rows // 4, 3 * rows // 4 + 1, rows // 8):
        for c in range(cols // 4, 3 * cols // 4 + 1, cols // 8):
            if not np.all(h[r - 20:r + 21, c - 20:c + 21] == 0):
                continue
            x, y = dsm.xy_of(r, c)
            lat, lon = (float(v) for v in crs_to_geodetic(x, y, dsm.crs))
            elements = skyline_elements(dsm, lat, lon, alt_m, config)
            azimuth = np.degrees(elements.azimuth_rad)
            elevation = np.degrees(elements.elevation_rad)
            for start in range(0, 360, 5):
                sector = (azimuth - start) % 360.0 < span
                e = elevation[sector]
                near = np.percentile(elements.ground_distance_m[sector], 5)
                if (np.ptp(e) > 5.0 or e.max() > 7.0 or near < SETTINGS["min_skyline_km"] * 1e3
                        or np.mean(elements.is_sea_horizon[sector]) > 0.2):
                    continue
                score = float(np.std(e) + np.mean(np.abs(np.diff(e))) * 5.0)
                if best is None or score > best[0]:
                    best = (score, lat, lon, (start + hfov_deg / 2.0) % 360.0, float(np.median(e)))
    if best is None:
        raise RuntimeError("no site on the generated coast has a skyline the sweep can keep in view")
    return best[1:]


def cache_folder(args) -> Path | None:
    if args.no_cache:
        return None
    # The key covers the settings and the code that makes the cached skylines (renderer,
    # sensor, DSM generator, detector): a change to any of them renders afresh.
    digest = hashlib.sha1(json.dumps(SETTINGS, sort_keys=True).encode())
    import seacam.terrain.dsm_generate
    import seacam.attitude.skyline
    import seacam.sim.sensor
    import seacam.sim.skyline

    for module in (seacam.sim.skyline, seacam.sim.sensor, seacam.terrain.dsm_generate):
        digest.update(Path(module.__file__).read_bytes())
    for detector in sorted(Path(seacam.attitude.skyline.__file__).parent.glob("*.py")):
        digest.update(detector.read_bytes())  # every module of the detectors
    key = digest.hexdigest()[:12]
    folder = Path(args.cache) if args.cache else Path(tempfile.gettempdir()) / f"seacam-bench-attitude-{key}"
    folder.mkdir(parents=True, exist_ok=True)
    return folder


_WORKER: dict = {}  # per-process renderer state (filled by _start_worker)


def _start_worker(dsm, spec, lat, lon) -> None:
    _WORKER.update(
        renderer=SkylineRenderer(dsm, SkylineScene(haze_per_km=SETTINGS["haze_per_km"])), spec=spec,
        lat=lat, lon=lon, detector=SkylineDetectConfig(method=SETTINGS["detector"]),
        sensor=SensorModel(noise_std=SETTINGS["noise_std"], blur_sigma_px=SETTINGS["blur_sigma_px"],
                           distortion=Distortion(k1=SETTINGS["k1"])))


def _render_and_detect(job):
    """One photo: render, detect; returns (index, columns, rows, confidence, sides (the
    skyline's sky roughness ratio and contrast spread, for the verdict), render_s,
    extraction_s, error)."""
    i, matrix = job
    w = _WORKER
    camera = Camera.from_pose(w["spec"], w["lat"], w["lon"], SETTINGS["alt_m"], Rotation.from_matrix(matrix),
                              SETTINGS["refraction"])
    start = time.perf_counter()
    photo = w["renderer"].render(camera, w["sensor"], np.random.default_rng(1000 + i))
    render_s = time.perf_counter() - start
    start = time.perf_counter()
    try:
        found = detect_skyline(photo.image, w["detector"])
        error = None
    except Exception as failure:  # noqa: BLE001 - a failed detection is a result
        found, error = None, str(failure)
    seconds = time.perf_counter() - start
    empty = np.zeros(0)
    sides = np.array([found.sky_roughness_ratio, found.contrast_spread] if found else [np.nan, np.nan])
    return (i, found.columns if found else empty, found.rows if found else empty,
            found.confidence if found else empty, sides, render_s, seconds, error)


def skylines_of_sweep(indices, truths, dsm, spec, lat, lon, cache, log, workers=1):
    """Render + detect each image (or read both from the cache), ``workers`` processes at a
    time; returns skylines, the extraction seconds (measured when each was made), the
    rendering seconds and the images without a detected skyline."""
    skylines, extraction, rendering, failures = {}, [], [], []
    todo = []
    for i in indices:
        path = cache / f"image_{i:04d}.npz" if cache else None
        if path is not None and path.exists():
            data = np.load(path)
            if data["columns"].size:
                skylines[i] = DetectedSkyline(data["columns"], data["rows"], data["confidence"], "threshold",
                                              sky_roughness_ratio=float(data["sides"][0]),
                                              contrast_spread=float(data["sides"][1]))
            else:
                failures.append(i)
            extraction.append(float(data["extraction_s"]))
        else:
            todo.append((int(i), truths[i].as_matrix()))
    if not todo:
        return skylines, extraction, rendering, failures
    if workers > 1:
        import multiprocessing

        pool = multiprocessing.get_context("fork").Pool(workers, _start_worker, (dsm, spec, lat, lon))
        results = pool.imap_unordered(_render_and_detect, todo)
    else:
        pool = None
        _start_worker(dsm, spec, lat, lon)
        results = map(_render_and_detect, todo)
    try:
        for n, (i, columns, rows, confidence, sides, render_s, seconds, error) in enumerate(results):
            rendering.append(render_s)
            extraction.append(seconds)
            if error is None:
                skylines[i] = DetectedSkyline(columns, rows, confidence, "threshold",
                                              sky_roughness_ratio=float(sides[0]), contrast_spread=float(sides[1]))
            else:
                failures.append(i)
                log(f"  image {i}: no skyline ({error})")
            if cache is not None:
                np.savez(cache / f"image_{i:04d}.npz", columns=columns, rows=rows, confidence=confidence,
                         sides=sides, extraction_s=seconds)
            if (n + 1) % 10 == 0:
                log(f"  rendered {n + 1}/{len(todo)} ({np.mean(rendering):.1f} s per 16 MP photo and worker)")
    finally:
        if pool is not None:
            pool.close()
            pool.join()
    return skylines, extraction, rendering, failures


def angle_errors(estimate, truth) -> np.ndarray:
    yaw, pitch, roll = camera_attitude_deg(truth)
    yaw_error = (estimate.yaw_deg - yaw + 180.0) % 360.0 - 180.0 if estimate.yaw_observable else np.nan
    return np.array([estimate.roll_deg - roll, estimate.pitch_deg - pitch, yaw_error])


def main(argv=None) -> dict:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="every tenth image of the sweep")
    parser.add_argument("--dsm-seed", type=int, default=SETTINGS["dsm_seed"],
                        help="seed of the generated coast (default %(default)s)")
    parser.add_argument("--cache", help="folder for the rendered skylines (default: a temp folder)")
    parser.add_argument("--no-cache", action="store_true", help="render everything, keep nothing")
    parser.add_argument("--workers", type=int, default=1,
                        help="processes rendering photos at once (the timings always run in one)")
    args = parser.parse_args(argv)
    SETTINGS["dsm_seed"] = args.dsm_seed  # part of the cache key
    t_start = time.perf_counter()

    def log(text):
        print(text, flush=True)

    log("# seacam attitude benchmark (thesis ch. 3)" + (" --quick" if args.quick else "")
        + f" (coast seed {args.dsm_seed})")
    t = time.perf_counter()
    dsm = generate_dsm(SETTINGS["dsm_size"], SETTINGS["cell_m"], seed=SETTINGS["dsm_seed"],
                       max_height_m=SETTINGS["max_height_m"])
    log(f"DSM: {dsm.shape[0]} x {dsm.shape[1]} cells of {dsm.cell_size_m:g} m, generated in "
        f"{time.perf_counter() - t:.1f} s")
    spec = load_camera(SETTINGS["camera"])
    hfov = spec.intrinsics.fov_deg[0]
    alt = SETTINGS["alt_m"]
    lat, lon, heading, skyline_elevation = choose_view(dsm, hfov, alt)
    config_full = SkylineConfig(n_lines=2000, refraction=SETTINGS["refraction"])
    # cold: a new position on a DSM already drawn (choose_view ran the kernel at 720
    # profiles: compiled, the DSM's block maxima made); warm: the same call again
    t = time.perf_counter()
    elements_full = skyline_elements(dsm, lat, lon, alt, config_full)
    skyline_elements_cold_s = time.perf_counter() - t
    times = []
    for _ in range(3):
        t = time.perf_counter()
        elements_full = skyline_elements(dsm, lat, lon, alt, config_full)
        times.append(time.perf_counter() - t)
    skyline_elements_s = float(np.median(times))
    log(f"camera at {lat:.5f} N, {lon:.5f} E, {alt:g} m; skyline elements (2000 profiles, 5000 x 5000): "
        f"{1e3 * skyline_elements_cold_s:.0f} ms the first call, {1e3 * skyline_elements_s:.0f} ms after "
        "(median of 3)")

    # The PTU base: table 3.3's small roll and pitch, tilted so that the sweep's middle
    # tilt (+1 deg) centres the skyline.
    mount = camera_attitude(heading, SETTINGS["mount_pitch_deg"] + skyline_elevation - 1.0,
                            SETTINGS["mount_roll_deg"])
    pans, tilts = sweep_angles()
    truths = [mount * ptu_from_camera(a, b) for a, b in zip(pans, tilts)]
    indices = np.arange(0, 600, 10) if args.quick else np.arange(600)
    log(f"sweep: {len(indices)} images, pan 0-19.8 deg, tilt -2-4 deg, mount yaw "
        f"{camera_attitude_deg(mount)[0]:.2f} deg; 4608 x 3464 px, haze, noise, blur, k1 = {SETTINGS['k1']}")
    cache = cache_folder(args)
    skylines, extraction, rendering, failures = skylines_of_sweep(indices, truths, dsm, spec, lat, lon, cache, log,
                                                                  max(1, args.workers))
    if rendering:
        log(f"rendered {len(rendering)} photos, {np.mean(rendering):.1f} s each"
            + (f"; cached in {cache}" if cache else ""))
    else:
        log(f"skylines read from the cache {cache}")

    # Estimation: half-resolution DSM, camera without the distortion.
    half = downsample(dsm, 2)
    t = time.perf_counter()
    half.drawn()
    log(f"half-resolution DSM ({half.shape[0]} x {half.shape[1]} cells of {half.cell_size_m:g} m): its "
        f"cubic surface sampled at {half.drawn().cell_size_m:g} m in {time.perf_counter() - t:.1f} s")
    elements = skyline_elements(half, lat, lon, alt, config_full)
    camera = Camera.from_pose(replace(spec, distortion=Distortion()), lat, lon, alt,
                              camera_attitude(0.0, 0.0, 0.0), SETTINGS["refraction"])
    estimator = AttitudeEstimator(elements, camera, EstimateConfig())
    usable = [i for i in indices if i in skylines]
    estimator.estimate(skylines[usable[0]])  # compile the kernel before timing

    def track(chosen_estimator, results=None):
        """The sequence; the milliseconds of the frames that stayed in tracking only (a
        frame that lost track and searched globally again is counted in ``modes``)."""
        errors, milliseconds, guess = [], [], None
        for i in usable:
            try:
                result = chosen_estimator.estimate(skylines[i], guess)
            except BadInputError as error:
                log(f"  image {i}: {error}")
                errors.append(np.full(3, np.nan))
                if results is not None:
                    results.append(None)
                continue
            errors.append(angle_errors(result, truths[i]))
            if results is not None:
                results.append(result)
            if result.mode == "tracking":
                milliseconds.append(1e3 * result.seconds)
            guess = AttitudeGuess.from_estimate(result)
        return np.array(errors), milliseconds

    tracked_results: list = []
    tracked, track_ms = track(estimator, tracked_results)
    modes = [r.mode if r is not None else "failed" for r in tracked_results]
    n_tracking = modes.count("tracking")
    n_retracked = modes[1:].count("global")  # lost track: searched globally again
    n_track_failed = modes.count("failed")
    residuals = np.array([r.residual_px for r in tracked_results if r is not None])
    verdicts = {v: sum(1 for r in tracked_results if r is not None and r.verdict == v)
                for v in ("ok", "doubtful", "rejected")}

    # extraction timed in this run (the cache keeps skylines, not the 16 MP photos): a
    # few photos of the sweep rendered afresh and detected
    timed = [int(i) for i in indices[:: max(1, len(indices) // 5)][:5]]
    _start_worker(dsm, spec, lat, lon)
    extraction_now = [_render_and_detect((i, truths[i].as_matrix()))[6] for i in timed]
    global_errors, global_ms = [], []
    for i in usable:
        try:
            result = estimator.estimate(skylines[i])
        except BadInputError:
            global_errors.append(np.full(3, np.nan))
            continue
        global_errors.append(angle_errors(result, truths[i]))
        global_ms.append(1e3 * result.seconds)
    global_errors = np.array(global_errors)
    yaw_ok = np.abs(np.nan_to_num(global_errors[:, 2], nan=180.0)) < YAW_SUCCESS_DEG
    success = float(np.sum(yaw_ok) / len(indices))  # failed detections count as failures

    finite = np.isfinite(tracked).all(axis=1)
    sigma = np.std(tracked[finite], axis=0, ddof=1)
    bias = np.mean(tracked[finite], axis=0)
    log("")
    log(f"tracked sequence ({finite.sum()} of {len(indices)} images with all three angles):")
    log("            sigma_deg   bias_deg   max|err|_deg   thesis sigma")
    for name, s, b, m, thesis in zip(("roll", "pitch", "yaw"), sigma, bias,
                                     np.max(np.abs(tracked[finite]), axis=0), (0.037, 0.015, 0.018)):
        log(f"  {name:6s}  {s:10.4f} {b:10.4f} {m:12.4f}   {thesis:8.3f}")
    log(f"global yaw search from scratch: right (< {YAW_SUCCESS_DEG} deg) in {np.sum(yaw_ok)} of "
        f"{len(indices)} images; {np.mean(global_ms):.1f} ms per image (thesis: 63 ms, Matlab)")
    log(f"tracking: {np.mean(track_ms):.2f} ms per image over the {n_tracking} frames that stayed in "
        f"tracking ({n_retracked} lost track and searched globally, {n_track_failed} failed, the first "
        f"global); extraction (16 MP, thesis detector, timed in this run on {len(timed)} photos): "
        f"{1e3 * np.mean(extraction_now):.0f} ms per image; load average while timing "
        f"{os.getloadavg()[0]:.1f} on {os.cpu_count()} cores")
    log(f"verdicts of the tracked sequence: {verdicts}; residual median {np.median(residuals):.3f} px, "
        f"95th percentile {np.percentile(residuals, 95):.3f} px, max {residuals.max():.3f} px")
    if failures:
        log(f"no skyline detected in {len(failures)} images: {failures[:10]}")
    # The same sequence with the full-resolution DSM (what the half resolution costs), and
    # with the half-resolution one the thesis's way (what the drawn surface and the weights
    # bring, together and alone).
    equal_weights = EstimateConfig(dsm_sigma_cells=0.0, dsm_roughness_factor=0.0)
    elements_bilinear = skyline_elements(half.with_surface("bilinear"), lat, lon, alt, config_full)
    variants = [
        ("the full-resolution (10 m) DSM", elements_full, EstimateConfig()),
        ("half resolution the thesis's way (bilinear, equal weights)", elements_bilinear, equal_weights),
        ("half resolution, cubic surface, equal weights", elements, equal_weights),
        ("half resolution, cubic surface, distance weights only", elements,
         EstimateConfig(dsm_roughness_factor=0.0)),
        ("half resolution, bilinear, weighted", elements_bilinear, EstimateConfig()),
    ]
    for name, variant_elements, variant_config in variants:
        errors, _ = track(AttitudeEstimator(variant_elements, camera, variant_config))
        ok = np.isfinite(errors).all(axis=1)
        log(f"with {name}: sigma roll/pitch/yaw "
            + " / ".join(f"{v:.4f}" for v in np.std(errors[ok], axis=0, ddof=1))
            + " deg, bias " + " / ".join(f"{v:+.4f}" for v in np.mean(errors[ok], axis=0)) + " deg")

    # Calibration on every tenth usable image, from the data sheet: what the sweep tells.
    subset = usable[::10] if len(usable) > 30 else usable
    t = time.perf_counter()
    calibration = calibrate_sweep([skylines[i] for i in subset], pans[subset], tilts[subset], elements, camera,
                                  CalibrationConfig(fit_k1=True))
    m_yaw, m_pitch, m_roll = calibration.mount_deg
    t_yaw, t_pitch, t_roll = camera_attitude_deg(mount)
    log(f"calibration ({len(subset)} images, {time.perf_counter() - t:.1f} s): fx {calibration.intrinsics.fx:.1f} "
        f"px (true {spec.intrinsics.fx:.1f}), k1 {calibration.distortion.k1:.4f} (true {SETTINGS['k1']}), mount "
        f"error yaw {m_yaw - t_yaw:+.4f}, pitch {m_pitch - t_pitch:+.4f}, roll {m_roll - t_roll:+.4f} deg; "
        f"residual {calibration.residual_px:.2f} px (from {calibration.initial_residual_px:.2f})")

    ir = {}
    try:
        from seacam.attitude.skyline import evaluate_ir_horizon
    except ImportError:
        try:
            from seacam.attitude.skyline.ir_eval import evaluate_ir_horizon
        except ImportError:
            evaluate_ir_horizon = None
    if evaluate_ir_horizon is not None:
        t = time.perf_counter()
        ir = evaluate_ir_horizon(IR_DATA)
        log(f"IR horizons ({ir.get('ir_horizon_n_images')} real images, {time.perf_counter() - t:.0f} s): mean "
            f"|err| {ir['ir_horizon_mean_abs_err_px']:.2f} px, within 3 px {ir['ir_horizon_within_3px_rate']:.3f}")
    else:
        log("IR horizons: evaluate_ir_horizon is not available")
    log(f"total {time.perf_counter() - t_start:.0f} s")

    def r(x, n=5):
        return None if x is None or not math.isfinite(x) else round(float(x), n)

    summary = {
        "sigma_roll_deg": r(sigma[0]), "sigma_pitch_deg": r(sigma[1]), "sigma_yaw_deg": r(sigma[2]),
        "bias_roll_deg": r(bias[0]), "bias_pitch_deg": r(bias[1]), "bias_yaw_deg": r(bias[2]),
        "global_yaw_success_rate": r(success, 4),
        "ms_per_image_tracking": r(float(np.mean(track_ms)), 3),
        "tracking_frames": n_tracking, "tracking_lost_frames": n_retracked,
        "tracking_failed_frames": n_track_failed,
        "ms_per_image_global": r(float(np.mean(global_ms)), 3),
        "ms_per_image_extraction": r(1e3 * float(np.mean(extraction_now)), 2),
        "extraction_timed_images": len(timed),
        "skyline_elements_s": r(skyline_elements_s, 4),
        "skyline_elements_cold_s": r(skyline_elements_cold_s, 4),
        "residual_px_median": r(float(np.median(residuals)), 4),
        "residual_px_p95": r(float(np.percentile(residuals, 95)), 4),
        "verdicts": verdicts,
        "ir_horizon_mean_abs_err_px": r(ir.get("ir_horizon_mean_abs_err_px"), 3),
        "ir_horizon_within_3px_rate": r(ir.get("ir_horizon_within_3px_rate"), 4),
    }
    print(json.dumps(summary), flush=True)
    return summary


if __name__ == "__main__":
    main(sys.argv[1:])
    sys.exit(0)
