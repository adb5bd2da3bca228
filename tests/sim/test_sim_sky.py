"""The clear LWIR sky from the same air as the path, against independent truths: the
exponential column's closed-form zenith absorber amount and Chapman's grazing one, the
isothermal limit (1 - tau_inf) B(T_air) at the horizon, a sky that falls with elevation
and warms with humidity, Kirchhoff's isothermal enclosure for the sea's reflected sky,
and a rendered frame's sky rows against the ray integral at their pixels' elevations."""

from __future__ import annotations

import math

import numpy as np
import pytest

from seacam.errors import BadInputError
from seacam.geometry.earth import effective_radius_m
from seacam.sim.atmosphere import (
    AEROSOL_SCALE_HEIGHT_M,
    PRESSURE_SCALE_HEIGHT_M,
    AirColumn,
    LwirPath,
    _aerosol_share,
    band_radiance,
    clear_sky_radiance,
    saturation_vapour_pressure_hpa,
)
from seacam.sim.frame import LABELS
from seacam.sim.render import SceneRenderer
from seacam.sim.scene_file import parse_scene
from seacam.sim.thermal import thermal_radiance

RADIUS = effective_radius_m(6.371e6, 0.13)
PER_K = float(band_radiance(286.65) - band_radiance(285.65))  # W m^-2 sr^-1 per K at 13 C

SCENE = """
name = "sky-rows"
frames = 1
seed = 3
[camera]
name = "flir-tau2-19mm"
render = "thermal"
netd_mk = 0.0
[path]
altitude_m = ALT
camera_attitude_deg = [0.0, PITCH, 0.0]
[sea]
wind_speed_mps = 6.0
temperature_c = SEA
[sky]
cloud_fraction = 0.0
air_temperature_c = 13.0
clear_sky_temperature_c = -50.0
[haze]
relative_humidity = RH
visibility_km = VIS
lapse_rate_k_per_km = LAPSE
"""


def scene(altitude=12.0, pitch=2.0, sea=15.0, rh=0.8, visibility=30.0, lapse=6.5):
    text = SCENE
    for key, value in (("ALT", altitude), ("PITCH", pitch), ("SEA", sea), ("RH", rh), ("VIS", visibility),
                       ("LAPSE", lapse)):
        text = text.replace(key, repr(float(value)))
    return parse_scene(text)


def _zenith_absorber_m(column: AirColumn) -> float:
    """int_0^inf k(z) / k(0) dz of an isothermal exponential column, in closed form: the
    continuum's self part falls as exp(-2z/H) (density x vapour pressure), its foreign
    part as exp(-z/H - z/Hp), the aerosol as exp(-z/Ha)."""
    gamma, p0, h = 0.002, 1013.25, column.vapour_scale_height_m
    e0 = column.relative_humidity * float(saturation_vapour_pressure_hpa(column.air_temperature_c))
    b0 = e0 + gamma * (p0 - e0)
    share = _aerosol_share(column.air_temperature_c, column.relative_humidity, column.visibility_km)
    self_part, foreign = (1 - gamma) * e0 / b0, gamma * p0 / b0
    hp = PRESSURE_SCALE_HEIGHT_M
    return ((1 - share) * (self_part * h / 2 + foreign * h * hp / (h + hp)) + share * AEROSOL_SCALE_HEIGHT_M)


def _grazing_absorber_m(column: AirColumn) -> float:
    """The same from the sea along the horizontal: Chapman's grazing integral, each
    exponential of scale height Hj gives sqrt(pi R Hj / 2) (to O(Hj / R))."""
    gamma, p0, h = 0.002, 1013.25, column.vapour_scale_height_m
    e0 = column.relative_humidity * float(saturation_vapour_pressure_hpa(column.air_temperature_c))
    b0 = e0 + gamma * (p0 - e0)
    share = _aerosol_share(column.air_temperature_c, column.relative_humidity, column.visibility_km)
    hp = PRESSURE_SCALE_HEIGHT_M

    def chapman(scale):
        return math.sqrt(math.pi * RADIUS * scale / 2.0)

    return ((1 - share) * ((1 - gamma) * e0 / b0 * chapman(h / 2) + gamma * p0 / b0 * chapman(h * hp / (h + hp)))
            + share * chapman(AEROSOL_SCALE_HEIGHT_M))


