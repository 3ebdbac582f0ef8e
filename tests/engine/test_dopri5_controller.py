"""DOPRI5's step-size control: the compiled integrator takes the steps of an independent
implementation of Hairer, Norsett and Wanner's stabilized (PI) controller (Solving Ordinary
Differential Equations I, 2nd ed., sec. II.4, and their code DOPRI5: beta = 0.04, safety 0.9,
growth at most 10x, shrink at most 5x, no growth right after a rejection), written here in plain
Python on the analytic right-hand side of a damped oscillator; and a run cut into many calls
keeps the controller's memory, so its results equal those of one call (for ROS34PW2 too)."""

from __future__ import annotations

import math
import os

import numpy as np
import pytest

import kanemb
import kanemb as kb
from kanemb.simulate import run as runmod

DROP = os.path.join(os.path.dirname(__file__), "..", "..", "models", "prps", "flat_circular_drop.yaml")

K_SPRING, C_DAMP, MASS = 400.0, 0.6, 2.0  # N/m, N s/m, kg

# Dormand & Prince 5(4) tableau (Hairer-Norsett-Wanner I, table 5.2), with the error coefficients
# of the embedded 4th-order solution
_C = (0.0, 1 / 5, 3 / 10, 4 / 5, 8 / 9, 1.0, 1.0)
_A = (
    (),
    (1 / 5,),
    (3 / 40, 9 / 40),
    (44 / 45, -56 / 15, 32 / 9),
    (19372 / 6561, -25360 / 2187, 64448 / 6561, -212 / 729),
    (9017 / 3168, -355 / 33, 46732 / 5247, 49 / 176, -5103 / 18656),
    (35 / 384, 0.0, 500 / 1113, 125 / 192, -2187 / 6784, 11 / 84),
)
_B4 = (5179 / 57600, 0.0, 7571 / 16695, 393 / 640, -92097 / 339200, 187 / 2100, 1 / 40)


def _oscillator():
    s = kb.System("oscillator")
    s.add_body(kb.Body("mass", mass=MASS, inertia=[0.1, 0.1, 0.1]))
    s.add_joint(
        kb.Joint("slide", type="prismatic", parent="world", child="mass", axis=[0, 0, 1], q=[0.2], u=[0.0])
    )
    s.add_force(kb.forces.JointSpringDamper("spring", joint="slide", stiffness=K_SPRING, damping=C_DAMP))
    s.set_solver(max_step=1.0)
    s.set_output(interval=0.5)
    return s


def _f(x):
    q, u = x
    return np.array([u, -(K_SPRING * q + C_DAMP * u) / MASS])


def _reference_dopri5(x, t_end, rtol, atol, h, hmax):
    """(steps, rejections, final state) of DOPRI5 with the stabilized step-size control."""
    beta, safe = 0.04, 0.9
    expo = 0.2 - 0.75 * beta
    err_old, reject = 1e-4, False
    t, steps, rejected = 0.0, 0, 0
    k1 = _f(x)
    while t < t_end - 1e-12 * t_end:
        hh = min(h, t_end - t)
        k = [k1]
        for i in range(1, 7):
            xs = x + hh * sum(a * kj for a, kj in zip(_A[i], k, strict=False))
            k.append(_f(xs))
        xn = x + hh * sum(a * kj for a, kj in zip(_A[6], k, strict=False))
        x4 = x + hh * sum(b * kj for b, kj in zip(_B4, k, strict=True))
        sc = atol + rtol * np.maximum(np.abs(x), np.abs(xn))
        err = math.sqrt(np.mean(((xn - x4) / sc) ** 2))
        if err <= 1.0:
            q = 0.1 if err == 0.0 else min(5.0, max(0.1, err**expo / err_old**beta / safe))
            h_new = hh / q
            if reject:
                h_new = min(h_new, hh)
            h = min(hmax, h_new)
            err_old, reject = max(err, 1e-4), False
            t, x, k1 = t + hh, xn, k[6]
            steps += 1
        else:
            h = hh / min(5.0, err**expo / safe)
            reject = True
            rejected += 1
    return steps, rejected, x


def test_steps_follow_the_stabilized_controller():
    m = _oscillator().compile()
    x0 = m.initial_state()
    rejections = 0
    for tol in (1e-2, 1e-4, 1e-7):
        r = m.simulate(t_end=6.0, method="dopri5", rtol=tol, atol=tol)
        steps, rejected, x_end = _reference_dopri5(x0.copy(), 6.0, tol, tol, h=1e-3, hmax=1.0)
        rejections += rejected
        assert (r.solver_stats["steps"], r.solver_stats["rejected"]) == (steps, rejected)
        assert r.solver_stats["evaluations"] == 1 + 6 * (steps + rejected)
        q, u = r.channel("joints/slide/q")[0][-1], r.channel("joints/slide/u")[0][-1]
        np.testing.assert_allclose(np.ravel([q, u]), x_end, rtol=1e-9, atol=1e-12)
    assert rejections > 0  # the rejection branch and the step after it are exercised


@pytest.mark.parametrize("method,tol", [("dopri5", "1e-6"), ("ros34pw2", "1e-5")])
def test_slicing_the_integrator_loop_does_not_change_the_results(monkeypatch, method, tol):
    """The PRPS drop cut into many calls (20 steps each, a small sample buffer) equals one call: the
    controller's memory (DOPRI5) and the Jacobian bookkeeping (ROS34PW2) live in the work array."""
    model = kanemb.load_model(DROP, [f"solver.method={method}", f"solver.rtol={tol}", f"solver.atol={tol}"])
    ref = model.simulate(t_end=20.0)
    monkeypatch.setattr(runmod, "SLICE_SECONDS", 1e-9)  # 20 steps per call
    monkeypatch.setattr(runmod, "BUFFER_BYTES", 64 * 8 * 400)
    cut = model.simulate(t_end=20.0)
    assert ref.solver_stats["rejected"] > 0
    assert cut.solver_stats["segments"] > 3 * ref.solver_stats["segments"]
    assert cut.solver_stats == {
        **ref.solver_stats,
        "segments": cut.solver_stats["segments"],
        "wall_time": cut.solver_stats["wall_time"],
    }
    for c in ref.channels():
        np.testing.assert_array_equal(cut.channel(c)[0], ref.channel(c)[0], err_msg=c)
