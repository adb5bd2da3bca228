"""Skyline elements (thesis 3.2.1) and skyline photos: speed and accuracy.

    python benchmarks/skyline_elements.py [--quick]

1. Speed: 2000 profiles over a generated 5000 x 5000 DSM (10 m cells, 50 km), camera at
   sea near the centre at 50 m and high above all terrain at 1,200 m (no early stop), one
   core; both paths (exact geodesic, corrected grid line).
2. Sampling: on a 100 m grid, nearest-cell samples at cell steps (the thesis's Bresenham)
   and bilinear samples every half cell against the exact maxima of the bilinear surface
   (the default): std over azimuth of the skyline's elevation difference; also against
   the 10 m grid the 100 m one was averaged from.
3. True azimuths: the corrected-grid path against the exact geodesic on the real DEM
   N69E018 in UTM 33 (~150 km off the central meridian): path and element azimuth errors.
4. Photos: render time of a 4608 x 3464 (16 MP) skyline photo with the table 3.1 camera.

Human summary first; the last stdout line is one JSON object of named figures.
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import time
from pathlib import Path

import cv2
import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "src"))

from seacam.terrain import Dsm, downsample, generate_dsm, read_dsm  # noqa: E402
from seacam.terrain.skyline_elements import SkylineConfig, profile_nodes, skyline_elements  # noqa: E402
from seacam.geometry import GEOD, camera_attitude, crs_to_geodetic, load_camera  # noqa: E402
from seacam.geometry.camera import Camera  # noqa: E402
from seacam.geometry.geodesy import transformer  # noqa: E402
from seacam.sim import SensorModel, SkylineRenderer  # noqa: E402
from seacam.geometry import Distortion  # noqa: E402
from seacam.io.data import data_dir  # noqa: E402

SHARED = data_dir()  # $SEACAM_DATA, else ../shared/data


def timed(function, repeats: int) -> tuple[float, float, object]:
    """Median wall and CPU (this process) time of ``repeats`` calls after a warm-up call.

    Everything here runs on one thread (numba without parallel, OpenCV set to one thread),
    so CPU time is one core's work; on a shared machine it is steadier than wall time.
    """
    result = function()
    wall, cpu = [], []
    for _ in range(repeats):
        start, start_cpu = time.perf_counter(), time.process_time()
        result = function()
        wall.append(time.perf_counter() - start)
        cpu.append(time.process_time() - start_cpu)
    return statistics.median(wall), statistics.median(cpu), result


def sea_cell_near_centre(dsm: Dsm) -> tuple[float, float]:
    rows, cols = dsm.shape
    half = min(200, rows // 2, cols // 2)
    window = dsm.heights_m[rows // 2 - half:rows // 2 + half, cols // 2 - half:cols // 2 + half]
    candidates = np.argwhere(window == 0)
    centre = np.array(window.shape) / 2
    r, c = candidates[np.argmin(np.hypot(*(candidates - centre).T))] + [rows // 2 - half, cols // 2 - half]
    lat, lon = crs_to_geodetic(*dsm.xy_of(r, c), dsm.crs)
    return float(lat), float(lon)


def speed(quick: bool) -> dict:
    dsm = generate_dsm(5000, 10.0, seed=1)
    lat, lon = sea_cell_near_centre(dsm)
    repeats = 3 if quick else 7
    out = {}
    for name, alt, path in (("skyline_elements_s", 50.0, "geodesic"), ("skyline_elements_high_s", 1200.0, "geodesic"),
                            ("skyline_elements_grid_path_s", 50.0, "grid")):
        seconds, cpu, elements = timed(lambda: skyline_elements(dsm, lat, lon, alt, SkylineConfig(path=path)),
                                       repeats)
        out[name] = seconds
        out[name.replace("_s", "_cpu_s")] = cpu
        print(f"  {name:32s} {seconds * 1e3:7.1f} ms wall, {cpu * 1e3:7.1f} ms CPU  (2000 profiles, 5000 x 5000 DSM, camera {alt:g} m, "
              f"{path} path; farthest element {elements.ground_distance_m.max() / 1e3:.1f} km)")
    return out


def sampling(quick: bool) -> dict:
    # open water for 5 km around the camera: skyline elements 5-25 km away, as in the thesis
    fine = generate_dsm(3000 if quick else 5000, 10.0, seed=2, sea_radius_m=5000.0)
    coarse = downsample(fine, 10)  # a 100 m grid of block means
    lat, lon = sea_cell_near_centre(coarse)
    alt = 50.0
    cubic = skyline_elements(coarse, lat, lon, alt, SkylineConfig())  # drawn as its cell means' spline
    coarse = coarse.with_surface("bilinear")  # the sampling comparisons walk the grid itself
    exact = skyline_elements(coarse, lat, lon, alt, SkylineConfig())  # the default sampling
    nearest = skyline_elements(coarse, lat, lon, alt, SkylineConfig(step_cells=1.0, sampling="nearest"))
    half = skyline_elements(coarse, lat, lon, alt, SkylineConfig(step_cells=0.5, sampling="bilinear"))
    dense = skyline_elements(coarse, lat, lon, alt, SkylineConfig(step_cells=0.02, sampling="bilinear"))
    truth = skyline_elements(fine, lat, lon, alt, SkylineConfig())
    land = ~(exact.is_sea_horizon | nearest.is_sea_horizon)

    def std_deg(a, b):
        return float(np.degrees(np.std((a.elevation_rad - b.elevation_rad)[land])))

    out = {
        "nearest_cell_vs_bilinear_std_deg": std_deg(nearest, exact),
        "bilinear_half_cell_vs_exact_std_deg": std_deg(half, exact),
        "exact_vs_dense_bilinear_std_deg": std_deg(exact, dense),
        "nearest_cell_vs_10m_std_deg": std_deg(nearest, truth),
        "exact_vs_10m_std_deg": std_deg(exact, truth),
        "exact_vs_10m_mean_deg": float(np.degrees(np.mean((exact.elevation_rad - truth.elevation_rad)[land]))),
        "cubic_vs_10m_std_deg": std_deg(cubic, truth),
        "cubic_vs_10m_mean_deg": float(np.degrees(np.mean((cubic.elevation_rad - truth.elevation_rad)[land]))),
        "sampling_nearest_element_km": float(exact.ground_distance_m[land].min() / 1e3),
    }
    print(f"  100 m grid ({coarse.shape[0]} x {coarse.shape[1]}), camera {alt:g} m, {land.sum()} land azimuths, "
          f"elements {out['sampling_nearest_element_km']:.1f}-{exact.ground_distance_m[land].max() / 1e3:.1f} km away:")
    print(f"    nearest cell at cell steps vs exact bilinear maxima: std {out['nearest_cell_vs_bilinear_std_deg']:.4f} deg")
    print(f"    bilinear samples every 0.5 cell vs exact:            std {out['bilinear_half_cell_vs_exact_std_deg']:.4f} deg")
    print(f"    exact vs bilinear samples every 0.02 cell:            std {out['exact_vs_dense_bilinear_std_deg']:.4f} deg")
    print(f"    against the 10 m grid it was averaged from: nearest {out['nearest_cell_vs_10m_std_deg']:.4f}, "
          f"exact {out['exact_vs_10m_std_deg']:.4f} deg (the grid's resolution itself)")
    print(f"    drawn bilinear the skyline is {out['exact_vs_10m_mean_deg']:+.4f} deg off on average; drawn as the "
          f"cubic spline with the cell means {out['cubic_vs_10m_mean_deg']:+.4f} (std {out['cubic_vs_10m_std_deg']:.4f}) deg")
    return out


def true_azimuths() -> dict:
    dsm = read_dsm(SHARED / "dem" / "N69E018.hgt", target_crs="EPSG:32633")
    lat, lon, alt = 69.5919, 18.8214, 100.0
    azimuth = np.radians(np.arange(0.0, 360.0, 1.0))
    out = {}
    for path in ("geodesic", "grid"):
        rows, cols, dist = profile_nodes(dsm, lat, lon, azimuth, SkylineConfig(path=path))
        mid = [0.5 * (a[:, 1:] + a[:, :-1]) for a in (rows, cols, dist)]
        x, y = dsm.xy_of(mid[0], mid[1])
        glon, glat, _ = GEOD.fwd(np.full(mid[2].size, lon), np.full(mid[2].size, lat),
                                 np.repeat(np.degrees(azimuth), mid[2].shape[1]), mid[2].ravel())
        gx, gy = transformer("EPSG:4326", dsm.crs.to_wkt()).transform(glon, glat)
        offset = np.hypot(np.asarray(gx) - x.ravel(), np.asarray(gy) - y.ravel())
        out[f"{path}_path_max_az_err_deg"] = float(np.degrees(np.max(offset / mid[2].ravel())))
        e = skyline_elements(dsm, lat, lon, alt, SkylineConfig(path=path))
        land = ~e.is_sea_horizon
        az, _, _ = GEOD.inv(np.full(land.sum(), lon), np.full(land.sum(), lat), e.element_lon_deg[land],
                            e.element_lat_deg[land])
        error = np.abs(np.mod(az - np.degrees(e.azimuth_rad[land]) + 180.0, 360.0) - 180.0)
        out[f"{path}_element_max_az_err_deg"] = float(error.max())
        out[f"{path}_farthest_element_km"] = float(e.ground_distance_m[land].max() / 1e3)
    geodesic = skyline_elements(dsm, lat, lon, alt, SkylineConfig(path="geodesic"))
    grid = skyline_elements(dsm, lat, lon, alt, SkylineConfig(path="grid"))
    both = ~(geodesic.is_sea_horizon | grid.is_sea_horizon)
    out["grid_vs_geodesic_max_el_diff_deg"] = float(np.degrees(np.abs(geodesic.elevation_rad - grid.elevation_rad)[both].max()))
    print("  N69E018 in UTM 33 (convergence ~3.5 deg), camera in Balsfjorden at 100 m:")
    for path in ("geodesic", "grid"):
        print(f"    {path:8s} path: profile off the geodesic by <= {out[f'{path}_path_max_az_err_deg']:.5f} deg; "
              f"elements' true azimuth off by <= {out[f'{path}_element_max_az_err_deg']:.5f} deg "
              f"(to {out[f'{path}_farthest_element_km']:.1f} km)")
    print(f"    grid vs geodesic skyline: max elevation difference {out['grid_vs_geodesic_max_el_diff_deg']:.5f} deg")
    return out


def render(quick: bool) -> dict:
    dsm = generate_dsm(5000, 10.0, seed=1)
    lat, lon = sea_cell_near_centre(dsm)
    spec = load_camera("lumix-gf6-45mm")
    renderer = SkylineRenderer(dsm)
    sensor = SensorModel(noise_std=2.0, blur_sigma_px=0.8, distortion=Distortion(k1=-0.01))
    rng = np.random.default_rng(0)
    yaws = [0.0, 60.0, 150.0, 240.0] if quick else [0.0, 45.0, 90.0, 135.0, 180.0, 225.0, 270.0, 315.0]
    camera = Camera.from_pose(spec, lat, lon, 50.0, camera_attitude(yaws[0], 2.0, 0.5))
    renderer.render(camera, sensor, rng)  # JIT and buffers
    wall, cpu = [], []
    for yaw in yaws:
        camera = camera.with_attitude(camera_attitude(yaw, 2.0, 0.5))
        w, c, _ = timed(lambda: renderer.render(camera, sensor, rng), 1)
        wall.append(w)
        cpu.append(c)
    high = Camera.from_pose(spec, lat, lon, 1200.0, camera_attitude(30.0, -3.0, 0.5))
    high_wall, high_cpu, _ = timed(lambda: renderer.render(high, sensor, rng), 2)
    out = {"render_s_per_16mp": statistics.median(wall), "render_cpu_s_per_16mp": statistics.median(cpu),
           "render_cpu_s_per_16mp_max": max(cpu), "render_cpu_s_per_16mp_high_camera": high_cpu,
           "render_s_per_16mp_high_camera": high_wall}
    print(f"  4608 x 3464 photo (noise, blur, k1), camera 50 m, {len(yaws)} headings: median "
          f"{out['render_s_per_16mp']:.2f} s wall, {out['render_cpu_s_per_16mp']:.2f} s CPU (max "
          f"{out['render_cpu_s_per_16mp_max']:.2f} s CPU); camera 1,200 m above all terrain: {high_wall:.2f} s wall, "
          f"{high_cpu:.2f} s CPU")
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="fewer repeats and a smaller sampling grid")
    args = parser.parse_args()
    cv2.setNumThreads(1)  # one core, as the targets are stated
    figures = {"quick": args.quick}
    print("skyline elements, one core")
    figures.update(speed(args.quick))
    print("sampling the DSM")
    figures.update(sampling(args.quick))
    print("true azimuths")
    figures.update(true_azimuths())
    print("skyline photos")
    figures.update(render(args.quick))
    print(json.dumps({k: (round(v, 6) if isinstance(v, float) else v) for k, v in figures.items()}))


if __name__ == "__main__":
    main()