@pytest.mark.parametrize("t_c, rh, visibility", [(0.0, 0.3, 30.0), (13.0, 0.8, 3.0), (25.0, 0.9, 10.0)])
def test_an_isothermal_sky_is_one_minus_the_closed_form_columns_tau_times_b(t_c, rh, visibility):
    """Without a lapse the ray integral telescopes to (1 - tau(u)) B(T_air), u the
    column's absorber amount: at the zenith H/2 of the self continuum etc. (closed form),
    along the horizon Chapman's sqrt(pi R H / 2). Within 1e-4 (the steps' trapezoids:
    ~1e-5) where tau is 0.56-0.98 at the zenith and 0.26 along the horizon of cold dry
    air; the 3 km haze's aerosol (its own 1 km scale height) is 42 % of k at the sea."""
    column = AirColumn(t_c, rh, visibility, lapse_rate_k_per_m=0.0)
    path = LwirPath.of_air(t_c, rh, visibility)
    air = float(band_radiance(t_c + 273.15))
    radiance, tau = clear_sky_radiance(np.array([1.0, 0.0]), column, path, 0.0, RADIUS)
    zenith_tau = float(path.transmittance(_zenith_absorber_m(column)))
    grazing_tau = float(path.transmittance(_grazing_absorber_m(column)))
    assert 0.5 < zenith_tau < 0.99
    assert tau[0] == pytest.approx(zenith_tau, abs=1e-4)
    assert tau[1] == pytest.approx(grazing_tau, abs=1e-4)
    np.testing.assert_allclose(radiance, (1.0 - np.array([zenith_tau, grazing_tau])) * air, atol=2e-4 * air)


def test_the_sky_at_the_horizon_meets_the_paths_limit_and_the_lapse_cools_it_a_little():
    """At elevation 0 the sky is the path's (1 - tau_inf) B(T_air) (tau_inf ~0 in humid
    air: the grazing ray holds ~100 km of sea air); the standard lapse cools it by less
    than 0.3 K from the sea or 12 m up, the air's cooling over the few tens of metres a
    grazing ray rises within the ~15 km where it is emitted (s^2 / 2R), and never warms
    it; from 250 m up (air 1.6 K colder there) it lies between the two airs' radiances."""
    path = LwirPath.of_air(13.0, 0.8, 30.0)
    air = float(band_radiance(286.15))
    for altitude in (0.0, 12.0):
        flat, tau = clear_sky_radiance(np.array([-1.0]), AirColumn(13.0, 0.8, 30.0, lapse_rate_k_per_m=0.0), path,
                                       altitude, RADIUS)
        lapsed, _ = clear_sky_radiance(np.array([-1.0]), AirColumn(13.0, 0.8, 30.0), path, altitude, RADIUS)
        assert tau[0] < 1e-3
        assert flat[0] == pytest.approx((1.0 - tau[0]) * air, rel=1e-3)
        assert 0.0 < (flat[0] - lapsed[0]) / PER_K < 0.3
    high, _ = clear_sky_radiance(np.array([-1.0]), AirColumn(13.0, 0.8, 30.0), path, 250.0, RADIUS)
    assert float(band_radiance(286.15 - 1.625)) < high[0] < air


@pytest.mark.parametrize("rh, origin", [(0.3, 12.0), (0.8, 0.0), (0.95, 12.0)])
def test_the_clear_sky_falls_with_elevation(rh, origin):
    """Clear air: the longer the slant path the warmer the sky, from the grazing ray down
    to the zenith (from the sea or from 12 m), by several tens of kelvin."""
    sky = scene(rh=rh).lwir_sky(origin, RADIUS).radiance
    assert np.all(np.diff(sky) < 0.0)
    assert (sky[0] - sky[-1]) / PER_K > 30.0


def test_more_humidity_warms_the_low_sky():
    """At 0.5-10 deg the continuum's sky is warmer in moister air, by more than 0.1 K
    from RH 0.5 to 0.8 (with a clear zenith given, the rest of the band's absorbers make
    up the zenith and the low sky follows the zenith more than the humidity: docs/sim.md)."""
    sines = np.sin(np.radians([0.5, 1.0, 2.0, 5.0, 10.0]))
    alone = []
    for rh in (0.5, 0.8, 0.95):
        column, path = AirColumn(13.0, rh, 30.0), LwirPath.of_air(13.0, rh, 30.0)
        alone.append(clear_sky_radiance(sines, column, path, 12.0, RADIUS)[0])
    assert np.all(alone[1] > alone[0] + 0.1 * PER_K) and np.all(alone[2] > alone[1])


