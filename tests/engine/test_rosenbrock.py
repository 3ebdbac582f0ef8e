"""The Rosenbrock W-method `ros34pw2` (kanemb.simulate.integrators.integrate_segment_rosw).

Oracles: a linear stiff spring-damper with the closed-form solution x = (1000 e^-t - e^-1000t) / 999
(order of convergence 3 at steps 6-50 times the stiff time constant, where an explicit method is
unstable); a nonlinear stiff elastic pendulum against scipy's Radau (an independent implicit code) at
tight tolerance (order 3 at fixed steps with a Jacobian reused over many steps, convergence in the
tolerance); the closed-form checks of tests/engine/test_conservation.py (pendulum period,
torque-free precession, energy and momentum conservation, event location on the dense output) run
with this method; the 12-DoF PRPS drop against dopri5 at tight tolerance. (A run cut into many calls
gives results identical to one call: tests/engine/test_dopri5_controller.py, for both methods.)
"""

from __future__ import annotations

import importlib.util
import os

import numpy as np
import pytest

import kanemb
import kanemb as kb
from kanemb.simulate.jacobian import fd_jacobian, lu_factor, lu_solve

HERE = os.path.dirname(__file__)
_spec = importlib.util.spec_from_file_location(
    "_conservation_models", os.path.join(HERE, "test_conservation.py")
)
_cons = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(_cons)
_state, _total_energy, chain, rigid_body = _cons._state, _cons._total_energy, _cons.chain, _cons.rigid_body
DROP = os.path.join(HERE, "..", "..", "models", "prps", "flat_circular_drop.yaml")


def stiff_spring(x0=1.0, k=1000.0, c=1001.0, mass=1.0):
    """x'' = -(k x + c x') / m on a prismatic joint: eigenvalues -1 and -1000 for the defaults."""
    s = kb.System("stiff")
    s.set_environment(gravity=[0, 0, 0], atmosphere={"model": "constant", "density": 1.2})
    s.add_body(kb.Body("b", mass=mass, inertia=[0.1, 0.1, 0.1]))
    s.add_joint(kb.Joint("slide", type="prismatic", parent="world", child="b", axis=[1, 0, 0], q=[x0]))
    s.add_force(kb.forces.JointSpringDamper("spring", joint="slide", stiffness=k, damping=c))
    return s


def _slide_end(r):
    return r.joint("slide").q[-1, 0], r.joint("slide").u[-1, 0]


def _exact(t):
    return (1000.0 * np.exp(-t) - np.exp(-1000.0 * t)) / 999.0, (
        -1000.0 * np.exp(-t) + 1000.0 * np.exp(-1000.0 * t)
    ) / 999.0


def test_third_order_on_a_linear_stiff_problem():
    m = stiff_spring().compile()
    errs = []
    hs = [0.05, 0.025, 0.0125, 0.00625]
    for h in hs:
        # tolerances far above the error: every step is accepted, the steps are h (after the first ones)
        r = m.simulate(t_end=2.0, method="ros34pw2", rtol=1.0, atol=1.0, max_step=h)
        assert r.status == "complete"
        q, u = _slide_end(r)
        qe, ue = _exact(2.0)
        errs.append(max(abs(q - qe), abs(u - ue)))
    rates = np.log2(np.array(errs[:-1]) / np.array(errs[1:]))
    assert np.all(rates > 2.85) and np.all(rates < 3.2), (errs, rates)
    assert errs[-1] < 1e-6


def test_stable_where_an_explicit_method_is_not():
    m = stiff_spring().compile()
    # h |lambda| = 50: outside every explicit stability region; the L-stable method damps the mode
    r = m.simulate(t_end=2.0, method="ros34pw2", rtol=1.0, atol=1.0, max_step=0.05)
    q, _u = _slide_end(r)
    assert abs(q - _exact(2.0)[0]) < 1e-3
    with pytest.raises(kanemb.SimulationError):
        m.simulate(t_end=20.0, method="rk4", step=0.05)  # explicit, same step: grows without bound
    # adaptive: far fewer steps than dopri5 at the same tolerance, and the same answer
    ra = m.simulate(t_end=5.0, method="ros34pw2", rtol=1e-6, atol=1e-8, max_step=10.0)
    rb = m.simulate(t_end=5.0, method="dopri5", rtol=1e-6, atol=1e-8, max_step=10.0)
    assert ra.solver_stats["steps"] < rb.solver_stats["steps"] / 4
    for r in (ra, rb):
        assert abs(_slide_end(r)[0] - _exact(5.0)[0]) < 2e-6
    # samples on the dense output between the steps
    t = ra.time
    q = ra.joint("slide").q[:, 0]
    k = t > 0.05
    assert np.abs(q[k] - _exact(t[k])[0]).max() < 1e-5


