"""Extremes between samples: the integrators fold every (re)start, accepted step and sample into the
series' extrema, so a load pulse shorter than output.interval is reported at its height.

The oracle is the closed form of a mass striking a tension-only spring-damper (a riser snatch):
after contact at t_c the extension is q = v0/wd exp(-zeta w tau) sin(wd tau), the tension k q + c q'
while it is positive; its peak is taken from that expression on a fine grid, independently of
kanemb. The output grid is chosen so that no sample falls inside the pulse.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import kanemb as kb

K, C, MASS, GAP, V0 = 4.0e4, 40.0, 1.0, 0.1, 5.0  # N/m, N s/m, kg, m, m/s: w = 200 rad/s, zeta = 0.1


def snatch(interval=0.05):
    """A 1 kg body on a prismatic joint closing a 0.1 m slack gap at 5 m/s onto a tension-only line."""
    s = kb.System("snatch")
    s.set_environment(gravity=[0, 0, 0], atmosphere={"model": "constant", "density": 1.2})
    s.add_body(kb.Body("b", mass=MASS, inertia=[0.1, 0.1, 0.1]))
    s.add_joint(
        kb.Joint("slide", type="prismatic", parent="world", child="b", axis=[0, 0, 1], q=[-GAP], u=[V0])
    )
    s.add_force(kb.forces.JointSpringDamper("line", joint="slide", stiffness=K, damping=C, tension_only=True))
    m = s.compile()
    m.output["interval"] = interval
    return m


def closed_form_peak():
    """(peak tension [N], its time [s]) of the closed-form pulse."""
    w = math.sqrt(K / MASS)
    zeta = C / (2.0 * math.sqrt(K * MASS))
    wd = w * math.sqrt(1.0 - zeta**2)
    tau = np.linspace(0.0, math.pi / wd, 2_000_001)
    e = np.exp(-zeta * w * tau)
    q = V0 / wd * e * np.sin(wd * tau)
    qd = V0 * e * (np.cos(wd * tau) - zeta * w / wd * np.sin(wd * tau))
    tension = K * q + C * qd
    i = int(np.argmax(tension))
    return float(tension[i]), GAP / V0 + float(tau[i])


def test_the_peak_between_samples_is_the_closed_form_one():
    peak, t_peak = closed_form_peak()
    assert 0.02 < t_peak < 0.05  # inside the first output interval: no sample sees it
    res = snatch().simulate(t_end=0.2, rtol=1e-9, atol=1e-9)
    tension = res.channel("forces/line/tension")[0]
    assert np.nanmax(tension) < 0.01 * peak, "a sample fell on the pulse: the test shows nothing"
    got, t_got = res.extreme("forces/line/tension")
    # The integration's steps across the 16 ms pulse are well under a millisecond at this tolerance:
    # the largest tension evaluated at them is within 0.1 % of the closed form's, and never above it
    # by more than the integration error.
    assert got == pytest.approx(peak, rel=1e-3)
    assert got <= peak * (1.0 + 1e-6)
    assert t_got == pytest.approx(t_peak, abs=1e-3)
    assert res.extreme("forces/line/tension", "min")[0] == 0.0


def test_extremes_are_the_same_whatever_the_output_grid():
    coarse = snatch(0.05).simulate(t_end=0.2, rtol=1e-8, atol=1e-8)
    fine = snatch(1e-5).simulate(t_end=0.2, rtol=1e-8, atol=1e-8)
    fine_sampled = float(np.nanmax(fine.channel("forces/line/tension")[0]))
    # the samples do not steer the steps, so both runs pass the same step ends
    assert coarse.solver_stats["evaluations"] == fine.solver_stats["evaluations"]
    assert coarse.extreme("forces/line/tension")[0] == pytest.approx(fine_sampled, rel=2e-3)
    assert fine.extreme("forces/line/tension")[0] >= fine_sampled
    # the body's fastest approach and deepest extension (a component, the velocity's norm, an alias)
    # (the rebound speed, reached at the pulse's end: the two runs read it at other points of the
    # same numerical solution, which agree to the integration tolerance, 1e-8)
    vz_min, _ = coarse.extreme("bodies/b/velocity[z]", "min")
    assert vz_min == pytest.approx(fine.extreme("bodies/b/velocity[2]", "min")[0], rel=1e-7)
    assert coarse.extreme("bodies/b/descent_rate")[0] == pytest.approx(-vz_min, rel=1e-12)
    assert coarse.extreme("bodies/b/speed")[0] == pytest.approx(V0, rel=1e-9)
    q_max = coarse.extreme("joints/slide/q[0]")[0]
    assert q_max == pytest.approx(float(np.nanmax(fine.joint("slide").q[:, 0])), rel=2e-3)


def test_extremes_are_stored_in_the_results_file(tmp_path):
    out = tmp_path / "snatch.h5"
    mem = snatch().simulate(t_end=0.2, rtol=1e-9, atol=1e-9)
    snatch().simulate(t_end=0.2, rtol=1e-9, atol=1e-9, output=str(out))
    from kanemb.results.reader import open_results

    with open_results(out) as res:
        assert res.extreme("forces/line/tension") == mem.extreme("forces/line/tension")
        import h5py

        with h5py.File(out, "r") as f:
            a = f["forces/line/tension"].attrs
            assert set(a) >= {"max", "time_of_max", "min", "time_of_min"}
            assert "norm_max" in f["bodies/b/velocity"].attrs


def test_study_outputs_and_info_report_the_peak_between_samples(tmp_path):
    from kanemb.results.summary import info_text
    from kanemb.study.spec import Output

    out = tmp_path / "snatch.h5"
    res = snatch().simulate(t_end=0.2, rtol=1e-9, atol=1e-9, output=str(out))
    peak, _t = closed_form_peak()
    got = Output("peak", {"max": "forces/line/tension"}).evaluate(res)["peak"]
    assert got == pytest.approx(peak, rel=1e-3)
    both = Output("peak", {"max_abs": "forces/line/tension"}).evaluate(res)["peak"]
    assert both == got
    line = next(s for s in info_text(str(out)).splitlines() if "forces/line/tension" in s)
    assert f"{got:.6g}" in line, line
    res.close()
