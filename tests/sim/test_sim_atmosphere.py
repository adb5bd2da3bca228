"""The LWIR air path against independent truths: Beer-Lambert's composition over a path
cut in two, the limits tau -> 1 (no vapour, no range), the curved earth's range from
geometry's own back-projection, the rendered sea radiance as tau L_sea + (1 - tau) L_air
at each pixel's range, a horizon band that widens with humidity, and the coarse cloud
reflection within its stated error of the per-pixel one."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from seacam.errors import BadInputError
from seacam.geometry.earth import effective_radius_m
from seacam.sim.atmosphere import (
    LwirPath,
    absolute_humidity_g_m3,
    lwir_extinction_per_m,
    path_transmittance,
    sea_range_m,
    through_air,
    transmittance,
)
from seacam.sim.render import SceneRenderer
from seacam.sim.scene_file import load_scene, parse_scene
from seacam.sim.thermal import band_radiance, thermal_radiance

SHORE = """
name = "humid-shore"
frames = 1
seed = 5
[camera]
name = "flir-tau2-19mm"
render = "thermal"
[path]
altitude_m = 40.0
camera_attitude_deg = [0.0, -3.0, 0.0]
[sea]
wind_speed_mps = 6.0
temperature_c = 15.0
[sky]
cloud_fraction = 0.0
air_temperature_c = 13.0
clear_sky_temperature_c = -50.0
[haze]
relative_humidity = RH
"""


def shore(rh: float, extra: str = ""):
    return parse_scene(SHORE.replace("RH", repr(rh)) + extra)


def radiance_of(scene, index=0):
    return thermal_radiance(scene, index, SceneRenderer(scene).waves)


# ---------------------------------------------------------------------------- the air path alone
def test_transmittance_composes_over_a_path_cut_in_two():
    """Beer-Lambert: the radiance after 3 km then 5 km of air is the one after 8 km."""
    k = lwir_extinction_per_m(13.0, 0.8, 30.0)
    sea, air = float(band_radiance(288.15)), float(band_radiance(286.15))
    grey = LwirPath.grey(k)
    halfway = through_air(sea, 3000.0, grey, air)
    assert float(through_air(halfway, 5000.0, grey, air)) == pytest.approx(float(through_air(sea, 8000.0, grey, air)),
                                                                            rel=1e-6)  # the table: ~3e-7
    assert float(transmittance(3000.0, k) * transmittance(5000.0, k)) == pytest.approx(
        float(transmittance(8000.0, k)), rel=1e-12)


def test_band_transmittance_falls_slower_than_its_mean_extinction():
    """The band's tau(r), a mean of exp(-k(lambda) r) over wavelengths whose k differs
    (4x over 8-14 um), is no Beer-Lambert: its slope at r = 0 is the mean extinction,
    it lies above exp(-k_mean r) (Jensen), and paths do not compose (tau(8 km) >
    tau(3 km) tau(5 km): the wavelengths that survive the first part are the clear ones);
    a grey path is exp(-k r) and the kernels' look-up is the table's."""
    k = lwir_extinction_per_m(13.0, 0.8, 30.0)
    band = LwirPath.of_air(13.0, 0.8, 30.0)
    assert (1.0 - float(band.transmittance(50.0))) / 50.0 == pytest.approx(k, rel=2e-2)  # the first node is ~98 m out
    for r in (5e3, 12e3, 20e3, 40e3):
        assert float(band.transmittance(r)) > 1.05 * math.exp(-k * r)
    assert float(band.transmittance(20e3)) > 2.0 * math.exp(-k * 20e3)  # 0.093 against 0.041
    assert float(band.transmittance(8e3)) > 1.01 * float(band.transmittance(3e3) * band.transmittance(5e3))
    grey = LwirPath.grey(k)
    r = np.linspace(0.0, 60e3, 997)
    np.testing.assert_allclose(grey.transmittance(r), np.exp(-k * r), atol=4e-5)  # (k step)^2 / 8 = 3e-5
    np.testing.assert_allclose(np.array([path_transmittance(band.tau, band.step_m, x) for x in r]),
                               band.transmittance(r), rtol=1e-12)


def test_transmittance_goes_to_one_without_vapour_haze_or_range():
    humid = lwir_extinction_per_m(13.0, 0.8, 30.0)
    assert 0.1e-3 < humid < 0.3e-3  # a few km of 1/e path in humid sea air (8-14 um)
    assert lwir_extinction_per_m(13.0, 0.0, 1000.0) < 1e-3 * humid  # dry, clear air: no extinction
    assert lwir_extinction_per_m(13.0, 0.4, 30.0) < 0.5 * humid  # the continuum grows with the vapour
    assert float(transmittance(0.0, humid)) == 1.0
    assert float(transmittance(1.0, humid)) == pytest.approx(1.0, abs=1e-3)
    assert float(transmittance(1e5, humid)) < 1e-4


def test_fog_dims_the_lwir_more_than_haze():
    """Fog (visibility 0.3 km: grey droplets) takes most of the LWIR within a kilometre."""
    assert float(transmittance(1000.0, lwir_extinction_per_m(10.0, 1.0, 0.3))) < 1e-3
    assert float(transmittance(1000.0, lwir_extinction_per_m(10.0, 1.0, 30.0))) > 0.8


def test_absolute_humidity_at_saturation_matches_the_steam_table():
    # saturated air: 9.40 g/m^3 at 10 C, 17.3 g/m^3 at 20 C (the steam tables' vapour density)
    assert float(absolute_humidity_g_m3(10.0, 1.0)) == pytest.approx(9.40, rel=0.01)
    assert float(absolute_humidity_g_m3(20.0, 1.0)) == pytest.approx(17.3, rel=0.01)


@pytest.mark.parametrize("altitude, pitch", [(40.0, -3.0), (12.0, -1.0)])
def test_the_sea_range_is_geometrys_curved_earth(altitude, pitch):
    """The range along each pixel's ray to the sea is the distance to geometry's
    back-projected sea point, up to the horizon where a flat sea's is half of it."""
    scene = parse_scene(SHORE.replace("RH", "0.8").replace("altitude_m = 40.0", f"altitude_m = {altitude}")
                        .replace("-3.0, 0.0]", f"{pitch}, 0.0]").replace("seed = 5", "seed = 5\nrefraction = 0.0"))
    camera = scene.camera_at(0.0, 0)
    k = camera.intrinsics
    rows = np.arange(k.height, dtype=float)
    pixels = np.column_stack([np.full(k.height, k.width / 2.0), rows])
    points = camera.back_project_sea(pixels)
    sea = np.isfinite(points[:, 0])
    truth = np.linalg.norm(points[sea] - camera.position_ned, axis=1)
    rays = (points[sea] - camera.position_ned) / truth[:, None]  # straight rays: no refraction
    radius = effective_radius_m(camera.radius_m, camera.refraction)
    ranges = np.array([sea_range_m(float(d), camera.altitude_m, radius) for d in rays[:, 2]])
    np.testing.assert_allclose(ranges, truth, rtol=1e-6)
    assert np.max(truth * rays[:, 2] / camera.altitude_m) > 1.15  # the flat sea's h / sin(depression) is short


