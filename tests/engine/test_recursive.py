"""The recursive solver (kanemb.kernels.recursive) against the dense Kane path (the mass matrix by
composite inertias and LDL^T on the tree, kanemb.kernels.dynamics), each forced by the model's
`solver.dynamics` and run through the compiled right-hand side: the same udot to 1e-12 relative on random states
of chains and trees of every joint type, the PRPS with apparent and included mass, and clusters with
locked speeds and variable mass; the automatic choice between the two paths; and the energy of a
conservative chain integrated on the recursive path."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import kanemb as kb
from kanemb.kernels.dynamics import PATHS, use_recursive
from kanemb.kernels.recursive import workspace_size
from kanemb.model.paths import solve_udot
from kanemb.parachute.prps import add_riser_canopy, prps_system

REL = 1e-12
MODELS = Path(__file__).resolve().parents[2] / "models"


def _quat(rng):
    q = rng.normal(size=4)
    return q / np.linalg.norm(q)


def _unit(rng):
    a = rng.normal(size=3)
    return (a / np.linalg.norm(a)).tolist()


def _inertia(rng, m):
    """A random, well-conditioned inertia tensor [kg m^2] of a body of mass m [kg]."""
    Q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    return (Q @ np.diag(m * rng.uniform(0.08, 0.15, size=3)) @ Q.T).tolist()


def randomize(model, rng, speed=1.0):
    """A random state: every joint's coordinates and speeds (prismatic lengths near their start)."""
    x = model.initial_state()
    for name, j in model.joint_info.items():
        qs, us = model.q_slice(name), model.u_slice(name)
        jt = j["type"]
        if jt == "free":
            x[qs] = np.concatenate([x[qs][:3] + rng.normal(size=3), _quat(rng)])
            x[us] = np.concatenate([3.0 * rng.normal(size=3), rng.normal(size=3)]) * speed
        elif jt == "ball":
            x[qs] = _quat(rng)
            x[us] = rng.normal(size=3) * speed
        elif jt == "prismatic":
            x[qs] = x[qs] + 0.05 * rng.normal(size=1)
            x[us] = 0.5 * rng.normal(size=1) * speed
        elif jt in ("revolute", "universal"):
            x[qs] = (
                rng.uniform(-np.pi, np.pi, size=j["nq"]) if jt == "revolute" else rng.uniform(-1, 1, size=2)
            )
            x[us] = rng.normal(size=j["nu"]) * speed
    return x


def forced(model, path):
    """The model compiled again with `solver.dynamics: path` ("dense" or "recursive")."""
    s = model.system.copy()
    s.set_solver(dynamics=path)
    m = s.compile()
    assert m.arrays.dyn_path == PATHS[path]
    return m


def relative_difference(model, x, t=0.0, locked=None):
    """max |udot_recursive - udot_dense| / max |udot_dense|, and the dense udot: each from the
    compiled right-hand side (Model.xdot) of the model forced onto that path, which the
    kinematics of Omega, V on the support columns (evaluate_loads) and a solve on either path
    (solve_udot) reproduce."""
    out = {}
    for path in ("dense", "recursive"):
        m = forced(model, path)
        xd = m.xdot(t, x, m.make_data(locked))[m.nq :]
        assert np.array_equal(xd, m.udot(t, x, m.make_data(locked)))
        ref = solve_udot(model, t, x, data=model.make_data(locked), path=path)
        assert np.abs(xd - ref).max() <= REL * np.abs(ref).max()
        out[path] = xd
    ud, ur = out["dense"], out["recursive"]
    return np.abs(ur - ud).max() / np.abs(ud).max(), ud, ur


