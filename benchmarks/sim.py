"""Sea-scene rendering speed on one core: thermal frames (FLIR Tau2, 640 x 512) and
visible frames (DJI FC350, 3840 x 2160), each with the four thesis objects in view, from
the built-in scenes; the time split into the sea/sky kernel, objects and truth, sensor.

    python benchmarks/sim.py [--quick] [--thermal-only] [--figures DIR]

``--realism [--plot F.png]`` also puts real and simulated infrared sea frames through the same horizon
detector (seacam.attitude's detect_skyline) against their truths, and compares the sea
background's spatial power-spectrum slope and grey-level spread (real: shared/data
ir-horizon; simulated: the thermal scenes). ``--figures DIR`` also writes the sample frames of docs/sim.md (each built-in scene, and a
simulated thermal frame beside real LWIR sea and UAV frames from shared/data).

Last line: JSON with thermal_fps and visible_fps (aims: 50 and 2), the per-stage
milliseconds, and the sensor model alone on the same image sizes as a baseline.
"""

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "NUMBA_NUM_THREADS"):
    os.environ[_var] = "1"

import argparse  # noqa: E402
import json  # noqa: E402
import time  # noqa: E402

import cv2  # noqa: E402
import numpy as np  # noqa: E402

from seacam.sim import thermal, visible  # noqa: E402
from seacam.sim.render import SceneRenderer  # noqa: E402
from seacam.sim.scene_file import load_scene  # noqa: E402
from seacam.sim.sensor import SensorModel  # noqa: E402
from seacam.sim.truth import frame_truth  # noqa: E402

cv2.setNumThreads(1)


def frames_with_objects(scene, renderer, wanted, start, stop, step):
    """Frame indices in [start, stop) whose view holds at least ``wanted`` objects."""
    from seacam.sim.frame import object_views

    found = []
    for index in range(start, stop, step):
        t = scene.frame_time_s(index)
        if len(object_views(scene, scene.camera_at(t), t)) >= wanted:
            found.append(index)
    return found


def time_render(renderer, module, indices, scene):
    """Mean seconds per frame (wall and this process's CPU: on a shared machine the CPU
    time is the steadier figure), and per stage: the kernel (wall), the rest of the frame,
    truth; and the CPU seconds of the objects (silhouettes, coverage, wave visibility,
    compositing), the motion path and the sensor model inside the render (``stages``)."""
    kernel = {"s": 0.0}
    stages = {"objects": 0.0, "motion": 0.0, "sensor": 0.0}
    original = module._shade

    def timed(*args):
        start = time.perf_counter()
        original(*args)
        kernel["s"] += time.perf_counter() - start

    def cpu_timed(owner, name, stage):
        function = getattr(owner, name)

        def wrapper(*args, **kwargs):
            start = time.process_time()
            try:
                return function(*args, **kwargs)
            finally:
                stages[stage] += time.process_time() - start

        setattr(owner, name, wrapper)
        return owner, name, function

    module._shade = timed
    restore = [cpu_timed(module, "object_views", "objects"), cpu_timed(module, "composite", "objects"),
               cpu_timed(module, "motion_path_px", "motion"), cpu_timed(SensorModel, "apply", "sensor")]
    try:
        truth_s, objects = 0.0, []
        start, cpu = time.perf_counter(), time.process_time()
        for index in indices:
            frame = renderer.render(index)
            t0 = time.perf_counter()
            frame_truth(scene, index, frame, "x.png", "x_labels.png")
            truth_s += time.perf_counter() - t0
            objects.append(len(frame.views))
        total, cpu = time.perf_counter() - start, time.process_time() - cpu
    finally:
        module._shade = original
        for owner, name, function in restore:
            setattr(owner, name, function)
    n = len(indices)
    return total / n, kernel["s"] / n, truth_s / n, float(np.mean(objects)), cpu / n, {k: v / n for k, v in
                                                                                     stages.items()}


