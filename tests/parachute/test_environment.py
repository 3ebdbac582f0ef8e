"""Environment: ISA closed form and table against ambiance (interpolation error), constant model, wind profile, gust."""

import math

import numpy as np
import pytest
from ambiance import Atmosphere

from kanemb.description.errors import ModelError
from kanemb.environment import (
    env_density,
    env_gravity,
    env_sound_speed,
    env_temperature,
    env_viscosity,
    env_wind,
    env_wind_rate,
    pack_environment,
)


def test_isa_against_ambiance_random_altitudes():
    env = pack_environment(atmosphere={"model": "isa"})
    z = np.random.default_rng(0).uniform(-1000.0, 80000.0, 20000)
    atm = Atmosphere(z)
    err = {
        "density": max(abs(env_density(env, x) / r - 1) for x, r in zip(z, atm.density)),
        "temperature": max(abs(env_temperature(env, x) / r - 1) for x, r in zip(z, atm.temperature)),
        "sound": max(abs(env_sound_speed(env, x) / r - 1) for x, r in zip(z, atm.speed_of_sound)),
        "viscosity": max(abs(env_viscosity(env, x) / r - 1) for x, r in zip(z, atm.dynamic_viscosity)),
    }
    # Measured: density 3.7e-6 (linear interpolation of ln(rho) next to the ~4e-6 pressure steps of
    # the standard's rounded base pressures at the 47 km and 51 km layer joints), temperature 2e-16,
    # speed of sound 3e-9, viscosity 4e-9.
    assert err["density"] < 5e-6, err
    assert err["temperature"] < 1e-12, err
    assert err["sound"] < 1e-8 and err["viscosity"] < 1e-8, err


def test_isa_closed_form_against_ambiance_everywhere():
    """kanemb's own ICAO layer formulas (environment_array._isa_rows) against the independent
    implementation in ambiance, at 200 001 geopotential altitudes over the whole -5..80 km range
    (both sides of every layer joint). Measured: 8e-15 in density, 4e-16 in T, a and mu."""
    from kanemb.description.environment_array import _isa_rows

    H = np.linspace(-5000.0, 79999.0, 200001)
    r = 6356766.0
    atm = Atmosphere(r * H / (r - H))
    rows = _isa_rows(H, 0.0)
    for col, ref in enumerate([atm.density, atm.temperature, atm.speed_of_sound, atm.dynamic_viscosity]):
        got = np.exp(rows[:, 0]) if col == 0 else rows[:, col]
        assert np.max(np.abs(got / ref - 1.0)) < 1e-13, col


def test_isa_interpolation_error_away_from_ambiance_steps():
    env = pack_environment(atmosphere={"model": "isa"})
    z = np.linspace(-1000.0, 40000.0, 4001) + 3.7  # off-node altitudes in the troposphere/stratosphere
    rho = np.array([env_density(env, x) for x in z])
    assert np.max(np.abs(rho / Atmosphere(z).density - 1)) < 2e-6


def test_isa_offset_temperature():
    env = pack_environment(atmosphere={"model": "isa", "offset_temperature": 15.0})
    a = Atmosphere(3000.0)
    T = a.temperature[0] + 15.0
    assert math.isclose(env_temperature(env, 3000.0), T, rel_tol=1e-12)
    assert math.isclose(env_density(env, 3000.0), a.pressure[0] / (287.05287 * T), rel_tol=1e-6)
    assert math.isclose(env_sound_speed(env, 3000.0), math.sqrt(1.4 * 287.05287 * T), rel_tol=1e-8)


def test_constant_and_gravity():
    env = pack_environment(
        gravity=(0, 0, -3.71),
        atmosphere={
            "model": "constant",
            "density": 0.02,
            "temperature": 210.0,
            "speed_of_sound": 230.0,
            "viscosity": 1.1e-5,
        },
    )
    g = np.zeros(3)
    env_gravity(env, g)
    assert g.tolist() == [0.0, 0.0, -3.71]
    assert (
        env_density(env, 1e4),
        env_temperature(env, -50.0),
        env_sound_speed(env, 0.0),
        env_viscosity(env, 7.0),
    ) == (0.02, 210.0, 230.0, 1.1e-5)


def test_wind_profile_interpolated_and_held():
    env = pack_environment(
        wind={"velocity": [1.0, 0.0, 0.0], "profile": [[100, 0, 0, 0], [200, 10, -4, 0], [1000, 10, 4, 1]]}
    )
    w = np.zeros(3)
    for z, ref in [(0.0, [1, 0, 0]), (150.0, [6, -2, 0]), (600.0, [11, 0, 0.5]), (5000.0, [11, 4, 1])]:
        env_wind(env, z, 0.0, w)
        assert np.allclose(w, ref, atol=1e-14), (z, w)
    env_wind_rate(env, 150.0, 0.0, -5.0, w)  # descending through a shear of 0.1 m/s per m
    assert np.allclose(w, [-0.5, 0.2, 0.0])
    env_wind_rate(env, 5000.0, 0.0, -5.0, w)
    assert np.allclose(w, 0.0)


def test_gust_one_minus_cosine_shape_and_rate():
    env = pack_environment(wind={"gust": {"start": 2.0, "duration": 4.0, "amplitude": [0.0, 6.0, 0.0]}})
    w = np.zeros(3)
    for t, ref in [(0.0, 0.0), (2.0, 0.0), (3.0, 3.0), (4.0, 6.0), (5.0, 3.0), (6.0, 0.0), (9.0, 0.0)]:
        env_wind(env, 0.0, t, w)
        assert math.isclose(w[1], ref, abs_tol=1e-12), (t, w)
    # rate against a central difference
    r = np.zeros(3)
    for t in (2.5, 3.3, 5.9):
        env_wind_rate(env, 0.0, t, 0.0, r)
        env_wind(env, 0.0, t + 1e-6, w)
        a = w[1]
        env_wind(env, 0.0, t - 1e-6, w)
        assert math.isclose(r[1], (a - w[1]) / 2e-6, rel_tol=1e-6)


def test_bad_inputs_name_the_problem():
    with pytest.raises(ModelError, match="profile altitudes must be strictly increasing"):
        pack_environment(wind={"profile": [[0, 1, 0, 0], [0, 2, 0, 0]]})
    with pytest.raises(ModelError, match="model must be one of"):
        pack_environment(atmosphere={"model": "us76"})