# ---------------------------------------------------------------------------- the rendered path
def test_rendered_sea_is_tau_sea_plus_one_minus_tau_air_at_each_pixels_range(monkeypatch):
    """Pixel by pixel, the humid frame's sea is tau L_dry + (1 - tau) L_air with tau from
    the range to geometry's back-projected sea point (same waves, same frame, and the
    same sky reflected by the sea: only the path between differs)."""
    humid = shore(0.9)
    dry = dataclasses.replace(humid, sky=dataclasses.replace(humid.sky, lwir_extinction_per_km=0.0))
    wet = radiance_of(humid)
    humid_sky = type(humid).lwir_sky
    monkeypatch.setattr(type(dry), "lwir_sky", lambda self, *args: humid_sky(humid, *args))
    clear = radiance_of(dry)
    camera = wet.camera
    k = camera.intrinsics
    horizon = int(np.nanmax(wet.horizon_v))
    vv, uu = np.mgrid[horizon + 2:k.height:7, 5:k.width:41]
    points = camera.back_project_sea(np.column_stack([uu.ravel(), vv.ravel()]).astype(float))
    keep = np.isfinite(points[:, 0])
    ranges = np.linalg.norm(points[keep] - camera.position_ned, axis=1)
    tau = humid.lwir_path.transmittance(ranges)
    l_dry = clear.radiance[vv.ravel()[keep], uu.ravel()[keep]].astype(float)
    l_wet = wet.radiance[vv.ravel()[keep], uu.ravel()[keep]].astype(float)
    expected = tau * l_dry + (1.0 - tau) * wet.air_radiance
    contrast = np.abs(l_dry - wet.air_radiance)
    assert tau.min() < 0.5 and tau.max() > 0.9  # the frame spans near and far sea
    assert np.abs(l_wet - l_dry).max() > 0.3 * contrast.max()  # the air's effect, large
    np.testing.assert_allclose(l_wet, expected, atol=0.01 * contrast.max())