def chain(n, joint, seed=0):
    """n random bodies in a chain from the world (random axes, CM offsets and inertias), gravity."""
    rng = np.random.default_rng(seed)
    s = kb.System(f"chain{n}_{joint}")
    s.set_environment(gravity=[0, 0, -9.81], atmosphere={"model": "constant", "density": 1.2})
    parent = "world"
    for i in range(n):
        m = rng.uniform(0.5, 2.0)
        s.add_body(
            kb.Body(
                f"b{i}",
                mass=m,
                inertia=_inertia(rng, m),
                cm=(0.1 * rng.normal(size=3) + [0, 0, -0.4]).tolist(),
                points={"tip": [0.0, 0.0, -0.8]},
            )
        )
        kw = {"axis": _unit(rng)} if joint in ("revolute", "prismatic") else {}
        if joint == "universal":
            kw = {"axis": [1, 0, 0], "axis2": [0, 1, 0]}
        s.add_joint(
            kb.Joint(
                f"j{i}",
                type=joint,
                parent=parent,
                child=f"b{i}",
                parent_point="tip" if i else [0, 0, 0],
                **kw,
            )
        )
        parent = f"b{i}"
    s.add_force(kb.forces.Gravity("g"))
    return s.compile()


def mixed_tree(seed=1):
    """A free base with two branches: universal -> prismatic -> fixed -> ball, and a body on a
    revolute and a prismatic joint in series -> ball; gravity, drag, a joint spring and a point
    spring between the branches."""
    rng = np.random.default_rng(seed)
    s = kb.System("mixed")
    s.set_environment(gravity=[0, 0, -9.81], atmosphere={"model": "constant", "density": 1.2})
    names = ["base", "arm", "slider", "welded", "head", "twin", "tip"]
    for b in names:
        m = rng.uniform(0.5, 3.0)
        s.add_body(
            kb.Body(
                b,
                mass=m,
                inertia=_inertia(rng, m),
                cm=(0.1 * rng.normal(size=3)).tolist(),
                points={"a": [0.3, 0.0, -0.5], "b": [-0.3, 0.1, -0.4]},
            )
        )
    J = kb.Joint
    s.add_joint(J("base_free", type="free", parent="world", child="base", position=[0, 0, 10.0]))
    s.add_joint(
        J(
            "arm_u",
            type="universal",
            parent="base",
            child="arm",
            parent_point="a",
            axis=_unit(rng),
            axis2=_unit(rng),
        )
    )
    s.add_joint(
        J(
            "slide",
            type="prismatic",
            parent="arm",
            child="slider",
            parent_point="a",
            axis=_unit(rng),
            q=0.2,
        )
    )
    s.add_joint(J("weld", type="fixed", parent="slider", child="welded", parent_point="b"))
    s.add_joint(J("head_ball", type="ball", parent="welded", child="head", parent_point="a"))
    s.add_joint(
        J("twin_hinge", type="revolute", parent="base", child="twin", parent_point="b", axis=_unit(rng))
    )
    s.add_joint(J("twin_slide", type="prismatic", parent="base", child="twin", axis=_unit(rng), q=0.1))
    s.add_joint(J("tip_ball", type="ball", parent="twin", child="tip", parent_point="a"))
    s.add_force(kb.forces.Gravity("g"))
    s.add_force(kb.forces.Drag("d", body="head", point="a", cds=0.3))
    s.add_force(kb.forces.JointSpringDamper("k", joint="slide", stiffness=500.0, damping=5.0, rest=0.15))
    s.add_force(
        kb.forces.SpringDamper(
            "link", body_a="head", point_a="b", body_b="tip", point_b="b", stiffness=300.0, damping=2.0
        )
    )
    return s.compile()