def elastic_pendulum():
    """A rod on a hinge with a stiff, heavily damped slider at its end (nonlinear and stiff)."""
    s = kb.System("elastic")
    s.set_environment(gravity=[0, 0, -9.81], atmosphere={"model": "constant", "density": 1.2})
    s.add_body(
        kb.Body("rod", mass=1.0, inertia=[0.3, 0.3, 0.01], cm=[0, 0, -0.5], points={"end": [0, 0, -1]})
    )
    s.add_body(kb.Body("bob", mass=2.0, inertia=[0.01, 0.01, 0.01]))
    s.add_joint(kb.Joint("hinge", type="revolute", parent="world", child="rod", axis=[1, 0, 0], q=[1.0]))
    s.add_joint(
        kb.Joint(
            "slide", type="prismatic", parent="rod", child="bob", parent_point="end", axis=[0, 0, -1], q=[0.0]
        )
    )
    s.add_force(kb.forces.Gravity("gravity"))
    s.add_force(kb.forces.JointSpringDamper("spring", joint="slide", stiffness=2.0e5, damping=2.0e3))
    return s


def test_third_order_on_a_nonlinear_stiff_problem_with_a_reused_jacobian():
    m = elastic_pendulum().compile()
    ref = m.simulate(t_end=1.0, method="scipy-Radau", rtol=1e-12, atol=1e-12, max_step=0.05)
    x_ref = _state(ref, m)
    errs, evals = [], []
    for h in (0.02, 0.01, 0.005, 0.0025):  # h |lambda_max| = 20 .. 2.5
        r = m.simulate(t_end=1.0, method="ros34pw2", rtol=1e3, atol=1e3, max_step=h)
        errs.append(np.abs(_state(r, m) - x_ref).max())
        evals.append(r.solver_stats["evaluations"] - 4 * r.solver_stats["steps"])
    rates = np.log2(np.array(errs[:-1]) / np.array(errs[1:]))
    assert np.all(rates > 2.8) and np.all(rates < 3.3), (errs, rates)
    # the Jacobian (4 evaluations here) was made a few times, not at every step: a W-method's order
    assert max(evals) <= 4 * 12, evals


def test_nonlinear_stiff_problem_against_radau():
    m = elastic_pendulum().compile()
    ref = m.simulate(t_end=3.0, method="scipy-Radau", rtol=1e-11, atol=1e-11, max_step=0.05)
    x_ref = _state(ref, m)
    errs = []
    for tol in (1e-5, 1e-7, 1e-9):
        r = m.simulate(t_end=3.0, method="ros34pw2", rtol=tol, atol=tol, max_step=1.0)
        errs.append(np.abs(_state(r, m) - x_ref).max())
    assert errs[2] < 1e-7, errs
    assert errs[0] > errs[1] > errs[2]  # converges as the tolerance tightens
    stiff = m.simulate(t_end=3.0, method="ros34pw2", rtol=1e-5, atol=1e-5, max_step=1.0)
    explicit = m.simulate(t_end=3.0, method="dopri5", rtol=1e-5, atol=1e-5, max_step=1.0)
    assert stiff.solver_stats["steps"] < explicit.solver_stats["steps"] / 3