def test_the_horizon_band_widens_with_humidity_and_meets_the_sky():
    """The band of rows below the horizon where the air hides more than half of the sea's
    contrast over the air (against the same frame in dry, clear air) widens with
    humidity; in humid air the sea just below the horizon and the sky just above it are
    both the air's radiance (the clear sky rises to it at the horizon)."""
    def profile(scene):
        seen = radiance_of(scene)
        return seen, seen.radiance[:, 200:440].mean(axis=1).astype(float)

    dry_scene = shore(0.0, "")
    dry_scene = dataclasses.replace(dry_scene, sky=dataclasses.replace(dry_scene.sky, lwir_extinction_per_km=0.0))
    dry, dry_profile = profile(dry_scene)
    horizon = int(np.ceil(np.nanmax(dry.horizon_v)))
    dry_gap = dry_profile - dry.air_radiance
    widths, steps = [], []
    for rh in (0.4, 0.7, 0.95):
        seen, wet_profile = profile(shore(rh))
        kept = (wet_profile - seen.air_radiance)[horizon + 1:] / dry_gap[horizon + 1:]
        widths.append(int(np.sum(kept < 0.5)))
        steps.append(abs(wet_profile[horizon + 2] - wet_profile[horizon - 3]))
    dry_step = abs(dry_profile[horizon + 2] - dry_profile[horizon - 3])
    assert widths[0] < widths[1] < widths[2]
    assert widths[2] >= widths[0] + 5
    assert steps[2] < 0.25 * dry_step  # the sea meets the sky at the horizon in humid air


def test_objects_fade_with_range_like_the_sea():
    """A warm boat 700 m away keeps tau of its contrast over the air: at the pixel it
    covers most, its radiance over the air in humid air is exp(-k r) of the dry air's."""
    extra = """
[[objects]]
class = "boat"
north_m = 700.0
east_m = 0.0
heading_deg = 90.0
delta_t_k = 20.0
"""
    humid = shore(0.9, extra)
    dry = dataclasses.replace(humid, sky=dataclasses.replace(humid.sky, lwir_extinction_per_km=0.0))
    wet, clear = radiance_of(humid), radiance_of(dry)
    row0, col0, window = clear.coverage[0]
    inside = np.unravel_index(np.argmax(window), window.shape)
    assert window[inside] > 0.95
    peak = (row0 + inside[0], col0 + inside[1])
    view = wet.views[0]
    distance = float(np.linalg.norm(view.foot_ned - wet.camera.position_ned))
    ratio = (wet.radiance[peak] - wet.air_radiance) / (clear.radiance[peak] - wet.air_radiance)
    assert ratio == pytest.approx(float(humid.lwir_path.transmittance(distance)), abs=0.03)
    assert ratio < 0.9


# ---------------------------------------------------------------------------- scene files
def test_relative_humidity_is_read_checked_and_overridden_by_an_explicit_extinction():
    assert shore(0.3).haze.relative_humidity == 0.3
    assert shore(0.3).lwir_extinction_per_m < shore(0.9).lwir_extinction_per_m
    given = shore(0.9, "").sky
    assert given.lwir_extinction_per_km is None
    explicit = parse_scene(SHORE.replace("RH", "0.9").replace("clear_sky_temperature_c = -50.0",
                                                              "clear_sky_temperature_c = -50.0\nlwir_extinction_per_km = 0.5"))
    assert explicit.lwir_extinction_per_m == pytest.approx(0.5e-3)
    with pytest.raises(BadInputError, match="haze.relative_humidity"):
        shore(1.5)


def test_built_in_thermal_scenes_get_a_humid_coastal_air_path():
    for name in ("thermal-flight", "shore-horizon"):
        scene = load_scene(name)
        assert scene.haze.relative_humidity == pytest.approx(0.8)
        assert 0.05e-3 < scene.lwir_extinction_per_m < 0.3e-3


# ---------------------------------------------------------------------------- the cloud reflection's cost
@pytest.mark.parametrize("index", [0, 60, 150])
def test_the_coarse_cloud_reflection_is_within_its_stated_error_of_the_per_pixel_one(index):
    """Every 4th pixel of a row and linear between (every pixel across a cloud's edge):
    within 0.03 K of the per-pixel broken-cloud reflection (docs/sim.md: max 0.02 K over
    these frames, rms 1e-4 K; NETD 0.05 K), where the clouds themselves change the sea by
    up to ~0.3 K near nadir."""
    scene = load_scene("thermal-flight")
    renderer = SceneRenderer(scene)
    t_sea = scene.sea.temperature_c + 273.15
    per_k = float(band_radiance(t_sea + 0.5) - band_radiance(t_sea - 0.5))
    exact = thermal_radiance(scene, index, renderer.waves, renderer._clouds, cloud_step_px=1).radiance
    coarse = thermal_radiance(scene, index, renderer.waves, renderer._clouds).radiance
    clear_scene = dataclasses.replace(scene, sky=dataclasses.replace(scene.sky, cloud_fraction=0.0))
    clear = thermal_radiance(clear_scene, index, renderer.waves, renderer._clouds, cloud_step_px=1).radiance
    assert np.abs(exact - clear).max() / per_k > 0.2
    assert np.abs(coarse - exact).max() / per_k < 0.03
    assert np.sqrt(np.mean((coarse.astype(float) - exact) ** 2)) / per_k < 1e-3