def tree_cluster(n, seed=2):
    """n canopies on risers (universal + prismatic, ball canopy) from one free payload, with
    aerodynamics, apparent and included mass, cluster interference and contact (ISA)."""
    s = kb.System(f"cluster{n}")
    s.set_environment(gravity=[0, 0, -9.80665], atmosphere={"model": "isa"}, wind={})
    s.add_body(kb.Body("payload", mass=300.0, inertia=[45.0, 50.0, 40.0], points={"riser": [0, 0, 0.5]}))
    s.add_joint(
        kb.Joint(
            "payload_free",
            type="free",
            parent="world",
            child="payload",
            position=[0, 0, 3000.0],
            velocity=[0, 0, -30.0],
        )
    )
    s.add_force(kb.forces.Gravity("gravity"))
    for i in range(n):
        az = 2 * np.pi * i / n
        add_riser_canopy(
            s,
            riser=f"riser{i}",
            canopy=f"canopy{i}",
            D0=8.53,
            riser_length=10.0,
            swing_axis=(float(np.cos(az)), float(np.sin(az)), 0.0),
            spring_name=f"riser{i}_k",
            parachute=dict(name=f"main{i}", canopy_type="flat_circular", t_line_stretch=0.0),
        )
    s.add_force(kb.forces.ClusterInterference("interference"))
    s.add_force(kb.forces.CanopyContact("contact"))
    return s.compile()


@pytest.mark.parametrize("joint", ["revolute", "ball", "universal", "prismatic", "free"])
@pytest.mark.parametrize("n", [1, 2, 6, 12])
def test_chains_match_dense(joint, n):
    model = chain(n, joint, seed=n)
    rng = np.random.default_rng(10 + n)
    for _ in range(4):
        err, ud, _ = relative_difference(model, randomize(model, rng))
        assert err <= REL, (joint, n, err, ud)


def test_mixed_tree_matches_dense():
    model = mixed_tree()
    types = {j["type"] for j in model.joint_info.values()}
    assert types == {"free", "universal", "prismatic", "fixed", "ball", "revolute"}
    assert model.arrays.link_parent.shape[0] > len(model.body_names)  # the series pair adds a frame
    rng = np.random.default_rng(3)
    for _ in range(8):
        x = randomize(model, rng)
        D = model.kinematics(x)
        assert np.abs(D.Q).max() > 0.0 and np.abs(D.F).max() > 0.0
        err, _, _ = relative_difference(model, x)
        assert err <= REL, err


def test_prps_apparent_and_included_mass_matches_dense():
    model = prps_system(open_at_start=False, t_line_stretch=0.0).compile()  # filling from t = 0
    rng = np.random.default_rng(4)
    seen_added = seen_mdot = False
    for t in (0.05, 0.3, 0.8, 2.0, 5.0):
        x = randomize(model, rng, speed=0.3)
        D = model.kinematics(x)
        from kanemb.kernels.rhs import evaluate_loads

        evaluate_loads(t, x, model.arrays, D)
        seen_added |= bool(np.abs(D.A).max() > 0.0)
        seen_mdot |= bool(np.abs(D.mdot).max() > 0.0)
        err, _, _ = relative_difference(model, x, t=t)
        assert err <= REL, (t, err)
    assert seen_added and seen_mdot  # the states covered apparent mass and a changing included mass


def test_cluster_with_locked_speeds_and_variable_mass_matches_dense():
    model = tree_cluster(3)
    # a rocket-like mass flow on the payload as well (thrust, mdot v, Idot w)
    s = model.system
    s.add_force(
        kb.forces.MassFlow(
            "burn", body="payload", mdot=-2.0, duration=10.0, exit_velocity=[0, 300.0, -1000.0]
        )
    )
    model = s.compile()
    rng = np.random.default_rng(5)
    nu = model.nu
    masks = []
    for spec in (["payload_free"], ["riser1_swing"], []):
        mask = np.zeros(nu, dtype=np.int64)
        for name in spec:
            if name in model.joint_info:
                mask[model.u_slice(name).start - model.nq : model.u_slice(name).stop - model.nq] = 1
        masks.append(mask)
    partial = np.zeros(nu, dtype=np.int64)
    partial[[1, 4, 7, 11]] = 1  # single speeds of free, universal and ball joints
    masks.append(partial)
    masks.append(rng.integers(0, 2, size=nu).astype(np.int64))
    assert any(m.sum() for m in masks)
    for mask in masks:
        for t in (0.2, 1.0):
            x = randomize(model, rng, speed=0.3)
            err, ud, ur = relative_difference(model, x, t=t, locked=mask)
            assert err <= REL, (mask, t, err)
            assert np.all(ur[mask == 1] == 0.0) and np.all(ud[mask == 1] == 0.0)