def test_a_rendered_frames_sky_rows_follow_the_ray_integral():
    """The sky pixels of a frame (12 m up, 2 deg up: the horizon near the bottom), at the
    elevation of each pixel's line of sight from geometry, are the ray integral from the
    camera's height within 0.005 K (the table's and the ray grid's interpolation); the
    rows span kelvins (the sky falls from the air's radiance towards the zenith)."""
    s = scene()
    seen = thermal_radiance(s, 0, SceneRenderer(s).waves)
    camera = seen.camera
    rows = np.arange(0, int(np.nanmin(seen.horizon_v)) - 1, 3)
    columns = np.arange(3, camera.intrinsics.width, 37)
    vv, uu = np.meshgrid(rows, columns, indexing="ij")
    rays = camera.pixel_rays_ned(np.column_stack([uu.ravel(), vv.ravel()]).astype(float))
    zenith = float(band_radiance(s.sky.clear_sky_temperature_c + 273.15))
    column, path = s.air_column, s.lwir_path
    rest = seen.sky_from_camera.rest_per_m
    assert rest > 0.0  # the scene's -50 C zenith is warmer than the continuum's alone
    radius = effective_radius_m(camera.radius_m, camera.refraction)
    expected, _ = clear_sky_radiance(-rays[:, 2], column, path, camera.altitude_m, radius, rest)
    got = seen.radiance[vv.ravel(), uu.ravel()].astype(float)
    assert (expected.max() - expected.min()) / PER_K > 2.0
    np.testing.assert_allclose(got, expected, atol=0.005 * PER_K)
    assert seen.sky_from_sea.radiance_at(np.array([1.0]))[0] == pytest.approx(zenith, rel=1e-3)  # the scene's zenith


def test_in_an_isothermal_fog_the_sea_is_a_black_body_at_every_view():
    """Kirchhoff: sea and air at one temperature, no lapse, a fog that makes the sky
    opaque: the sea's emission plus its reflection of that sky is B(T) at every view
    angle and roughness (the reflected sky is the same air's). The fog (7.8 /km: the sea
    70-200 m away keeps tau 0.2-0.6 of its own radiance) hides the sky, not the sea: a sky
    from the clear zenith (-50 C) instead leaves the sea here kelvins colder."""
    s = scene(altitude=10.0, pitch=-8.0, sea=13.0, rh=1.0, visibility=0.5, lapse=0.0)
    seen = thermal_radiance(s, 0, SceneRenderer(s).waves)
    sea = seen.radiance[seen.labels == LABELS["sea"]].astype(float)
    assert sea.size > 100_000
    np.testing.assert_allclose(sea, float(band_radiance(286.15)), atol=0.01 * PER_K)


def test_the_columns_fields_are_read_and_checked():
    """``[haze] vapour_scale_height_km`` and ``lapse_rate_k_per_km`` reach the column (in
    metres and kelvin per metre); out of range they are refused naming the field."""
    column = parse_scene(SCENE.replace("LAPSE", "3.0\nvapour_scale_height_km = 1.5").replace("ALT", "12.0")
                         .replace("PITCH", "2.0").replace("SEA", "15.0").replace("RH", "0.8")
                         .replace("VIS", "30.0")).air_column
    assert column.vapour_scale_height_m == pytest.approx(1500.0)
    assert column.lapse_rate_k_per_m == pytest.approx(0.003)
    with pytest.raises(BadInputError, match="haze.lapse_rate_k_per_km"):
        scene(lapse=12.0)
    with pytest.raises(BadInputError, match="haze.vapour_scale_height_km"):
        parse_scene(SCENE.replace("LAPSE", "6.5\nvapour_scale_height_km = 0.0").replace("ALT", "12.0")
                    .replace("PITCH", "2.0").replace("SEA", "15.0").replace("RH", "0.8").replace("VIS", "30.0"))