def thermal_stages(renderer, indices, scene):
    """CPU milliseconds per thermal frame in each stage (this process's CPU time, steadier
    than the wall clock on a shared machine): the frame's geometry (rays, horizon), the
    wave tiles at the frame's time, the sea/sky kernel, the label mask, the objects
    (silhouettes, coverage, wave visibility, compositing), land, the motion path, the
    sensor model, truth, and the whole frame with its truth (``frame``)."""
    from seacam.sim import thermal as module

    stages = dict.fromkeys(("geometry", "wave_tiles", "kernel", "labels", "objects", "land", "motion", "sensor",
                            "truth"), 0.0)
    wrapped = [(module, "frame_geometry", "geometry"), (module, "wave_tiles", "wave_tiles"),
               (module, "_shade", "kernel"), (module, "sea_labels", "labels"), (module, "object_views", "objects"),
               (module, "composite", "objects"), (module, "draw_land", "land"), (module, "motion_path_px", "motion"),
               (SensorModel, "apply", "sensor")]
    originals = [(owner, name, getattr(owner, name)) for owner, name, _ in wrapped]

    def timer(function, stage):  # an exception ends the benchmark: no figure to keep then
        def wrapper(*args, **kwargs):
            start = time.process_time()
            result = function(*args, **kwargs)
            stages[stage] += time.process_time() - start
            return result
        return wrapper

    for (owner, name, stage), (_, _, function) in zip(wrapped, originals):
        setattr(owner, name, timer(function, stage))
    try:
        start = time.process_time()
        for index in indices:
            frame = renderer.render(index)
            t0 = time.process_time()
            frame_truth(scene, index, frame, "x.png", "x_labels.png")
            stages["truth"] += time.process_time() - t0
        stages["frame"] = time.process_time() - start
    finally:
        for owner, name, function in originals:
            setattr(owner, name, function)
    return {k: v * 1e3 / len(indices) for k, v in stages.items()}


def sensor_alone(scene, shape, repeats):
    """Seconds (wall, this process's CPU) of the sensor model the renderers use (its noise
    drawn as a stream) on one image."""
    from dataclasses import replace

    sensor = replace(scene.sensor, noise_draw="stream")
    image = np.random.default_rng(0).random(shape, dtype=np.float32)
    rng = np.random.default_rng(1)
    start, cpu = time.perf_counter(), time.process_time()
    for _ in range(repeats):
        sensor.apply(image, rng)
    return (time.perf_counter() - start) / repeats, (time.process_time() - cpu) / repeats


def _stretch(image):
    """16-bit or 8-bit grey/RGB -> 8-bit BGR for a picture (0.5-99.5 % stretch for grey)."""
    if image.ndim == 2:
        lo, hi = np.percentile(image, [0.5, 99.5])
        grey = np.clip((image.astype(np.float32) - lo) / max(hi - lo, 1.0) * 255, 0, 255).astype(np.uint8)
        return cv2.cvtColor(grey, cv2.COLOR_GRAY2BGR)
    return np.ascontiguousarray(image[:, :, ::-1])


def _fit(image, width):
    return cv2.resize(image, (width, int(round(image.shape[0] * width / image.shape[1]))),
                      interpolation=cv2.INTER_AREA)


def write_figures(folder):
    """Sample frames of every built-in scene, and sim thermal next to real thermal frames."""
    from pathlib import Path

    from seacam.io import data_dir

    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    picks = {"visible-flight": 1900, "thermal-flight": None, "aerostat-ice": 0, "vibration-5um": 0,
             "vibration-40um": 0, "coast-tromso": 0, "brash-ice": 0}
    thermal_frame = None
    for name, index in picks.items():
        scene = load_scene(name)
        renderer = SceneRenderer(scene)
        if index is None:
            index = frames_with_objects(scene, renderer, 4, 0, 120, 1)[0]
        frame = renderer.render(index)
        picture = _stretch(frame.image)
        if name.startswith("vibration"):  # the boat, enlarged: the blur is a few pixels
            u0, v0, u1, v1 = (int(x) for x in next(v for v in frame.views if v.obj.cls == "boat").outline.bounds)
            crop = picture[max(v0 - 40, 0):v1 + 40, max(u0 - 40, 0):u1 + 40]
            picture = cv2.resize(crop, None, fx=2, fy=2, interpolation=cv2.INTER_NEAREST)
        else:
            picture = _fit(picture, 960)
        cv2.imwrite(str(folder / f"sim_{name}.png"), picture)
        if name == "thermal-flight":
            thermal_frame = frame.image
    real_ir = sorted((data_dir() / "ir-horizon" / "images").glob("*.png"))
    real_uav = sorted((data_dir() / "hit-uav" / "images").glob("1_1*_90_*.jpg"))
    shore = SceneRenderer(load_scene(REALISM_SCENE)).render(0).image

    def real(path):
        return _fit(_stretch(cv2.imread(str(path), cv2.IMREAD_GRAYSCALE)), 480)

    # pairs of the same kind: a shore view of the horizon, then a UAV looking down
    panels = [_fit(_stretch(shore), 480), real(real_ir[0]), _fit(_stretch(thermal_frame), 480), real(real_uav[0])]
    height = max(p.shape[0] for p in panels)
    row = np.hstack([np.pad(p, ((0, height - p.shape[0]), (0, 8), (0, 0)), constant_values=255) for p in panels])
    cv2.imwrite(str(folder / "sim_thermal_vs_real.png"), row)


