"""The viewer on results written by the real engine (not the synthetic files).

Two short simulations of shipped models are run once per module:

* ``models/prps/flat_circular_drop.yaml`` to 3 s: packed canopy, slack riser,
  line stretch, filling, full open (a PRPS: rigid riser body + riser spring);
* ``models/clusters/three_mains.yaml`` to 2 s: three open 25 m ringsails on
  spring risers under a 5.4 t payload at 3 km (the ~50 m system that the
  first export framed badly);
* the same with ``parameters.flyout0=12 deg`` to 1 s: canopies that start
  interpenetrating and are pushed apart by the contact model.

The scene mapping is checked on them, then real-browser checks (Debian
chromium, marker ``browser``): the PRPS file, the cluster in contact, and
``kanemb view MODEL.yaml --watch`` following an edit of the model file, and a reload in
place keeping the view the user chose.  Screenshots go to
``tests/artifacts/``.
"""

from __future__ import annotations

import io
import socket
import time
from pathlib import Path

import numpy as np
import pytest

from kanemb.viewer import scene as sc

ROOT = Path(__file__).resolve().parents[2]
ARTIFACTS = ROOT / "tests" / "artifacts"


@pytest.fixture(scope="module")
def real_files(tmp_path_factory):
    import kanemb

    d = tmp_path_factory.mktemp("real_results")
    out = {}
    for key, model, t_end, sets in (
        ("prps", "models/prps/flat_circular_drop.yaml", 3.0, []),
        ("cluster", "models/clusters/three_mains.yaml", 2.0, []),
        # Canopies started too close: they interpenetrate for the first 0.5 s.
        ("contact", "models/clusters/three_mains.yaml", 1.0, ["parameters.flyout0=12 deg"]),
    ):
        path = d / f"{key}.h5"
        kanemb.load_model(ROOT / model, overrides=sets).simulate(t_end=t_end, output=str(path))
        out[key] = path
    return out


@pytest.fixture(scope="module")
def prps(real_files):
    return sc.load_results(real_files["prps"])


@pytest.fixture(scope="module")
def cluster(real_files):
    return sc.load_results(real_files["cluster"])


def _event(r, name):
    hits = [e for e in r.events if e.name == name]
    assert hits, f"no {name} event in {r.path.name}: {[e.name for e in r.events]}"
    return hits[0]


def _drawn_points(r, i):
    """Points the picture must contain at sample i: every present body CM,
    and each framed body's extent along every axis."""
    pts = []
    for b in r.bodies.values():
        p = b.position[i]
        if not np.all(np.isfinite(p)):
            continue
        pts.append(p)
    for b in sc.framed_bodies(r):
        p = b.position[i]
        if np.all(np.isfinite(p)):
            e = sc.body_extent(r, b, i)
            pts.extend(p + e * s for s in np.vstack([np.eye(3), -np.eye(3)]))
    return np.array(pts)


# -- what the engine writes is what the viewer reads -------------------------------------


def test_real_files_load_with_roles_visuals_and_channels(prps, cluster):
    assert prps.status == "complete" and cluster.status == "complete"
    assert prps.payload.name == "payload" and prps.payload.visual["shape"] == "box"
    assert [c.name for c in prps.canopies] == ["canopy"]
    assert prps.bodies["riser"].role == "riser"
    assert {pc.body for pc in prps.parachutes} == {"canopy"}  # from the `bodies` attribute
    assert cluster.payload.visual["shape"] == "cylinder"
    assert sorted(c.name for c in cluster.canopies) == ["m1_canopy", "m2_canopy", "m3_canopy"]
    assert sorted(tp.name for tp in cluster.two_point) == ["m1_riser", "m2_riser", "m3_riser"]
    ls, fo = _event(prps, "line_stretch"), _event(prps, "full_open")
    assert 0.0 < ls.time < fo.time < 3.0
    for r in (prps, cluster):
        assert len(r.time) > 10 and r.wind is not None
        plots = sc.plot_series(r)
        # Cluster-only kinds (contact force, nearest gap) only with several canopies.
        expected = (
            set(sc.PLOT_KINDS)
            if len(r.canopies) > 1
            else set(sc.PLOT_KINDS) - {"contact_force", "nearest_gap"}
        )
        assert set(plots) == expected
        for series in plots.values():
            assert all(np.isfinite(s.values).any() for s in series)