# ------------------------------------------------------- closed-form checks with the W-method
def test_torque_free_energy_momentum_and_precession():
    s = rigid_body([0.5, 1.5, 0.3])
    s.set_solver(method="ros34pw2", rtol=1e-12, atol=1e-12)
    m = s.compile()
    r = m.simulate(t_end=20.0)
    x1 = _state(r, m)
    e0, e1 = m.energy(m.x0)["total"], m.energy(x1)["total"]
    h0, h1 = m.momentum(m.x0)["angular"], m.momentum(x1)["angular"]
    # The method conserves neither exactly: each accepted step's local error is held to the
    # tolerance, so the drift of a conserved quantity is bounded by steps x rtol (4.4e-8 here, for
    # 43,688 steps). Measured 8e-12 to 2.3e-10: the step and Jacobian-renewal sequence changes with
    # round-off (an initial speed scaled by 1 +- 1e-15 moves the drift across that range), so a
    # bound set from one measured drift would test the rounding, not the method.
    bound = r.solver_stats["steps"] * 1e-12
    assert abs(e1 - e0) / e0 <= bound
    assert np.linalg.norm(h1 - h0) / np.linalg.norm(h0) <= bound
    It, Ia = 2.0, 3.5
    w0 = np.array([0.4, 0.0, 2.0])
    s = rigid_body(w0, inertia=[It, It, Ia], velocity=(0, 0, 0))
    s.joints[0].initial["orientation"] = np.array([1.0, 0, 0, 0])
    s.set_solver(method="ros34pw2", rtol=1e-12, atol=1e-12)
    r = s.compile().simulate(t_end=10.0)
    t = r.time
    wb = r.body("b").angular_velocity_body
    lam = (Ia - It) / It * w0[2]
    expected = np.stack([w0[0] * np.cos(lam * t), w0[0] * np.sin(lam * t), np.full_like(t, w0[2])], axis=1)
    assert np.abs(wb - expected).max() <= 1e-8


def test_chain_energy_conservation():
    s = chain([0, 0, -9.81])
    s.set_solver(method="ros34pw2", rtol=1e-11, atol=1e-11)
    m = s.compile()
    r = m.simulate(t_end=5.0)
    e0, e1 = _total_energy(m, m.x0), _total_energy(m, _state(r, m))
    assert abs(e1 - e0) <= 1e-9 * abs(m.energy(m.x0)["kinetic"] + 500.0)


def test_pendulum_period_from_events():
    g, l, mass, Ic = 9.81, 1.5, 2.0, 0.02
    s = kb.System("pendulum")
    s.set_environment(gravity=[0, 0, -g], atmosphere={"model": "constant", "density": 1.2})
    s.add_body(kb.Body("bob", mass=mass, inertia=[Ic, Ic, Ic], points={"pivot": [0, 0, l]}))
    s.add_joint(
        kb.Joint(
            "hinge",
            type="revolute",
            parent="world",
            child="bob",
            child_point="pivot",
            axis=[1, 0, 0],
            q=[1e-4],
        )
    )
    s.add_force(kb.forces.Gravity("gravity"))
    s.add_event(kb.Event("upcross", condition="joints.hinge.u[0] >= 0", repeat=True))
    s.set_solver(method="ros34pw2", rtol=1e-12, atol=1e-14, max_step=0.01)
    r = s.compile().simulate(t_end=12.0)
    crossings = [t for (t, name, _) in r.events if name == "upcross"][1:]
    assert len(crossings) >= 3
    T = np.diff(crossings).mean()
    assert T == pytest.approx(2 * np.pi * np.sqrt((Ic + mass * l * l) / (mass * g * l)), rel=1e-7)


def test_event_located_on_the_dense_output():
    h0, g = 100.0, 9.81
    s = kb.System("drop")
    s.set_environment(gravity=[0, 0, -g], atmosphere={"model": "constant", "density": 1.2})
    s.add_body(kb.Body("ball", mass=1.0, inertia=[0.1, 0.1, 0.1]))
    s.add_joint(kb.Joint("free", type="free", parent="world", child="ball", position=[0, 0, h0]))
    s.add_force(kb.forces.Gravity("gravity"))
    s.add_event(kb.Event("ground", condition="bodies.ball.altitude <= 0", actions=[{"stop": "ground"}]))
    s.set_solver(method="ros34pw2", max_step=1.0)
    r = s.compile().simulate(t_end=100.0)
    ((t_hit, name, _),) = r.events
    assert name == "ground"
    assert t_hit == pytest.approx(np.sqrt(2 * h0 / g), rel=1e-10)
    assert abs(r.body("ball").position[-1, 2]) < 1e-8