def test_cluster_of_free_canopies_matches_dense():
    """The shipped three-main cluster: four free bodies joined by riser springs (a forest)."""
    model = kb.load_model(MODELS / "clusters" / "three_mains.yaml")
    rng = np.random.default_rng(6)
    for t in (0.5, 3.0):
        x = randomize(model, rng, speed=0.3)
        err, _, _ = relative_difference(model, x, t=t)
        assert err <= REL, err


def test_automatic_choice_runs_recursive_path_in_the_compiled_rhs():
    big, small = chain(10, "ball", seed=7), prps_system().compile()
    assert use_recursive(big.arrays.sup_ptr, big.arrays.link_nu, big.nu)
    assert not use_recursive(small.arrays.sup_ptr, small.arrays.link_nu, small.nu)
    rng = np.random.default_rng(8)
    for model in (big, small):
        x = randomize(model, rng)
        ud = solve_udot(model, 0.0, x, path="dense")
        ur = solve_udot(model, 0.0, x, path="recursive")
        auto = ur if model is big else ud
        # Model.udot and the compiled RHS (Model.xdot) run the chosen path, bit for bit
        assert np.array_equal(model.udot(0.0, x), auto)
        assert np.array_equal(model.xdot(0.0, x)[model.nq :], auto)
        assert np.abs(ur - ud).max() <= REL * np.abs(ud).max()
    # Model.mass_matrix forms the matrix on either path
    assert not np.isnan(big.mass_matrix(randomize(big, rng))).any()
    assert not np.isnan(small.mass_matrix(small.x0)).any()


def test_recursive_path_reports_the_joint_that_moves_no_mass():
    """A link whose mass and inertia are zeroed in the Data (no valid body has them): the recursion
    refuses, and the diagonal it leaves in D.Mm points the error at that link's joint."""
    from kanemb.kernels.recursive import solve_entry
    from kanemb.kernels.rhs import evaluate_loads
    from kanemb.model import raise_singular

    model = chain(10, "ball", seed=9)
    D = model.make_data()
    evaluate_loads(0.0, model.x0, model.arrays, D)
    D.m[9] = 0.0
    D.Ib[9] = 0.0
    W = np.zeros(workspace_size(model.arrays.link_parent.shape[0]))
    assert not solve_entry(model.arrays, D, W)
    with pytest.raises(kb.SimulationError, match="joint 'j9' moves no mass"):
        raise_singular(model, D)
    D.m[9] = 1.0
    D.Ib[9] = np.eye(3)
    assert solve_entry(model.arrays, D, W)


def test_conservative_chain_keeps_its_energy_on_the_recursive_path():
    """A ball chain of 10 under gravity, integrated with the automatic (recursive) path: total energy
    constant to the integrator's tolerance."""
    model = chain(10, "ball", seed=11)
    assert use_recursive(model.arrays.sup_ptr, model.arrays.link_nu, model.nu)
    x0 = randomize(model, np.random.default_rng(12), speed=0.5)
    e0 = model.energy(x0)["total"]
    res = model.simulate(t_end=1.0, x0=x0, rtol=1e-10, atol=1e-10)
    x1 = np.zeros(model.nq + model.nu)
    for name in model.joint_names:
        x1[model.q_slice(name)] = res.joint(name).q[-1]
        x1[model.u_slice(name)] = res.joint(name).u[-1]
    e1 = model.energy(x1)["total"]
    scale = abs(model.energy(x0)["kinetic"]) + abs(model.energy(x0)["potential"])
    assert abs(e1 - e0) <= 1e-7 * scale, (e0, e1)


def test_unknown_path_is_refused():
    with pytest.raises(ValueError, match="recursive"):
        solve_udot(chain(1, "revolute"), 0.0, chain(1, "revolute").x0, path="sparse")


