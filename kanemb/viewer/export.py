"""Standalone HTML playback of results files (``kanemb view --export``).

The page is viser's recording player: the 3D scene is rebuilt through the
same :class:`kanemb.viewer.app.PlaybackScene` as the live viewer and each
frame recorded by viser's scene serializer.  Frames are placed where the run
changes fast (:func:`kanemb.viewer.analysis.export_times`: dense around
every event and tension peak, coarse in steady descent) and each is followed
by a sleep of its simulated duration over ``speed``, so the page clock is the
simulation clock.

viser's player has no GUI panel, so the page carries its own overlay: the
time, the readouts of the live viewer at the frame shown, the event list and
the tension colour bar.  A small script keeps the overlay on the frame the
player shows (it reads the player's time slider) and pauses the player at
the first frame once the recording is loaded, so the page opens at ``t0``.

Camera: a recording cannot move the viewer's camera without locking it (the
page would undo every orbit), so by default the *scene* follows instead: the
whole scene hangs under one frame node that is moved by minus the system
centre (payload + canopies of the first file) every frame.  The camera looks
at the origin from the live viewer's framing direction and distance, and the
user can still orbit and zoom.  ``follow=False`` gives a fixed camera over the
whole trajectory instead (only useful for short, compact records).
"""

from __future__ import annotations

import html
import json
import socket
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import viser

from kanemb.viewer import analysis as an
from kanemb.viewer import scene as sc

#: Frames per second of simulated time on the even (coarse) grid.
DEFAULT_FPS = 20.0
#: Name of the frame node that carries the whole scene in a following export.
ROOT = "/world"
#: Cap on recorded frames: the page holds every frame in memory (about
#: 8 KB per frame for a single PRPS), so very long runs are coarsened.
MAX_FRAMES = 900
#: Half width [s] of the dense windows around events and peaks.
DENSE_WINDOW = 0.5


def _free_port(host: str) -> int:
    # The export server is never visited; it exists only because the
    # serializer records what a server would send.  Any free port will do.
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind((host, 0))
        return s.getsockname()[1]


def export_camera(results_list: Sequence[sc.Results], size: float) -> tuple[np.ndarray, np.ndarray]:
    """Fixed camera ``(position, look_at)`` [m] framing the whole record
    (``export_html(..., follow=False)``).

    Looks at the centre of the box holding every body position over the
    whole run, from the framing direction, far enough that all of it fits.
    """
    pts = []
    for r in results_list:
        for b in r.bodies.values():
            p = b.position[np.all(np.isfinite(b.position), axis=1)]
            if p.size:
                pts.append(p)
    allp = np.vstack(pts) if pts else np.zeros((1, 3))
    lo, hi = allp.min(axis=0), allp.max(axis=0)
    centre = 0.5 * (lo + hi)
    corners = np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])])
    d = max(sc.fit_distance(corners, centre), 2.0 * size)
    return centre + sc.VIEW_DIRECTION * d, centre


def scene_offset(results: sc.Results, t: float, last: np.ndarray | None = None) -> np.ndarray:
    """Translation [m] of the scene root at time ``t`` in a following
    export: minus the system centre of ``results`` (the previous offset
    ``last`` when nothing is present, so the view holds still)."""
    c = sc.follow_target(results, sc.sample_index(results.time, t), "system")
    if c is None:
        return np.zeros(3) if last is None else last
    return -c


def frame_times(results: Sequence[sc.Results], fps: float = DEFAULT_FPS, speed: float = 1.0) -> np.ndarray:
    """Times [s] of the exported frames: :func:`analysis.export_times` with
    an even grid of ``speed / fps`` and, within :data:`DENSE_WINDOW` of
    every event and peak, the first file's output interval (the median
    sample spacing), at most :data:`MAX_FRAMES`."""
    t = results[0].time
    out_dt = float(np.median(np.diff(t))) if len(t) > 1 else 1.0 / fps
    base = speed / fps
    return an.export_times(
        results, base_dt=base, fine_dt=min(out_dt, base), max_frames=MAX_FRAMES, window=DENSE_WINDOW
    )


def overlay_data(results: Sequence[sc.Results], times: np.ndarray, speed: float) -> dict:
    """What the page overlay shows, per frame: the readout texts of every
    file, the events and the colour-bar range (JSON-ready)."""
    labels, rows = [], []
    multi = len(results) > 1
    for r in results:
        first = an.readouts(r, float(times[0]))
        labels += [(f"{r.label}: " if multi else "") + ro.label for ro in first if ro.key != "time"]
    for t in times:
        row = []
        for r in results:
            row += [
                an.format_value(ro.value, ro.units) for ro in an.readouts(r, float(t)) if ro.key != "time"
            ]
        rows.append(row)
    events = [
        {"t": e.time, "text": f"{e.time:.2f} s {e.name}" + (f" [{e.file_label}]" if e.file_label else "")}
        for e in sc.collect_events(results)
    ]
    t_max = max([sc.tension_scale(r) for r in results] + [1.0])
    return {
        "t0": float(times[0]),
        "speed": float(speed),
        "times": [float(x) for x in times],
        "labels": labels,
        "rows": rows,
        "events": events,
        "tension_max": t_max,
        "n_files": len(results),
    }