REALISM_SCENE = "shore-horizon"  # built in: like the InfML-HDD frames, from the shore at the horizon
REAL_SIZE = (384, 288)  # the InfML-HDD frames' size: the simulated ones are resampled to it


def _radial_spectrum(patch):
    """Radially averaged power spectrum (K,) of a patch (mean removed, Hann window) at
    radii 1..K in frequency cells, and the log-log slope fitted over radii 2..K/2."""
    patch = patch.astype(np.float64) - patch.mean()
    power = np.abs(np.fft.fftshift(np.fft.fft2(patch * np.hanning(patch.shape[0])[:, None]
                                               * np.hanning(patch.shape[1])[None, :]))) ** 2
    cy, cx = np.array(power.shape) // 2
    yy, xx = np.indices(power.shape)
    radius = np.hypot(yy - cy, xx - cx).astype(int)
    sums = np.bincount(radius.ravel(), power.ravel())
    counts = np.bincount(radius.ravel())
    radial = sums[1:min(cy, cx)] / counts[1:min(cy, cx)]
    k = np.arange(1, len(radial) + 1)
    keep = (k >= 2) & (k <= len(radial) // 2)
    return radial, float(np.polyfit(np.log(k[keep]), np.log(radial[keep]), 1)[0])


def _radial_slope(patch):
    """Log-log slope of the radially averaged power spectrum of a patch (mean removed)."""
    return _radial_spectrum(patch)[1]


HORIZON_OFFSETS = np.arange(-12.0, 12.01, 0.25)  # rows about the true horizon for its profile


def _horizon_profile(image, horizon_rows):
    """The grey level across the horizon (len(HORIZON_OFFSETS),): at each offset from the
    true horizon row, the median over the columns (linear between rows)."""
    rows = np.arange(image.shape[0], dtype=np.float64)
    columns = [np.interp(horizon_rows[c] + HORIZON_OFFSETS, rows, image[:, c].astype(np.float64))
               for c in range(image.shape[1]) if np.isfinite(horizon_rows[c])]
    return np.median(np.array(columns), axis=0)


def _sky_to_sea(profile):
    """A horizon profile as the share of the way from the sky (offsets -12 ... -6) to the
    sea (+6 ... +12); None where the two differ by less than a grey level."""
    sky = profile[HORIZON_OFFSETS <= -6.0].mean()
    sea = profile[HORIZON_OFFSETS >= 6.0].mean()
    return None if abs(sea - sky) < 1.0 else (profile - sky) / (sea - sky)


def _edge_width_px(profile):
    """Rows over which a horizon profile goes from 10 % to 90 % of the way from the sky
    to the sea (:func:`_sky_to_sea`); NaN where the two do not differ."""
    share = _sky_to_sea(profile)
    if share is None:
        return float("nan")
    step = HORIZON_OFFSETS[1] - HORIZON_OFFSETS[0]
    return float(np.sum((share > 0.1) & (share < 0.9)) * step)


def plot_realism(patches, path, profiles=None):
    """The sea patches' radial power spectra (median over images, each normalised to its
    total power) and grey-level histograms (each patch about its own mean), real
    against simulated."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    layout = [["real", "sim"], ["spectrum", "histogram"]] + ([["horizon", "horizon"]] if profiles else [])
    fig, axes = plt.subplot_mosaic(layout, figsize=(10, 8.4 if profiles else 5.6),
                                   height_ratios=[1, 2.2] + ([2.0] if profiles else []))
    left, right = axes["spectrum"], axes["histogram"]
    for (name, found), key in zip(patches.items(), ("real", "sim")):
        axes[key].imshow(found[len(found) // 2], cmap="gray", vmin=0, vmax=255, interpolation="nearest")
        axes[key].set_title(f"{name}: a patch", fontsize=9)
        axes[key].axis("off")
    for (name, found), colour in zip(patches.items(), ("tab:blue", "tab:orange")):
        spectra = np.array([(lambda r: r / r.sum())(_radial_spectrum(p)[0]) for p in found])
        slopes = [_radial_spectrum(p)[1] for p in found]
        k = np.arange(1, spectra.shape[1] + 1)
        left.loglog(k, np.median(spectra, axis=0), color=colour,
                    label=f"{name} ({len(found)} patches, slope {np.median(slopes):.2f})")
        left.fill_between(k, *np.percentile(spectra, [25, 75], axis=0), color=colour, alpha=0.2)
        grey = np.concatenate([(p.astype(np.float64) - p.mean()).ravel() for p in found])
        right.hist(grey, bins=np.arange(-40.5, 41.5, 1.0), density=True, histtype="step", color=colour,
                   label=f"{name} (std {np.median([p.std() for p in found]):.1f})")
    left.axvspan(2, 15, color="0.9", zorder=0)
    left.set(xlabel="radius, frequency cells of the 64 x 256 patch", ylabel="power (share of the total)",
             title="sea patch 8 rows below the horizon: spectrum")
    right.set(xlabel="grey level - patch mean (8 bit, 0.5-99.5 % stretch)", ylabel="density",
              title="grey-level histogram")
    left.legend(fontsize=8)
    right.legend(fontsize=8)
    for (name, found), colour in zip((profiles or {}).items(), ("tab:blue", "tab:orange")):
        # each profile from its sky (0) to its sea (1), so that real and simulated steps compare
        shares = [share for share in map(_sky_to_sea, found) if share is not None]
        widths = [_edge_width_px(p) for p in found]
        axes["horizon"].plot(HORIZON_OFFSETS, np.median(shares, axis=0), color=colour,
                             label=f"{name} (10-90 % width {np.nanmedian(widths):.2f} px)")
        axes["horizon"].fill_between(HORIZON_OFFSETS, *np.percentile(shares, [25, 75], axis=0), color=colour,
                                     alpha=0.2)
    if profiles:
        axes["horizon"].set(xlabel="rows from the true horizon (384 px wide frames; + is down)",
                            ylabel="sky 0 ... sea 1", title="across the horizon: median over columns")
        axes["horizon"].legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def realism(plot=None):
    """Horizon-detection error and background statistics, real against simulated
    (``plot``: also a picture of the patches' spectra and histograms, :func:`plot_realism`)."""
    from seacam.attitude.skyline.detect import detect_skyline
    from seacam.errors import SeacamError
    from seacam.io import data_dir

    folder = data_dir() / "ir-horizon"
    real_errors, real_slopes, real_spread, real_patches, sim_patches = [], [], [], [], []
    real_profiles, sim_profiles = [], []
    for line in (folder / "horizon_truth.jsonl").read_text().splitlines():
        record = json.loads(line)
        image = cv2.imread(str(folder / record["image"]), cv2.IMREAD_GRAYSCALE)
        truth = np.interp(np.arange(image.shape[1]), record["x"], record["y"])
        try:
            found = detect_skyline(image)
            real_errors.append(float(np.median(np.abs(np.interp(np.arange(image.shape[1]), found.columns,
                                                                  found.rows) - truth))))
        except SeacamError:
            real_errors.append(float("inf"))
        real_profiles.append(_horizon_profile(image, truth))
        below = int(truth.max()) + 8
        patch = image[below:below + 64, :256] if image.shape[0] - below >= 64 else None
        if patch is not None:
            real_patches.append(patch)
            real_slopes.append(_radial_slope(patch))
            real_spread.append(float(np.std(patch) / max(np.mean(patch), 1.0)))
    scene = load_scene(REALISM_SCENE)
    renderer = SceneRenderer(scene)
    sim_errors, sim_slopes, sim_spread = [], [], []
    for index in range(scene.frames):
        frame = renderer.render(index)
        # the real frames' size and 8-bit stretch (their 8-bit PNGs), the truth scaled with them
        scale = REAL_SIZE[0] / frame.image.shape[1]
        image = cv2.resize(_stretch(frame.image)[:, :, 0], (REAL_SIZE[0], int(round(frame.image.shape[0] * scale))),
                           interpolation=cv2.INTER_AREA)
        columns = (np.arange(image.shape[1]) + 0.5) / scale - 0.5
        horizon = np.interp(columns, np.arange(len(frame.horizon_v)), frame.horizon_v)
        horizon = (horizon + 0.5) * scale - 0.5
        truth_columns = np.flatnonzero(np.isfinite(horizon))
        if len(truth_columns) < image.shape[1] // 2:
            continue
        try:
            found = detect_skyline(image)
            rows = np.interp(truth_columns, found.columns, found.rows)
            sim_errors.append(float(np.median(np.abs(rows - horizon[truth_columns]))))
        except SeacamError:
            sim_errors.append(float("inf"))
        sim_profiles.append(_horizon_profile(image, horizon))
        below = int(np.nanmax(horizon)) + 8
        if image.shape[0] - below >= 64:
            patch = image[below:below + 64, :256]
            sim_patches.append(patch)
            sim_slopes.append(_radial_slope(patch))
            sim_spread.append(float(np.std(patch) / max(np.mean(patch), 1.0)))
    nadir = load_scene("thermal-flight")
    nadir_frame = SceneRenderer(nadir).render(60)
    sea = _stretch(nadir_frame.image)[:, :, 0]
    nadir_slope = _radial_slope(sea[128:384, 192:448])

    if plot:
        names = ("real (InfML-HDD, from the shore)", f"simulated ({REALISM_SCENE})")
        plot_realism(dict(zip(names, (real_patches, sim_patches))), plot,
                     dict(zip(names, (real_profiles, sim_profiles))))

    def within(errors, px):
        return float(np.mean(np.asarray(errors) <= px)) if errors else None

    return {
        "real_horizon_median_error_px": float(np.median(real_errors)), "real_within_2px": within(real_errors, 2),
        "sim_horizon_median_error_px": float(np.median(sim_errors)) if sim_errors else None,
        "sim_within_2px": within(sim_errors, 2), "real_images": len(real_errors), "sim_images": len(sim_errors),
        "real_sea_spectrum_slope": float(np.median(real_slopes)), "sim_sea_spectrum_slope": float(np.median(sim_slopes)),
        "sim_nadir_sea_spectrum_slope": nadir_slope,
        "real_sea_relative_std": float(np.median(real_spread)), "sim_sea_relative_std": float(np.median(sim_spread)),
        "real_horizon_edge_px": float(np.nanmedian([_edge_width_px(p) for p in real_profiles])),
        "sim_horizon_edge_px": float(np.nanmedian([_edge_width_px(p) for p in sim_profiles])) if sim_profiles else None,
    }


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="fewer frames")
    parser.add_argument("--figures", help="also write the docs' sample frames into this folder")
    parser.add_argument("--realism", action="store_true", help="also compare with real infrared sea frames")
    parser.add_argument("--thermal-only", action="store_true", help="time the thermal frames alone (their stages' "
                                                                      "CPU ms), not the visible ones")
    parser.add_argument("--plot", help="with --realism: a picture (PNG) of the real and simulated sea patches' "
                                       "spectra and grey-level histograms")
    args = parser.parse_args()
    extra = {}
    if args.realism:
        extra = realism(args.plot)
        print("realism: " + ", ".join(f"{k} {v:.3g}" if isinstance(v, float) else f"{k} {v}"
                                      for k, v in extra.items()))
    if args.figures:
        write_figures(args.figures)
    n_thermal, n_visible = (10, 2) if args.quick else (60, 6)

    scene_t = load_scene("thermal-flight")
    renderer_t = SceneRenderer(scene_t)
    pass_t = frames_with_objects(scene_t, renderer_t, 4, 0, 120, 1)
    indices_t = [pass_t[i % len(pass_t)] for i in range(n_thermal)]
    # compile / warm up the render and its truth: the truth's first call loads its numba
    # kernels and pyproj (~1.7 s), which is not a frame's cost
    frame_truth(scene_t, indices_t[0], renderer_t.render(indices_t[0]), "x.png", "x_labels.png")
    t_frame, t_kernel, t_truth, t_objects, t_cpu, t_stages = time_render(renderer_t, thermal, indices_t, scene_t)
    t_profile = thermal_stages(renderer_t, indices_t, scene_t)
    print("thermal CPU ms per frame by stage: " + ", ".join(f"{k} {v:.2f}" for k, v in t_profile.items()))
    profile_json = {f"thermal_stage_{k}_cpu_ms": round(v, 2) for k, v in t_profile.items()}
    if args.thermal_only:
        print(json.dumps({"thermal_fps": round(1 / t_frame, 2), "thermal_cpu_fps": round(1 / t_cpu, 2),
                          "thermal_ms": round(t_frame * 1e3, 2), "thermal_kernel_ms": round(t_kernel * 1e3, 2),
                          "thermal_truth_ms": round(t_truth * 1e3, 2), "thermal_objects": t_objects,
                          **{f"thermal_{k}_cpu_ms": round(v * 1e3, 2) for k, v in t_stages.items()},
                          **profile_json, **extra}))
        return

    scene_v = load_scene("visible-flight")
    renderer_v = SceneRenderer(scene_v)
    pass_v = frames_with_objects(scene_v, renderer_v, 4, 1500, 2000, 50)
    indices_v = [pass_v[i % len(pass_v)] for i in range(n_visible)]
    frame_truth(scene_v, indices_v[0], renderer_v.render(indices_v[0]), "x.png", "x_labels.png")
    v_frame, v_kernel, v_truth, v_objects, v_cpu, v_stages = time_render(renderer_v, visible, indices_v, scene_v)

    sensor_t, sensor_t_cpu = sensor_alone(scene_t, (512, 640), 10)
    sensor_v, sensor_v_cpu = sensor_alone(scene_v, (2160, 3840, 3), 2)
    print(f"thermal 640 x 512: {1 / t_frame:6.1f} fps ({t_frame * 1e3:.1f} ms: kernel {t_kernel * 1e3:.1f}, "
          f"truth {t_truth * 1e3:.1f}; sensor alone {sensor_t * 1e3:.1f} ms), {t_objects:.1f} objects; "
          f"{1 / t_cpu:.1f} CPU fps, CPU ms: objects {t_stages['objects'] * 1e3:.1f}, motion "
          f"{t_stages['motion'] * 1e3:.1f}, sensor {t_stages['sensor'] * 1e3:.1f}")
    print(f"visible 3840 x 2160: {1 / v_frame:6.2f} fps ({v_frame * 1e3:.0f} ms: kernel {v_kernel * 1e3:.0f}, "
          f"truth {v_truth * 1e3:.0f}; sensor alone {sensor_v * 1e3:.0f} ms), {v_objects:.1f} objects; "
          f"{1 / v_cpu:.2f} CPU fps, CPU ms: objects {v_stages['objects'] * 1e3:.0f}, motion "
          f"{v_stages['motion'] * 1e3:.0f}, sensor {v_stages['sensor'] * 1e3:.0f}")
    print(json.dumps({
        "thermal_fps": round(1 / t_frame, 2), "visible_fps": round(1 / v_frame, 3),
        "thermal_ms": round(t_frame * 1e3, 2), "thermal_kernel_ms": round(t_kernel * 1e3, 2),
        "thermal_truth_ms": round(t_truth * 1e3, 2), "thermal_sensor_alone_ms": round(sensor_t * 1e3, 2),
        "thermal_sensor_alone_cpu_ms": round(sensor_t_cpu * 1e3, 2),
        "thermal_objects": t_objects, "thermal_cpu_fps": round(1 / t_cpu, 2), "visible_cpu_fps": round(1 / v_cpu, 3),
        "visible_ms": round(v_frame * 1e3, 1), "visible_kernel_ms": round(v_kernel * 1e3, 1),
        "visible_truth_ms": round(v_truth * 1e3, 1), "visible_sensor_alone_ms": round(sensor_v * 1e3, 1),
        "visible_sensor_alone_cpu_ms": round(sensor_v_cpu * 1e3, 1),
        "visible_objects": v_objects, "frames": [n_thermal, n_visible],
        **{f"thermal_{k}_cpu_ms": round(v * 1e3, 2) for k, v in t_stages.items()},
        **{f"visible_{k}_cpu_ms": round(v * 1e3, 1) for k, v in v_stages.items()}, **profile_json, **extra,
    }))


if __name__ == "__main__":
    main()