def test_no_nan_pose_for_present_bodies(prps, cluster):
    for r in (prps, cluster):
        for b in r.bodies.values():
            present = np.all(np.isfinite(b.position), axis=1)
            assert present.all(), f"{b.name} missing samples in a run without removal"
            for i in range(0, len(r.time), max(1, len(r.time) // 60)):
                pos, q, vis = sc.body_pose(b, i)
                assert vis and np.all(np.isfinite(pos)) and np.all(np.isfinite(q))
                assert abs(np.linalg.norm(q) - 1.0) < 1e-9
                np.testing.assert_allclose(pos, b.position[i])


def test_canopy_diameter_follows_recorded_channel(prps, cluster):
    canopy = prps.bodies["canopy"]
    chan = sc.parachute_for(prps, "canopy").diameter
    drawn = np.array([sc.canopy_diameter(prps, canopy, i) for i in range(len(prps.time))])
    floor = sc.MIN_DIAMETER_FRACTION * np.nanmax(chan)
    np.testing.assert_allclose(drawn, np.maximum(chan, floor))
    # Packed before line stretch, then inflating to full open.
    ls, fo = _event(prps, "line_stretch"), _event(prps, "full_open")
    i_ls, i_fo = sc.sample_index(prps.time, ls.time), sc.sample_index(prps.time, fo.time)
    assert drawn[0] < 0.2 * drawn[i_fo + 1]
    assert drawn[(i_ls + i_fo) // 2] < drawn[i_fo + 1]
    assert drawn[-1] == pytest.approx(chan[-1]) and chan[-1] > 5.0  # 28 ft canopy, ~0.68 D0
    # The drawn skirt really has that diameter.
    unit_v, _ = sc.canopy_mesh(1.0, sc.canopy_height(prps, canopy), 24)
    skirt = sc.skirt_seam_points(sc.canopy_vertices(unit_v, drawn[-1]), 24)
    np.testing.assert_allclose(np.linalg.norm(skirt[:, :2], axis=1), 0.5 * drawn[-1])
    for c in cluster.canopies:
        d = sc.parachute_for(cluster, c.name).diameter
        assert sc.canopy_diameter(cluster, c, len(cluster.time) - 1) == pytest.approx(d[-1])


def test_riser_lines_coloured_by_tension_slack_dashed(prps, cluster):
    # PRPS: the riser is a rigid body; its line runs from the payload attach
    # point to the riser end and carries the riser spring's tension.
    (rl,) = prps.riser_lines
    spring = next(tp for tp in prps.two_point if tp.name == "riser")
    assert rl.tension is spring.tension
    length = np.linalg.norm(rl.point_b - rl.point_a, axis=1)
    np.testing.assert_allclose(length, 10.0, rtol=1e-6)  # riser_length
    attach = prps.payload.position + np.einsum(
        "nij,j->ni", sc.rotation_matrices(prps.payload.orientation), [0.0, 0.0, 0.5]
    )
    np.testing.assert_allclose(rl.point_a, attach, atol=1e-6)
    t_max = sc.tension_scale(prps)
    assert t_max == pytest.approx(np.nanmax(spring.tension))
    # Before line stretch the riser is slack: grey and dashed.
    assert spring.tension[0] <= 0
    pts, cols = sc.frame_force_lines(prps, 0, t_max)
    riser_segs = pts[-sc.DASHES :]
    assert np.allclose(cols[-sc.DASHES :], sc.SLACK_COLOR)
    covered = np.linalg.norm(riser_segs[:, 1] - riser_segs[:, 0], axis=1).sum()
    assert covered == pytest.approx(0.5 * 10.0)
    # At peak load it is taut, solid and red end of the map.
    k = int(np.nanargmax(spring.tension))
    pts, cols = sc.frame_force_lines(prps, k, t_max)
    np.testing.assert_allclose(cols[-1, 0], sc.TENSION_COLORMAP[-1], atol=1e-9)
    assert np.linalg.norm(pts[-sc.DASHES :, 1] - pts[-sc.DASHES :, 0], axis=1).sum() == pytest.approx(10.0)
    # Cluster: each riser spring goes from the payload to its canopy's
    # confluence, where the suspension lines meet.
    i = len(cluster.time) - 1
    for c in cluster.canopies:
        tp = next(t for t in cluster.two_point if c.name in t.bodies)
        np.testing.assert_allclose(sc.confluence_point(cluster, c, i), tp.point_b[i])
        assert tp.tension[i] > 0
    pts, cols = sc.frame_force_lines(cluster, i)
    assert len(pts) == 3 * sc.DASHES and not np.allclose(cols, sc.SLACK_COLOR)


@pytest.mark.parametrize("mode", ["system", "payload", "cluster"])
def test_camera_framing_contains_all_bodies(prps, cluster, mode):
    for r in (prps, cluster):
        d = sc.framing_distance(r, mode)
        for i in range(0, len(r.time), max(1, len(r.time) // 40)):
            pos, look = sc.framing_camera(r, i, d, mode)
            pts = _drawn_points(r, i)
            inside = sc.in_view(pts, pos, look)
            assert inside.all(), f"{r.path.name} t={r.time[i]:.2f} {mode}: {pts[~inside]} out of view"
        # Framed on the system, not on the trajectory or the altitude: close
        # enough that the system fills a good part of the view.
        assert d < 6.0 * sc.system_size([r]), (r.path.name, mode, d)


def test_ground_stays_out_of_view_at_altitude_and_is_sized_on_the_system(cluster, prps):
    for r in (prps, cluster):
        size = sc.system_size([r])
        g = sc.ground_grid([r], size)
        # Not 0.6 x altitude any more: the landing area plus a few system sizes.
        assert (
            g["width"]
            <= 2 * sc.GRID_PAD_SIZES * size + 2 * 10.0 + np.ptp(r.payload.position[:, 0]) + 2 * g["cell"]
        )
        assert size / 8 <= g["cell"] <= size
        pos, look = sc.framing_camera(r, 0, sc.framing_distance(r))
        c, w = g["center"], 0.5 * g["width"]
        corners = np.array([[c[0] + sx * w, c[1] + sy * w, 0.0] for sx in (-1, 1) for sy in (-1, 1)] + [c])
        assert not sc.in_view(corners, pos, look).any(), "ground grid in view at 1.5-3 km altitude"


def test_export_follows_the_system(cluster, tmp_path):
    from kanemb.viewer import export

    out = export.export_html([cluster], tmp_path / "cluster.html", fps=5.0)
    assert out.stat().st_size > 10_000
    d = sc.framing_distance(cluster)
    cam, look = sc.VIEW_DIRECTION * d, np.zeros(3)  # the export's fixed camera
    for t in np.linspace(cluster.time[0], cluster.time[-1], 7):
        i = sc.sample_index(cluster.time, t)
        offset = export.scene_offset(cluster, t)
        np.testing.assert_allclose(offset, -sc.system_centre(cluster, i))
        assert sc.in_view(_drawn_points(cluster, i) + offset, cam, look).all()


# -- one real browser on a real file --------------------------------------------------------


def _free_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _canvas(pg, name):
    from PIL import Image

    boxes = [c.bounding_box() for c in pg.locator("canvas").all()]
    box = max((b for b in boxes if b and b["width"] > 0), key=lambda b: b["width"] * b["height"])
    png = pg.screenshot(clip=box, path=str(ARTIFACTS / f"{name}.png"))
    return np.asarray(Image.open(io.BytesIO(png)).convert("RGB")).astype(int)


def _background_differs(img):
    flat = img.reshape(-1, 3)
    q = flat // 8
    code = (q[:, 0] << 10) | (q[:, 1] << 5) | q[:, 2]
    top = int(np.argmax(np.bincount(code, minlength=1 << 15)))
    bg = np.array([top >> 10, (top >> 5) & 31, top & 31]) * 8 + 4
    return np.abs(img - bg).sum(axis=2) > 30


def _reddish(img):
    r, g, b = img[..., 0], img[..., 1], img[..., 2]
    return (r > 150) & (r > g + 60) & (r > b + 60)


@pytest.mark.browser
def test_live_viewer_draws_real_prps_framed(real_files, prps, chromium):
    from kanemb.viewer.app import run_viewer

    ARTIFACTS.mkdir(parents=True, exist_ok=True)
    fo = _event(prps, "full_open")
    handle = run_viewer([str(real_files["prps"])], port=_free_port(), open_browser=False, block=False)
    try:
        pg = chromium.new_page()
        try:
            pg.goto(handle.url)
            pg.locator("[role=slider]").first.wait_for(state="visible")
            pg.add_style_tag(content=".mantine-Notifications-root{display:none !important}")
            # Jump to a moment after full open with its event button,
            # then let the follow camera and the picture settle.
            pg.get_by_role("button", name=f"full_open @ {fo.time:.2f} s").click()
            pg.wait_for_function(
                "t => Math.abs(parseFloat(document.querySelector('[role=slider]')"
                ".getAttribute('aria-valuenow')) - t) < 1e-3",
                arg=fo.time,
            )
            assert handle.app.slider.value == pytest.approx(fo.time)
            handle.app.set_time(prps.time[-1])
            deadline = time.monotonic() + 30.0
            while True:
                img = _canvas(pg, "real_prps_live")
                red = _reddish(img)
                if red.mean() > 0.003 or time.monotonic() > deadline:
                    break
                pg.wait_for_timeout(700)
            assert _background_differs(img).mean() > 0.01, "scene looks blank"
            assert red.mean() > 0.003, f"open canopy not drawn ({red.mean():.4f} red pixels)"
            # Framed: the canopy is well inside the view, not at an edge.
            ys, xs = np.nonzero(red)
            h, w = red.shape
            assert 0.15 * w < xs.mean() < 0.85 * w and 0.1 * h < ys.mean() < 0.8 * h, (
                xs.mean(),
                ys.mean(),
                w,
                h,
            )
            # The payload box (orange top, brown sides) is in the picture
            # too, away from the edges.
            r, g, b = img[..., 0], img[..., 1], img[..., 2]
            box = (r > 150) & (g > 90) & (g < 190) & (b < 110) & (r - b > 90)
            assert box.sum() > 30, f"payload not drawn ({box.sum()} payload-coloured pixels)"
            ys, xs = np.nonzero(box)
            assert 0.05 * w < xs.mean() < 0.95 * w and 0.05 * h < ys.mean() < 0.95 * h
        finally:
            pg.close()
    finally:
        handle.stop()


def test_contact_is_detected_and_plotted(real_files):
    from kanemb.viewer import analysis as an

    r = sc.load_results(real_files["contact"])
    cans = r.canopies
    assert len(cans) == 3
    pen = r.channels[f"forces/{sc.parachute_for(r, cans[0].name).name}/penetration"][0]
    assert pen[0] > 1.0  # metres of interpenetration at the start
    assert all(sc.canopy_in_contact(r, c, 0) for c in cans)
    i_end = len(r.time) - 1
    assert pen[i_end] == 0 and not any(sc.canopy_in_contact(r, c, i_end) for c in cans)
    kinds = sc.plot_series(r)
    assert {"contact_force", "nearest_gap"} <= set(kinds)
    gap0 = {ro.key: ro.value for ro in an.readouts(r, 0.0)}
    assert min(v for k, v in gap0.items() if k.startswith("nearest_gap:")) == pytest.approx(-pen[0])


def _magenta(img):
    r, g, b = img[..., 0], img[..., 1], img[..., 2]
    return (r > 170) & (b > 140) & (g < 90)


@pytest.mark.browser
def test_cluster_canopies_labelled_coloured_and_contact_highlighted(real_files, chromium):
    from kanemb.viewer.app import run_viewer

    ARTIFACTS.mkdir(parents=True, exist_ok=True)
    handle = run_viewer([str(real_files["contact"])], port=_free_port(), open_browser=False, block=False)
    pg = chromium.new_page()
    try:
        pg.goto(handle.url)
        pg.locator("[role=slider]").first.wait_for(state="visible")
        pg.add_style_tag(content=".mantine-Notifications-root{display:none !important}")
        r = handle.app.results[0]
        handle.app.jump_to(0.0)
        # One label per canopy (drawn in the 3D view, above the canopy).
        labels = {body.name: lab for _k, body, lab in handle.app.scene._label_nodes}
        assert sorted(labels) == sorted(c.name for c in r.canopies)
        assert all(lab.visible and lab.text == name for name, lab in labels.items())
        deadline = time.monotonic() + 30.0
        while True:
            img = _canvas(pg, "cluster_contact")
            if _magenta(img).mean() > 0.002 or time.monotonic() > deadline:
                break
            pg.wait_for_timeout(700)
        assert _magenta(img).mean() > 0.002, "canopies in contact are not highlighted"
        handle.app.jump_to(float(r.time[-1]))
        deadline = time.monotonic() + 30.0
        while True:
            img = _canvas(pg, "cluster_apart")
            red, r_, g_, b_ = _reddish(img), img[..., 0], img[..., 1], img[..., 2]
            blue = (b_ > 150) & (b_ > r_ + 60) & (b_ > g_ + 20)
            amber = (r_ > 180) & (g_ > 110) & (b_ < 90) & (r_ - g_ < 110)
            done = red.mean() > 0.001 and blue.mean() > 0.001 and amber.mean() > 0.001
            if (done and not _magenta(img).any()) or time.monotonic() > deadline:
                break
            pg.wait_for_timeout(700)
        assert _magenta(img).mean() < 1e-4, "highlight stays after the contact ended"
        assert red.mean() > 0.001 and blue.mean() > 0.001 and amber.mean() > 0.001, (
            "the three canopies are not drawn in three colours",
            red.mean(),
            blue.mean(),
            amber.mean(),
        )
        # Contact force and nearest gap are offered as plots.
        assert pg.get_by_text("Contact force [N]").count() >= 1
        assert pg.get_by_text("Nearest gap [m]").count() >= 1
    finally:
        pg.close()
        handle.stop()


def _first_client(server, timeout_s=20.0):
    """The first browser client once it has reported its camera (viser registers a client on
    its first camera message, a moment after the page shows its controls)."""
    deadline = time.monotonic() + timeout_s
    while True:
        for client in server.get_clients().values():
            try:
                client.camera.position  # noqa: B018  (raises until the browser has reported)
            except AssertionError:
                continue
            return client
        assert time.monotonic() < deadline, "no browser client reported its camera"
        time.sleep(0.1)


def _camera(client):
    """The client's camera ``(position, look_at)`` [m], as the browser last reported it or the
    server last set it."""
    cam = client.camera
    return np.array(cam.position), np.array(cam.look_at)


@pytest.mark.browser
def test_a_reload_keeps_the_view_the_user_chose(real_files, prps, chromium):
    """A free camera the user moved stays where it is across a reload in
    place: re-sending the scene's up direction made the browser snap its
    camera back to the initial pose (viser re-applies the initial camera on
    any change of the root's orientation), every reload, in every camera mode."""
    from kanemb.viewer.app import serve

    handle = serve([prps], "127.0.0.1", _free_port())
    app = handle.app
    pg = chromium.new_page()
    try:
        pg.goto(handle.url)
        pg.locator("[role=slider]").first.wait_for(state="visible")
        client = _first_client(handle.server)
        app.jump_to(2.5)
        app.camera_dd.value = "Free"
        pg.wait_for_timeout(1_000)
        start = _camera(client)
        initial = np.array(handle.server.initial_camera.position)
        # The user's view: 30 m aside and 10 m up from where the follow left it.
        client.camera.position = start[0] + np.array([0.0, -30.0, 10.0])
        pg.wait_for_timeout(1_000)  # applied in the browser, which reports it back
        chosen = _camera(client)
        assert not np.allclose(chosen[0], initial, atol=1.0), "the chosen view is the initial one"
        app.reload([sc.load_results(real_files["prps"])])
        pg.wait_for_timeout(3_000)
        kept = _camera(client)
        np.testing.assert_allclose(kept[0], chosen[0], atol=1e-3, err_msg="camera moved by the reload")
        np.testing.assert_allclose(kept[1], chosen[1], atol=1e-3, err_msg="camera target moved by the reload")
    finally:
        pg.close()
        handle.stop()


@pytest.mark.browser
def test_watch_reloads_after_an_edit_of_the_model(tmp_path, chromium):
    from kanemb.viewer.watch import watch_viewer

    ARTIFACTS.mkdir(parents=True, exist_ok=True)
    model = tmp_path / "drop.yaml"
    text = (ROOT / "models/prps/flat_circular_drop.yaml").read_text()
    assert "  D0: 28 ft\n" in text
    model.write_text(text)
    handle = watch_viewer(str(model), t_end=3.0, port=_free_port(), open_browser=False, block=False)
    assert not isinstance(handle, list), handle
    app = handle.app
    pg = chromium.new_page()
    try:
        pg.goto(handle.url)
        pg.locator("[role=slider]").first.wait_for(state="visible")
        pg.add_style_tag(content=".mantine-Notifications-root{display:none !important}")
        r0 = app.results[0]
        t_show = 2.5  # after full open
        app.jump_to(t_show)
        pg.wait_for_timeout(3_000)
        before = _reddish(_canvas(pg, "watch_before")).mean()
        plot = pg.locator(".uplot", has_text="Tension [N]")
        plot_before = plot.screenshot(path=str(ARTIFACTS / "watch_tension_before.png"))
        peak_before = r0.two_point[0].tension.max()
        assert before > 0.001

        def camera_offset():
            cams = [c.camera for c in handle.server.get_clients().values()]
            return np.asarray(cams[0].position) - np.asarray(cams[0].look_at)

        offset_before = camera_offset()
        # Save a bigger canopy: D0 28 ft -> 40 ft.
        model.write_text(text.replace("  D0: 28 ft\n", "  D0: 40 ft\n"))
        deadline = time.monotonic() + 120.0
        while app.results[0] is r0 and time.monotonic() < deadline:
            time.sleep(0.5)
        r1 = app.results[0]
        assert r1 is not r0, "no reload after the edit"
        assert float(app.slider.value) == pytest.approx(t_show)  # time cursor kept
        # Camera kept: same viewing offset from the followed point (not
        # re-framed; the browser reports its camera back with some delay).
        deadline = time.monotonic() + 10.0
        while not np.allclose(camera_offset(), offset_before, rtol=1e-6, atol=1e-6):
            if time.monotonic() > deadline:
                break
            time.sleep(0.2)
        np.testing.assert_allclose(camera_offset(), offset_before, rtol=1e-6, atol=1e-6)
        # ... and looking at the new run's followed point, not back at the
        # start (the initial camera has the same offset, so the offset alone
        # cannot tell the two apart).
        target = app.scene.follow_point(t_show, app.camera_mode)
        deadline = time.monotonic() + 10.0

        def look_at():
            return np.asarray(next(iter(handle.server.get_clients().values())).camera.look_at)

        while not np.allclose(look_at(), target, atol=1e-3) and time.monotonic() < deadline:
            time.sleep(0.2)
        np.testing.assert_allclose(look_at(), target, atol=1e-3)
        i = sc.sample_index(r1.time, t_show)
        assert (
            r1.parachutes[0].diameter[i] > 1.3 * r0.parachutes[0].diameter[sc.sample_index(r0.time, t_show)]
        )
        deadline = time.monotonic() + 30.0
        while True:
            after = _reddish(_canvas(pg, "watch_after")).mean()
            if after > 1.4 * before or time.monotonic() > deadline:
                break
            pg.wait_for_timeout(700)
        assert after > 1.4 * before, f"drawn canopy did not grow: {before:.4f} -> {after:.4f} red pixels"
        assert r1.two_point[0].tension.max() != peak_before
        plot = pg.locator(".uplot", has_text="Tension [N]")
        plot_after = plot.screenshot(path=str(ARTIFACTS / "watch_tension_after.png"))
        assert plot_after != plot_before, "tension plot unchanged"

        # A model error: shown in the page with file:line, last good run kept.
        model.write_text(text.replace("  D0: 28 ft\n", "  D0: 40 fx\n"))
        pg.get_by_text("Model errors").first.wait_for(state="visible", timeout=60_000)
        line = text.splitlines().index("  D0: 28 ft") + 1
        assert pg.get_by_text(f"{model}:{line}:").count() >= 1
        assert app.results[0] is r1
        assert _reddish(_canvas(pg, "watch_error")).mean() > 0.5 * after
    finally:
        pg.close()
        handle.stop()
