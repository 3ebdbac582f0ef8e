"""The production kinematics kernel (forward_kinematics, run through Model.kinematics) on a chain with every
joint type, against finite differences along a trajectory of the state.

Independent oracle: poses at x +- h xdot, where qdot comes from the model's own quaternion kinematics and
udot is a random vector. Then
    v_k  = d r_k / dt,     [w_k x] = dR_k/dt R_k^T,
    a_k  = d v_k / dt  = V_k udot + a_r,k,
    alpha_k = d w_k / dt = Omega_k udot + alpha_r,k,
and w_k = Omega_k u, v_k = V_k u at every state: four independent statements about the partial
velocities and remainder accelerations that the Kane assembly consumes.
"""

import numpy as np
import pytest

import kanemb as kb
from kanemb.kernels.rhs import evaluate_loads

JOINT_CHAIN = ("free", "ball", "universal", "revolute", "prismatic", "fixed")


def _unit(v):
    v = np.asarray(v, dtype=float)
    return v / np.linalg.norm(v)


def _chain(rng, series=False):
    s = kb.System("all_joints")
    s.set_environment(gravity=[0.0, 0.0, 0.0], atmosphere={"model": "constant", "density": 1.0})
    parent = "world"
    for k, jt in enumerate(JOINT_CHAIN):
        name = f"b{k}"
        s.add_body(
            kb.Body(
                name,
                mass=1.0 + k,
                inertia=[1.0 + 0.1 * k, 1.2, 0.9],
                cm=rng.normal(size=3) * 0.3,
                points={"top": rng.normal(size=3), "bottom": rng.normal(size=3)},
            )
        )
        kw = dict(
            parent=parent,
            child=name,
            child_point="top",
            child_orientation=_unit(rng.normal(size=4)),
            parent_orientation=_unit(rng.normal(size=4)),
        )
        if parent != "world":
            kw["parent_point"] = "bottom"
        a1 = _unit(rng.normal(size=3))
        a2 = rng.normal(size=3)
        a2 = _unit(a2 - (a2 @ a1) * a1)
        if jt in ("revolute", "prismatic"):
            kw["axis"] = a1
        if jt == "universal":
            kw["axis"], kw["axis2"] = a1, a2
        s.add_joint(kb.Joint(f"j{k}", type=jt, **kw))
        if series and jt == "revolute":
            # a second joint on the same child acts in series through a massless frame
            s.add_joint(kb.Joint(f"j{k}s", type="prismatic", parent=parent, child=name, axis=a2))
        parent = name
    return s.compile()


def _random_state(model, rng):
    x = model.initial_state().copy()
    nq = int(model.arrays.nq)
    for jn in model.joint_names:
        sq = model.q_slice(jn)
        n = sq.stop - sq.start
        if n in (4, 7):  # quaternion last
            x[sq][: n - 4] = rng.normal(size=n - 4)
            x[sq.start + n - 4 : sq.stop] = _unit(rng.normal(size=4))
        elif n:
            x[sq] = rng.normal(size=n) * 0.8
    x[nq:] = rng.normal(size=x.size - nq)
    return x, nq


def _links(model, x):
    # evaluate_loads forms Omega and V on every support column (the RHS only the joints' own)
    D = model.make_data()
    evaluate_loads(0.0, np.ascontiguousarray(x, dtype=float), model.arrays, D)
    return (
        D.R.copy(),
        D.r.copy(),
        D.v.copy(),
        D.w.copy(),
        D.Om.copy(),
        D.Vp.copy(),
        D.ar.copy(),
        D.alr.copy(),
    )


def _qdot(model, x):
    """qdot from the model's own kinematic equations (udot part discarded)."""
    return model.xdot(0.0, x)


def _vee(W):
    return 0.5 * np.array([W[2, 1] - W[1, 2], W[0, 2] - W[2, 0], W[1, 0] - W[0, 1]])


@pytest.mark.parametrize("seed,series", [(0, False), (1, False), (2, True)])
def test_forward_kinematics_against_finite_differences(seed, series):
    rng = np.random.default_rng(seed)
    model = _chain(rng, series=series)
    x, nq = _random_state(model, rng)
    u = x[nq:]
    udot = rng.normal(size=u.size)
    xd = _qdot(model, x)
    xd[nq:] = udot

    h = 1e-5

    def state_at(t):
        # central differences along x + xdot t give the derivatives along the motion to O(h^2);
        # xdot is tangent to the unit quaternions, so the off-sphere values do not enter
        return x + xd * t

    R, r, v, w, Om, Vp, ar, alr = _links(model, x)
    Rp, rp, vp, wp = _links(model, state_at(h))[:4]
    Rm, rm, vm, wm = _links(model, state_at(-h))[:4]
    for k in range(r.shape[0]):
        # partial velocities reproduce the velocities
        assert np.allclose(Om[k] @ u, w[k], rtol=0, atol=1e-12)
        assert np.allclose(Vp[k] @ u, v[k], rtol=0, atol=1e-12)
        # velocities are the rates of the poses
        v_fd = (rp[k] - rm[k]) / (2 * h)
        w_fd = _vee((Rp[k] - Rm[k]) / (2 * h) @ R[k].T)
        scale_v = 1.0 + np.abs(v[k]).max()
        scale_w = 1.0 + np.abs(w[k]).max()
        assert np.allclose(v_fd, v[k], rtol=0, atol=1e-7 * scale_v), (k, v_fd, v[k])
        assert np.allclose(w_fd, w[k], rtol=0, atol=1e-7 * scale_w), (k, w_fd, w[k])
        # accelerations: partial velocities times udot plus the remainder terms
        a_fd = (vp[k] - vm[k]) / (2 * h)
        al_fd = (wp[k] - wm[k]) / (2 * h)
        a = Vp[k] @ udot + ar[k]
        al = Om[k] @ udot + alr[k]
        assert np.allclose(a_fd, a, rtol=0, atol=1e-7 * (1.0 + np.abs(a).max())), (k, a_fd, a)
        assert np.allclose(al_fd, al, rtol=0, atol=1e-7 * (1.0 + np.abs(al).max())), (k, al_fd, al)


def test_fixed_joint_carries_its_parent_rigidly():
    rng = np.random.default_rng(5)
    model = _chain(rng)
    x, nq = _random_state(model, rng)
    _, _, _, w, Om, Vp, _, _ = _links(model, x)
    k_fixed, k_parent = JOINT_CHAIN.index("fixed"), JOINT_CHAIN.index("prismatic")
    assert np.array_equal(Om[k_fixed], Om[k_parent])
    assert np.allclose(w[k_fixed], w[k_parent], rtol=0, atol=1e-14)