def test_terminal_velocity_of_the_prps():
    steady = os.path.join(HERE, "..", "..", "models", "prps", "flat_circular_steady.yaml")
    W = (100.0 + 2.0 + 5.0) * 9.80665
    v_a = np.sqrt(2 * W / (1.0 * (0.78 * np.pi * 8.53**2 / 4 + 0.5)))
    model = kanemb.load_model(
        steady,
        [
            "parameters.payload_mass=100",
            "parameters.rho=1.0",
            f"joints.payload_free.initial.velocity=[0, 0, {-0.8 * v_a}]",
            "solver.method=ros34pw2",
        ],
    )
    r = model.simulate(t_end=25.0)
    v = -r.body("payload").velocity[:, 2]
    assert abs(v[-1] - v_a) / v_a < 1e-3


# ------------------------------------------------------------------ the PRPS drop model file
def _drop_outputs(r):
    ev = {name: t for t, name, _ in r.events}
    alt = r.body("payload").position[:, 2]
    vz = r.body("payload").velocity[:, 2]
    k = np.nonzero(alt <= 100.0)[0][0]
    w = (100.0 - alt[k - 1]) / (alt[k] - alt[k - 1])
    return {
        "peak_tension": np.nanmax(r.force("riser")["tension"]),
        "t_full_open": ev["full_open"],
        "descent_rate_100m": -((1 - w) * vz[k - 1] + w * vz[k]),
        "landing": r.body("payload").position[-1, :2],
        "t_ground": ev["ground"],
    }


def test_prps_drop_agrees_with_dopri5_at_tight_tolerance():
    model = kanemb.load_model(DROP)
    ref = _drop_outputs(model.simulate(method="dopri5", rtol=1e-10, atol=1e-10))
    r = model.simulate(method="ros34pw2", rtol=1e-6, atol=1e-6)
    assert r.status == "complete"
    got = _drop_outputs(r)
    # measured: 1.7e-5, 4e-7 s, 5e-5, 2 mm, 1.3e-4 s; dopri5 itself at rtol 1e-5..1e-6 differs from
    # its tight reference by up to 7e-6, 1e-5 s, 1e-4, 2 mm, 3e-4 s
    assert got["peak_tension"] == pytest.approx(ref["peak_tension"], rel=1e-4)
    assert got["t_full_open"] == pytest.approx(ref["t_full_open"], abs=1e-5)
    assert got["descent_rate_100m"] == pytest.approx(ref["descent_rate_100m"], rel=2e-4)
    assert np.abs(got["landing"] - ref["landing"]).max() < 0.01  # m, after a 218 s descent
    assert got["t_ground"] == pytest.approx(ref["t_ground"], abs=1e-3)


# ------------------------------------------------------------------------ the Jacobian helpers
def test_finite_difference_jacobian_and_lu_solve():
    m = elastic_pendulum().compile()
    M, D = m.arrays, m.make_data()
    x = m.initial_state().copy()
    x[m.nq :] = [0.3, -0.2]
    n = x.shape[0]
    f0 = np.array(m.xdot(0.0, x))
    J = np.zeros((n, n))
    assert fd_jacobian(M, D, 0.0, x, f0, J, np.zeros(n), np.zeros(n)) == n
    # central differences with a larger step as the independent estimate
    Jc = np.zeros((n, n))
    for j in range(n):
        d = 1e-5
        xp, xm = x.copy(), x.copy()
        xp[j] += d
        xm[j] -= d
        Jc[:, j] = (np.array(m.xdot(0.0, xp)) - np.array(m.xdot(0.0, xm))) / (2 * d)
    assert np.abs(J - Jc).max() <= 1e-6 * max(1.0, np.abs(Jc).max())
    # dq/du of the kinematics is exact: identity on the speeds
    np.testing.assert_allclose(J[: m.nq, m.nq :], np.eye(m.nq), atol=1e-7)
    A = np.eye(n) * 3.0 - 0.01 * J
    b = np.arange(1.0, n + 1.0)
    piv = np.zeros(n)
    LU = A.copy()
    assert lu_factor(LU, piv)
    y = b.copy()
    lu_solve(LU, piv, y)
    np.testing.assert_allclose(A @ y, b, rtol=1e-13, atol=1e-13)
    assert not lu_factor(np.zeros((3, 3)), np.zeros(3))