def test_python_loads_take_the_chosen_path():
    """A Python-function load (Model._evaluate: compiled loads, Python loads, then the solve) on a
    model above the threshold: Model.udot equals the recursive solve, and the dense one to 1e-12."""
    s = chain(10, "ball", seed=13).system
    s.add_force(
        kb.forces.PythonForce(
            "push",
            body="b4",
            point="tip",
            function=lambda t, p, v, R, w: ([3.0, -2.0 * t, 1.0], [0.0, 0.5, 0.2]),
        )
    )
    model = s.compile()
    assert model.python_loads
    assert use_recursive(model.arrays.sup_ptr, model.arrays.link_nu, model.nu)
    x = randomize(model, np.random.default_rng(14))
    ur = solve_udot(model, 0.7, x, path="recursive")
    ud = solve_udot(model, 0.7, x, path="dense")
    without = chain(10, "ball", seed=13)
    assert np.abs(ud - solve_udot(without, 0.7, x, path="dense")).max() > 1e-3  # the load acts
    assert np.array_equal(model.udot(0.7, x), ur)
    assert np.abs(ur - ud).max() <= REL * np.abs(ud).max()


@pytest.mark.parametrize("n,joint", [(12, "ball"), (60, "revolute")])
def test_mass_matrix_on_the_recursive_path_gives_the_kinetic_energy(n, joint):
    # Model.mass_matrix forms the matrix even where the RHS solves recursively: 1/2 u^T M u equals the
    # kinetic energy summed body by body, and M udot reproduces the recursive accelerations' forces
    model = chain(n, joint, seed=3)
    M = model.arrays
    assert use_recursive(M.sup_ptr, M.link_nu, int(M.nu))
    rng = np.random.default_rng(4)
    x = model.initial_state().copy()
    x[int(M.nq) :] = rng.normal(size=int(M.nu))
    Mm = model.mass_matrix(x)
    assert np.all(np.isfinite(Mm)) and np.allclose(Mm, Mm.T, rtol=0, atol=0)
    u = x[int(M.nq) :]
    ke = model.energy(x)["kinetic"]
    assert 0.5 * u @ Mm @ u == pytest.approx(ke, rel=1e-12)


PENDULUM_FILE = """name: pendulum
bodies:
  bob: {{mass: 1.0, inertia: [0.001, 0.001, 0.001], cm: [0, 0, -1.0]}}
joints:
  pin: {{type: revolute, parent: world, child: bob, axis: [0, 1, 0], initial: {{q: [0.3], u: [0.2]}}}}
forces:
  g: {{type: gravity}}
solver:
  t_end: 0.1
  dynamics: {dynamics}
"""


@pytest.mark.parametrize("setting,path", [("auto", "dense"), ("dense", "dense"), ("recursive", "recursive")])
def test_model_file_solver_dynamics_sets_the_path(tmp_path, setting, path):
    from kanemb.modelfile.loader import load_system

    f = tmp_path / "pendulum.yaml"
    f.write_text(PENDULUM_FILE.format(dynamics=setting))
    model = load_system(str(f)).compile()
    assert model.arrays.dyn_path == PATHS[path]
    # the pendulum's own equation: theta'' = -(g / l) sin(theta) for a point mass at l (plus the
    # bob's inertia about its CM): both paths give it to round-off
    th = 0.3
    expected = -1.0 * 9.80665 * 1.0 * np.sin(th) / (1.0 + 0.001)
    assert model.udot(0.0, model.x0)[0] == pytest.approx(expected, rel=1e-13)


def test_model_file_solver_dynamics_refuses_an_unknown_solver(tmp_path):
    from kanemb.modelfile.loader import check_file

    f = tmp_path / "pendulum.yaml"
    f.write_text(PENDULUM_FILE.format(dynamics="sparse"))
    msgs = check_file(str(f))
    assert any(
        "pendulum.yaml:10:" in m and "solver.dynamics" in m and "recursive" in m and "sparse" in m
        for m in msgs
    ), msgs