_OVERLAY_JS = r"""
(function () {
  var D = JSON.parse(document.getElementById("kanemb-data").textContent);
  var paused = false;
  function slider() {
    var s = document.querySelectorAll("[role=slider]");
    return s.length ? s[s.length - 1] : null;
  }
  function frameAt(t) {
    var lo = 0, hi = D.times.length - 1;
    while (lo < hi) { var m = (lo + hi + 1) >> 1; if (D.times[m] <= t + 1e-9) lo = m; else hi = m - 1; }
    return lo;
  }
  function update() {
    var s = slider();
    if (!s) return;
    if (!paused) {
      // Open at t0: a keyboard Home on the player's slider rewinds it and
      // pauses it (the player pauses on any slider change).
      s.focus();
      s.dispatchEvent(new KeyboardEvent("keydown", {key: "Home", code: "Home", bubbles: true}));
      s.blur();
      paused = true;
    }
    var page = parseFloat(s.getAttribute("aria-valuenow") || "0");
    var t = D.t0 + page * D.speed;
    var i = frameAt(t);
    var box = document.getElementById("kanemb-overlay");
    box.setAttribute("data-time", D.times[i].toFixed(6));
    box.setAttribute("data-frame", String(i));
    document.getElementById("kanemb-time").textContent = "t = " + D.times[i].toFixed(3) + " s";
    var cells = document.querySelectorAll("#kanemb-overlay-readouts td.v");
    for (var k = 0; k < cells.length; k++) cells[k].textContent = D.rows[i][k];
    var ev = document.querySelectorAll("#kanemb-overlay-events li");
    for (var k = 0; k < ev.length; k++) ev[k].style.fontWeight = D.events[k].t <= D.times[i] + 1e-9 ? "bold" : "normal";
  }
  setInterval(update, 100);
})();
"""


def overlay_html(data: dict) -> str:
    """The overlay block (readouts, events, colour bar) and its script."""
    from kanemb.viewer.app import colourbar_html

    rows = "".join(
        f'<tr><td>{html.escape(lab)}</td><td class="v" style="text-align:right">{html.escape(v)}</td></tr>'
        for lab, v in zip(data["labels"], data["rows"][0])
    )
    events = "".join(f"<li>{html.escape(e['text'])}</li>" for e in data["events"])
    bar = colourbar_html(data["tension_max"], data["n_files"])
    payload = json.dumps(data, separators=(",", ":")).replace("</", "<\\/")
    return (
        f'<div id="kanemb-overlay" data-time="{data["t0"]:.6f}" data-frame="0" '
        'style="position:fixed;top:8px;right:8px;z-index:5;width:300px;max-height:90vh;overflow:auto;'
        "background:rgba(255,255,255,0.9);border:1px solid #bbb;border-radius:4px;padding:6px 8px;"
        'font-family:sans-serif;font-size:12px">'
        f'<div id="kanemb-time" style="font-weight:bold">t = {data["t0"]:.3f} s</div>'
        f'<table id="kanemb-overlay-readouts" style="width:100%">{rows}</table>'
        f"{bar}"
        f'<div style="margin-top:4px"><b>Events</b><ul id="kanemb-overlay-events" '
        f'style="margin:2px 0;padding-left:16px">{events}</ul></div></div>'
        f'<script type="application/json" id="kanemb-data">{payload}</script>'
        f"<script>{_OVERLAY_JS}</script>"
    )


def export_html(
    results_list: Sequence[sc.Results | str | Path],
    out_path: str | Path,
    *,
    fps: float = DEFAULT_FPS,
    speed: float = 1.0,
    dark_mode: bool = False,
    follow: bool = True,
) -> Path:
    """Write a standalone HTML playback of one or more results files.

    Args:
        results_list: loaded :class:`~kanemb.viewer.scene.Results` or paths.
        out_path: HTML file to write.
        fps: frames per second of page playback on the even grid [1/s]
            (:func:`frame_times`).
        speed: simulated seconds per second of page playback [-].
        dark_mode: dark page theme.
        follow: keep the first file's system (payload + canopies) centred
            in view (the scene moves, see the module doc); False: fixed
            camera over the whole trajectory.

    Returns:
        The written path.
    """
    from kanemb.viewer.app import PlaybackScene, _quiet, configure_world  # app imports this module lazily too

    results = [r if isinstance(r, sc.Results) else sc.load_results(r) for r in results_list]
    out_path = Path(out_path)
    times = frame_times(results, fps, speed)
    t0 = float(times[0])

    host = "127.0.0.1"
    with _quiet():
        server = viser.ViserServer(host=host, port=_free_port(host), verbose=False)
    try:
        configure_world(server)
        scene = PlaybackScene(server, results, root=ROOT if follow else "")
        offset = None
        if follow:
            offset = scene_offset(results[0], t0)
            scene.root_frame.position = offset
            pos, look = sc.VIEW_DIRECTION * scene.camera_distance(), np.zeros(3)
            near, far = scene.clip_planes()
        else:
            pos, look = export_camera(results, scene.size)
            dist = float(np.linalg.norm(pos - look))
            near, far = max(0.01, dist / 2000.0), max(1000.0, 20.0 * dist)
        scene.render(t0)
        server.initial_camera.position = pos
        server.initial_camera.look_at = look
        server.initial_camera.up = (0.0, 0.0, 1.0)
        server.initial_camera.near = near
        server.initial_camera.far = far
        serializer = server.get_scene_serializer()
        for prev, t in zip(times[:-1], times[1:]):
            serializer.insert_sleep(float(t - prev) / speed)
            with server.atomic():
                scene.render(float(t))
                if follow:
                    offset = scene_offset(results[0], float(t), offset)
                    scene.root_frame.position = offset
        serializer.insert_sleep(0.5)
        page = serializer.as_html(dark_mode=dark_mode)
    finally:
        with _quiet():
            server.stop()
    end = page.rindex("</body>")
    page = page[:end] + overlay_html(overlay_data(results, times, speed)) + page[end:]
    out_path.parent.mkdir(parents=True, exist_ok=True)
    out_path.write_text(page, encoding="utf-8")
    return out_path
