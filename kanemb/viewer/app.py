"""viser server for browser playback of kanemb results files.

Entry points:

* :func:`run_viewer` — load files, serve the viewer (or export HTML);
* :func:`add_view_arguments` / :func:`main_view` — the ``kanemb view`` CLI.

The 3D content is built by :class:`PlaybackScene` (shared with the HTML
export) from the pure scene data of :mod:`kanemb.viewer.scene`; the GUI,
the readouts and the playback clock live in :class:`ViewerApp`, which can
reload new results in place (``kanemb view MODEL.yaml --watch``).  All
state is held by these objects: several viewers can run in one process (the
tests do).
"""

from __future__ import annotations

import argparse
import contextlib
import dataclasses
import html
import io
import threading
import time
import webbrowser
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import viser

from kanemb.viewer import analysis as an
from kanemb.viewer import scene as sc

#: Playback speed choices (label -> simulated seconds per wall-clock second).
SPEEDS = {
    "0.1x": 0.1,
    "0.25x": 0.25,
    "0.5x": 0.5,
    "1x": 1.0,
    "2x": 2.0,
    "4x": 4.0,
    "10x": 10.0,
    "20x": 20.0,
    "50x": 50.0,
}
#: Camera modes (GUI label -> mode key understood by :func:`scene.follow_target`).
CAMERA_MODES = {
    "Follow system": "system",
    "Follow payload": "payload",
    "Follow cluster centre": "cluster",
    "Free": "free",
}
#: Wall-clock period of the playback clock [s] (about 30 frames per second).
FRAME_PERIOD = 1.0 / 30.0
#: Minimum wall-clock interval between plot cursor and readout updates while
#: playing [s]: each update re-sends the plot data, so it is throttled below
#: the frame rate.
PLOT_PERIOD = 0.15
#: Plot kinds shown when the viewer opens.
DEFAULT_PLOTS = ("altitude", "tension")
#: Plot kinds offered, in display order, with their axis title: those of
#: :data:`scene.PLOT_KINDS` and a plot of any recorded channel.
PLOT_KINDS = {**sc.PLOT_KINDS, "channel": "Channel"}
#: Seconds shown before line stretch and after full open by "Zoom to opening".
OPENING_MARGIN = (0.5, 1.0)
#: Colour of the event lines on the plots.
EVENT_LINE_COLOR = "rgba(90,90,90,0.8)"
#: GUI order of the top-level blocks (viser orders by these numbers, so a
#: reload in place puts rebuilt blocks back where they were).
ORDER = {
    "header": 0,
    "errors": 1,
    "colourbar": 2,
    "readouts": 3,
    "playback": 10,
    "peaks": 20,
    "events": 30,
    "camera": 40,
    "display": 50,
    "plots": 60,
}


def _rgb(c) -> tuple[int, int, int]:
    return sc.to_rgb255(c)


def _css(c) -> str:
    r, g, b = _rgb(c)
    return f"rgb({r},{g},{b})"


@contextlib.contextmanager
def _quiet():
    """Swallow viser's start/stop banners (the viewer prints its own, true, URL)."""
    with contextlib.redirect_stdout(io.StringIO()):
        yield


def horizon_plane(results_list: Sequence[sc.Results]) -> tuple[float, float]:
    """Radius [m] and height [m] of the plain earth disc drawn under the grid.

    A disc of 40 times the highest altitude reached (at least 20 km) just
    below the ground grid: seen from altitude it gives a horizon and an
    up/down cue where the fading grid gives none.
    """
    zmax = 0.0
    for r in results_list:
        for b in r.bodies.values():
            z = b.position[:, 2]
            z = z[np.isfinite(z)]
            if z.size:
                zmax = max(zmax, float(z.max()))
    return max(20_000.0, 40.0 * zmax), -1.0


def colourbar_html(t_max: float, n_files: int) -> str:
    """HTML of the tension colour bar: the colour map from 0 to ``t_max`` [N]
    with its end and middle values, and the slack line style.  ``data-min``
    / ``data-max`` carry the range [N] for scripts and tests."""
    stops = ", ".join(
        f"{_css(c)} {100.0 * k / (len(sc.TENSION_COLORMAP) - 1):.0f}%"
        for k, c in enumerate(sc.TENSION_COLORMAP)
    )
    scope = "one scale for all files" if n_files > 1 else "0 to the file's peak"
    mid = an.format_value(0.5 * t_max, "N")
    top = an.format_value(t_max, "N")
    slack = _css(sc.SLACK_COLOR)
    return (
        f'<div id="kanemb-colourbar" data-min="0" data-max="{t_max:.6g}" '
        'style="font-family:sans-serif;font-size:12px;padding:2px 12px">'
        f"<div><b>Line tension</b> ({scope})</div>"
        f'<div class="kanemb-colourbar-ramp" style="height:14px;border:1px solid #777;'
        f'background:linear-gradient(to right, {stops})"></div>'
        '<div style="display:flex;justify-content:space-between">'
        f"<span>0 N</span><span>{mid}</span><span>{top}</span></div>"
        f'<div><span style="display:inline-block;width:28px;border-top:3px dashed {slack};'
        'vertical-align:middle"></span> slack (tension &le; 0)</div></div>'
    )


def _cell(ro: an.Readout, k: int) -> str:
    return (
        f'<td data-key="{html.escape(ro.key)}" data-file="{k}" data-value="{ro.value:.9g}" '
        'style="text-align:right;font-variant-numeric:tabular-nums">'
        f"{html.escape(an.format_value(ro.value, ro.units))}</td>"
    )


def readouts_html(results_list: Sequence[sc.Results], t: float) -> str:
    """HTML table of :func:`analysis.readouts` for every file at ``t`` [s].

    One row per value; for a file with several parachutes, the per-canopy
    values (CdS, inflation, angle of attack, flyout, gap, contact force and
    the tension of each canopy's riser) form a grid with one column per
    parachute.  Each value cell carries ``data-key``, ``data-file`` and
    ``data-value`` (in the unit shown) for scripts and tests."""
    rows = []
    multi = len(results_list) > 1
    for k, r in enumerate(results_list):
        if multi:
            rows.append(
                f'<tr><td colspan="9" style="color:{_css(sc.file_color(k))}"><b>{html.escape(r.label)}</b></td></tr>'
            )
        ros = an.readouts(r, t)
        chutes = [pc.name for pc in r.parachutes] if len(r.parachutes) > 1 else []
        column: dict[str, tuple[str, str]] = {}  # readout key -> (parachute, quantity label)
        for pc in r.parachutes if chutes else []:
            for tp in r.two_point:
                if pc.body in tp.bodies:
                    column[f"tension:{tp.name}"] = (pc.name, "riser tension")
        for ro in ros:
            kind, _, who = ro.key.partition(":")
            if chutes and who in chutes:
                column[ro.key] = (
                    who,
                    ro.label[len(who) + 1 :] if ro.label.startswith(who + " ") else ro.label,
                )
        grid: dict[str, dict[str, an.Readout]] = {}
        for ro in ros:
            if ro.key in column:
                who, label = column[ro.key]
                grid.setdefault(label, {})[who] = ro
                continue
            rows.append(f"<tr><td>{html.escape(ro.label)}</td>{_cell(ro, k)}</tr>")
        if grid:
            head = "".join(f'<th style="text-align:right">{html.escape(c)}</th>' for c in chutes)
            rows.append(f"<tr><td></td>{head}</tr>")
            for label, cells in grid.items():
                tds = "".join(_cell(cells[c], k) if c in cells else "<td></td>" for c in chutes)
                rows.append(f"<tr><td>{html.escape(label)}</td>{tds}</tr>")
    return (
        '<div style="padding:0 12px"><table id="kanemb-readouts" style="font-family:sans-serif;'
        'font-size:12px;width:100%;border-collapse:collapse">' + "".join(rows) + "</table></div>"
    )


def configure_world(server: viser.ViserServer) -> None:
    """Settings of a server's whole scene, made once per server before any
    :class:`PlaybackScene`: +z up (the world frame of the results), viser's
    key/fill lights without shadows, no environment map.

    Once, not per scene: setting the up direction re-sends the root node's
    orientation, and the browser answers any change of it by snapping its
    camera back to the server's initial camera (viser's client re-applies
    ``initial_camera`` whenever the root's orientation changes). A reload in
    place that set it again would throw away the user's view.
    """
    s = server.scene
    # The default HDRI environment map stalls software-rendered pages
    # (headless Chromium, remote desktops) for seconds after load; plain
    # lights look as good for these simple shapes.
    s.configure_environment_map(None)
    # Shadow maps are the costliest part of a frame under software rendering.
    s.configure_default_lights(enabled=True, cast_shadow=False)
    s.set_up_direction("+z")


class PlaybackScene:
    """3D scene nodes for several results files on one viser server.

    Nodes are created once; :meth:`render` moves them to the state at a given
    time; :meth:`remove` takes them all away (reload in place; the live viewer
    gives every load its own root name, so no name is reused).  Names are
    ``<root>/run<k>/...`` per file, each run under its own frame node whose
    position is the run's placement offset (:meth:`set_placement`).

    The server's world settings come from :func:`configure_world`, called
    once by the owner of the server.

    Args:
        server: viser server.
        results_list: loaded files.
        show_frames: draw body axes.
        show_trails: draw payload and canopy trails.
        root: name of a frame node holding the whole scene ("" for none).
            The HTML export moves this frame to follow the system, since a
            recording cannot move the viewer's camera relative to it.
    """

    def __init__(
        self,
        server: viser.ViserServer,
        results_list: Sequence[sc.Results],
        *,
        show_frames: bool = False,
        show_trails: bool = True,
        root: str = "",
    ) -> None:
        self.server = server
        self.results = list(results_list)
        self.root = root.rstrip("/")
        self.size = sc.system_size(self.results)
        self._distances: dict[str, float] = {}
        self._handles: list[object] = []
        self._frames: list[viser.FrameHandle] = []
        self._canopy_nodes: list[tuple[int, sc.BodyTrack, object, np.ndarray, np.ndarray, tuple]] = []
        self._body_nodes: list[tuple[int, sc.BodyTrack, viser.FrameHandle]] = []
        self._label_nodes: list[tuple[int, sc.BodyTrack, object]] = []
        self._force_nodes: dict[int, object] = {}
        self._susp_nodes: dict[int, object] = {}
        self._contact_nodes: dict[int, object] = {}
        self._trail_nodes: list[tuple[int, sc.BodyTrack, object]] = []
        self._wind_nodes: dict[int, object] = {}
        self._run_frames: list[viser.FrameHandle] = []
        # One tension scale for every file, so a colour means one tension.
        self.tension_max = max([sc.tension_scale(r) for r in self.results] + [1.0])
        self.offsets = [np.zeros(3) for _ in self.results]
        self.placement = "recorded"
        self.show_trails = show_trails
        self.show_suspension = True
        self.show_wind = True
        self.show_labels = True
        self._build(show_frames)

    # -- construction -------------------------------------------------------

    def _keep(self, handle):
        self._handles.append(handle)
        return handle

    def _build(self, show_frames: bool) -> None:
        s = self.server.scene
        if self.root:
            self.root_frame = self._keep(s.add_frame(self.root, show_axes=False))
        self._keep(
            s.add_light_hemisphere(
                f"{self.root}/lights/sky",
                sky_color=(235, 240, 255),
                ground_color=(150, 140, 130),
                intensity=0.6,
            )
        )

        grid = sc.ground_grid(self.results, self.size)
        radius, z_disc = horizon_plane(self.results)
        disc_v, disc_f = _disc(radius, 48)
        self._keep(
            s.add_mesh_simple(
                f"{self.root}/horizon",
                vertices=disc_v.astype(np.float32),
                faces=disc_f.astype(np.uint32),
                color=(214, 222, 205),
                side="double",
                position=(float(grid["center"][0]), float(grid["center"][1]), z_disc),
            )
        )
        self._keep(
            s.add_grid(
                f"{self.root}/ground",
                width=grid["width"],
                height=grid["height"],
                plane="xy",
                cell_size=grid["cell"],
                section_size=grid["section"],
                cell_color=(190, 200, 190),
                section_color=(120, 140, 120),
                plane_color=(222, 232, 214),
                plane_opacity=0.6,
                # viser fades the grid with camera distance (100 m default): fade
                # it beyond a few framing distances, so near the ground the
                # landing area reads and far away the plane does not dominate.
                fade_distance=max(6.0 * self.camera_distance(), 0.75 * grid["width"], 50.0),
                position=grid["center"],
            )
        )

        n_files = len(self.results)
        axes_len = 0.12 * self.size
        for k, r in enumerate(self.results):
            root = f"{self.root}/run{k}"
            self._run_frames.append(self._keep(s.add_frame(root, show_axes=False)))
            canopies = r.canopies
            for body in r.bodies.values():
                frame = self._keep(
                    s.add_frame(
                        f"{root}/bodies/{body.name}",
                        show_axes=show_frames,
                        axes_length=axes_len,
                        axes_radius=axes_len * 0.04,
                        visible=False,
                    )
                )
                self._frames.append(frame)
                self._body_nodes.append((k, body, frame))
                ci = next((j for j, c in enumerate(canopies) if c is body), None)
                color = sc.body_color(body, k, n_files, ci, len(canopies))
                self._add_shape(k, r, body, f"{root}/bodies/{body.name}/shape", color)
            if len(canopies) > 1 or n_files > 1:
                for body in canopies:
                    text = body.name if n_files == 1 else f"{r.label}: {body.name}"
                    lab = self._keep(
                        s.add_label(f"{root}/labels/{body.name}", text, anchor="bottom-center", visible=False)
                    )
                    self._label_nodes.append((k, body, lab))
            if r.two_point or r.riser_lines:
                self._force_nodes[k] = None  # created lazily: needs >= 1 segment
            if canopies:
                self._susp_nodes[k] = None
            if len(canopies) > 1:
                self._contact_nodes[k] = None
            trailed = ([r.payload] if r.payload is not None else []) + canopies
            names = set()
            for body in trailed:
                if body.name not in names:  # the payload may double as a canopy
                    names.add(body.name)
                    self._trail_nodes.append((k, body, None))
            if r.wind is not None:
                self._wind_nodes[k] = None

    def _add_shape(self, k: int, r: sc.Results, body: sc.BodyTrack, name: str, color) -> None:
        s = self.server.scene
        v = body.visual
        shape = v.get("shape", "sphere" if body.role != "canopy" else "canopy")
        if "shape" not in v and body.role == "riser":
            # A riser body without a visual is drawn by its two-point force
            # line; a ball at its CM would sit in the middle of that line.
            return
        rgb = _rgb(color)
        rot = sc.quat_z_to(sc.axis_vector(v.get("axis")))
        if shape == "box":
            s.add_box(name, color=rgb, dimensions=tuple(float(x) for x in v.get("size", (0.5, 0.5, 0.5))))
        elif shape == "cylinder":
            s.add_cylinder(
                name,
                radius=float(v.get("radius", 0.1)),
                height=float(v.get("length", 1.0)),
                color=rgb,
                wxyz=rot,
            )
        elif shape == "canopy":
            gores = int(v.get("gores", 16))
            height = sc.canopy_height(r, body)
            unit_v, faces = sc.canopy_mesh(diameter=1.0, height=height, gores=gores)
            d = sc.canopy_diameter(r, body, 0)
            mesh = s.add_mesh_simple(
                name,
                vertices=unit_v.astype(np.float32),
                faces=faces.astype(np.uint32),
                color=rgb,
                side="double",
                flat_shading=False,
                wxyz=rot,
                scale=(d, d, 1.0),
            )
            seams = sc.skirt_seam_points(unit_v, gores)
            self._canopy_nodes.append((k, body, mesh, seams, rot, rgb))
        elif shape == "mesh" and v.get("file"):
            path = Path(v["file"])
            if not path.is_absolute():
                path = r.path.parent / path
            try:
                import trimesh  # a viser dependency

                tm = trimesh.load(path, force="mesh")
                s.add_mesh_simple(name, vertices=tm.vertices, faces=tm.faces, color=rgb, side="double")
            except Exception:  # a missing/unreadable mesh must not stop playback
                s.add_icosphere(name, radius=0.2, color=rgb)
        else:
            s.add_icosphere(name, radius=float(v.get("radius", 0.2)), color=rgb)

    def remove(self) -> None:
        """Remove every node this scene created (before a reload in place)."""
        # Under a root frame, removing it takes every node with it.
        handles = [self.root_frame] if self.root else list(reversed(self._handles))
        for h in handles:
            with contextlib.suppress(Exception):
                h.remove()
        self._handles.clear()

    # -- options ------------------------------------------------------------

    def set_frames_visible(self, visible: bool) -> None:
        """Show or hide the body axes."""
        for f in self._frames:
            f.show_axes = visible

    def set_placement(self, mode: str) -> None:
        """Place the runs (``recorded``, ``start``, ``event``, ``side``; see
        :func:`scene.placement_offsets`)."""
        self.placement = mode
        self._place(float(self.results[0].time[0]))

    def _place(self, t: float) -> None:
        self.offsets = sc.placement_offsets(self.results, self.placement, t=t)
        for frame, off in zip(self._run_frames, self.offsets):
            frame.position = tuple(float(x) for x in off)

    # -- per-frame update ---------------------------------------------------

    def render(self, t: float) -> None:
        """Move every node to its state at time ``t`` [s] (each file clamped to its record)."""
        s = self.server.scene
        if self.placement == "side":  # slots follow the runs
            self._place(t)
        idx = [sc.sample_index(r.time, t) for r in self.results]
        for k, body, frame in self._body_nodes:
            pos, q, vis = sc.body_pose(body, idx[k])
            if vis:
                frame.position = pos
                frame.wxyz = q
            frame.visible = vis

        susp: dict[int, list[np.ndarray]] = {k: [] for k in self._susp_nodes}
        contact: dict[int, list[np.ndarray]] = {k: [] for k in self._contact_nodes}
        for k, body, mesh, seams, rot, rgb in self._canopy_nodes:
            r, i = self.results[k], idx[k]
            d = sc.canopy_diameter(r, body, i)
            mesh.scale = (d, d, 1.0)
            pos, q, vis = sc.body_pose(body, i)
            touching = vis and sc.canopy_in_contact(r, body, i)
            want = _rgb(sc.CONTACT_COLOR) if touching else rgb
            if tuple(mesh.color) != tuple(want):
                mesh.color = want
            if touching and k in contact:
                contact[k].append(pos)
            conf = sc.confluence_point(r, body, i) if vis else None
            if conf is not None:
                local = sc.canopy_vertices(seams, d) @ sc.rotation_matrices(rot).T
                skirt = local @ sc.rotation_matrices(q).T + pos
                susp[k].append(sc.suspension_segments(skirt, conf))

        for k, body, lab in self._label_nodes:
            r, i = self.results[k], idx[k]
            pos, _q, vis = sc.body_pose(body, i)
            if vis:
                top = (1.0 - sc.CANOPY_CM_FRACTION) * sc.canopy_height(r, body)
                lab.position = pos + np.array([0.0, 0.0, top + 0.05 * self.size])
            lab.visible = vis and self.show_labels

        for k in list(self._susp_nodes):
            segs = np.concatenate(susp[k]) if susp[k] else None
            self._susp_nodes[k] = self._update_lines(
                self._susp_nodes[k],
                f"{self.root}/run{k}/suspension",
                segs,
                None if segs is None else np.broadcast_to(np.asarray(sc.SUSPENSION_COLOR), segs.shape),
                thickness=1.2,
                visible=self.show_suspension,
            )

        for k in list(self._contact_nodes):
            pts = contact[k]
            segs = None
            if len(pts) >= 2:
                # Lines between every pair of canopies in contact.
                segs = np.array([[pts[a], pts[b]] for a in range(len(pts)) for b in range(a + 1, len(pts))])
            self._contact_nodes[k] = self._update_lines(
                self._contact_nodes[k],
                f"{self.root}/run{k}/contact",
                segs,
                None if segs is None else np.broadcast_to(np.asarray(sc.CONTACT_COLOR), segs.shape),
                thickness=5.0,
                visible=True,
            )

        for k in list(self._force_nodes):
            pts, cols = sc.frame_force_lines(self.results[k], idx[k], self.tension_max)
            self._force_nodes[k] = self._update_lines(
                self._force_nodes[k],
                f"{self.root}/run{k}/forces",
                pts if len(pts) else None,
                cols,
                thickness=3.5,
                visible=True,
            )

        for j, (k, body, node) in enumerate(self._trail_nodes):
            segs = sc.polyline_segments(sc.trail_points(body.position, idx[k]))
            color = np.asarray(sc.file_color(k))
            # Canopy trails lighter than the payload trail so the payload
            # path (the one that matters for landing) stands out.
            if body.role == "canopy":
                color = 0.5 * color + 0.5
            node = self._update_lines(
                node,
                f"{self.root}/run{k}/trails/{body.name}",
                segs if len(segs) else None,
                None if not len(segs) else np.broadcast_to(color, segs.shape),
                thickness=2.0,
                visible=self.show_trails,
            )
            self._trail_nodes[j] = (k, body, node)

        for k in list(self._wind_nodes):
            r = self.results[k]
            target = sc.follow_target(r, idx[k], "payload")
            arrow = None
            if target is not None:
                # Beside the payload, upwind-side offset so it does not
                # overlap the riser.
                anchor = target + np.array([0.0, -0.35 * self.size, 0.0])
                arrow = sc.wind_arrow(r, idx[k], anchor)
            node = self._wind_nodes[k]
            if arrow is None:
                if node is not None:
                    node.visible = False
                continue
            pts = np.array([[arrow[0], arrow[1]]])
            if node is None:
                node = self._keep(
                    s.add_arrows(
                        f"{self.root}/run{k}/wind",
                        points=pts,
                        colors=(40, 120, 220),
                        shaft_radius=0.012 * self.size,
                        head_radius=0.03 * self.size,
                        head_length=0.08 * self.size,
                    )
                )
                self._wind_nodes[k] = node
            else:
                node.points = pts
            node.visible = self.show_wind

    def _update_lines(self, node, name, segs, colors, *, thickness, visible):
        """Create or update a line-segments node; hide it when there is nothing to draw."""
        if segs is None or len(segs) == 0:
            if node is not None:
                node.visible = False
            return node
        segs = np.ascontiguousarray(segs, dtype=np.float32)
        cols = np.ascontiguousarray(np.asarray(colors) * 255.0, dtype=np.uint8)
        if node is None:
            return self._keep(
                self.server.scene.add_line_segments(
                    name,
                    points=segs,
                    colors=cols,
                    thickness=thickness,
                    thickness_units="screen",
                    visible=visible,
                )
            )
        node.points = segs
        node.colors = cols
        node.visible = visible
        return node

    # -- camera -------------------------------------------------------------

    def follow_point(self, t: float, mode: str) -> np.ndarray | None:
        """Point the camera follows at ``t`` [s] [m]: the first file's
        :func:`scene.follow_target` as recorded; with the runs placed
        together (:meth:`set_placement`), the mean over the runs of their
        placed targets."""
        if self.placement == "recorded" or len(self.results) == 1:
            r = self.results[0]
            return sc.follow_target(r, sc.sample_index(r.time, t), mode)
        offsets = (
            sc.placement_offsets(self.results, self.placement, t=t)
            if self.placement == "side"
            else self.offsets
        )
        pts = []
        for r, off in zip(self.results, offsets):
            c = sc.follow_target(r, sc.sample_index(r.time, t), mode)
            if c is not None:
                pts.append(c + off)
        return np.mean(pts, axis=0) if pts else None

    def camera_distance(self, mode: str = "system") -> float:
        """Camera distance [m] that keeps the system (payload + canopies) in
        view over the whole record when following ``mode`` (``free`` frames
        like ``system``): the first file's as recorded; with the runs placed
        side by side, the largest over the runs plus their spread; overlaid,
        one that frames every run's system at every sample."""
        mode = "system" if mode == "free" else mode
        key = f"{mode}/{self.placement}"
        if key not in self._distances:
            if self.placement == "recorded" or len(self.results) == 1:
                d = sc.framing_distance(self.results[0], mode)
            elif self.placement == "side":
                d = max(sc.framing_distance(r, mode) for r in self.results)
                step = 2.5 * sc.system_size(self.results)  # placement_offsets' default spacing
                slots = np.array([[k * step, 0.0, 0.0] for k in range(len(self.results))])
                d += sc.fit_distance(slots, slots.mean(axis=0))
            else:
                d = _overlay_distance(self.results, self.offsets)
            self._distances[key] = d
        return self._distances[key]

    def initial_camera(self, t: float, mode: str = "system") -> tuple[np.ndarray, np.ndarray]:
        """A camera ``(position, look_at)`` [m] that frames the system at
        time ``t``: looking at :meth:`follow_point` from the side (-y),
        slightly ahead and above, at :meth:`camera_distance`."""
        mode = "system" if mode == "free" else mode
        d = self.camera_distance(mode)
        c = self.follow_point(t, mode)
        if c is None:  # nothing present at t: frame the start instead
            c = self.follow_point(float(self.results[0].time[0]), mode)
        if c is None:
            return sc.VIEW_DIRECTION * d, np.zeros(3)
        return c + sc.VIEW_DIRECTION * d, c

    def clip_planes(self) -> tuple[float, float]:
        """Camera ``(near, far)`` [m]: near scaled to the framing distance
        (depth precision), far enough to zoom out over the whole record and
        to see the horizon disc from the highest altitude."""
        pts = [
            b.position[np.all(np.isfinite(b.position), axis=1)]
            for r in self.results
            for b in r.bodies.values()
        ]
        pts = [p for p in pts if p.size]
        diag = float(np.linalg.norm(np.ptp(np.vstack(pts), axis=0))) if pts else 0.0
        d = self.camera_distance()
        near = max(0.01, d / 2000.0)
        far = max(1000.0, 20.0 * d, 3.0 * diag + d, 0.5 * horizon_plane(self.results)[0])
        return near, far


def _overlay_distance(
    results: Sequence[sc.Results], offsets: Sequence[np.ndarray], samples: int = 200
) -> float:
    """Camera distance [m] that keeps every placed run's system in view
    when the camera looks at the mean of their centres (runs overlaid)."""
    t0, t1 = sc.time_range(results)
    d = 3.0
    for t in np.linspace(t0, t1, samples):
        pts, cs = [], []
        for r, off in zip(results, offsets):
            box = sc.system_box(r, sc.sample_index(r.time, t))
            if box is not None:
                lo, hi = box[0] + off, box[1] + off
                pts.append(
                    np.array(
                        [[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])]
                    )
                )
                cs.append(0.5 * (lo + hi))
        if pts:
            d = max(d, sc.fit_distance(np.vstack(pts), np.mean(cs, axis=0)))
    return d


def _disc(radius: float, n: int) -> tuple[np.ndarray, np.ndarray]:
    """Triangle fan of a flat disc in the plane z = 0 (vertices [m], faces)."""
    phi = np.arange(n) * (2.0 * np.pi / n)
    v = np.vstack(
        [[0.0, 0.0, 0.0], np.column_stack([radius * np.cos(phi), radius * np.sin(phi), np.zeros(n)])]
    )
    f = np.array([(0, 1 + j, 1 + (j + 1) % n) for j in range(n)])
    return v, f


@dataclasses.dataclass
class ViewerHandle:
    """What :func:`run_viewer` returns.

    Attributes:
        url: URL the viewer is served on (``file://`` URI of the HTML when
            exporting).
        port: TCP port really bound (viser takes port+1 when busy); None
            when exporting.
        server: the viser server (None when exporting).
        app: the :class:`ViewerApp` (None when exporting).
        export_path: written HTML file, if any.
        watcher: the model watcher of ``--watch`` (None otherwise).
    """

    url: str
    port: int | None
    server: viser.ViserServer | None = None
    app: ViewerApp | None = None
    export_path: Path | None = None
    watcher: object | None = None

    def stop(self) -> None:
        """Stop watching, playback and the server (no-op after export)."""
        if self.watcher is not None:
            self.watcher.stop()
            self.watcher = None
        if self.app is not None:
            self.app.close()
        if self.server is not None:
            with _quiet():
                self.server.stop()
            self.server = None


@dataclasses.dataclass
class _Plot:
    handle: object
    series: list
    kind: str


class ViewerApp:
    """GUI, readouts, playback clock and camera control on top of a :class:`PlaybackScene`.

    Args:
        server: viser server.
        results_list: loaded files (the first one drives the cameras unless
            the runs are placed together).
    """

    def __init__(self, server: viser.ViserServer, results_list: Sequence[sc.Results]) -> None:
        self.server = server
        self.playing = False
        self.speed = 1.0
        self.loop = True
        self.camera_mode = "system"
        self._lock = threading.RLock()
        self._stop = threading.Event()
        self._last_plot = 0.0
        self._content: list[object] = []
        self._plots: dict[str, _Plot] = {}
        self._reduced: dict[tuple, tuple] = {}
        self.window: tuple[float, float] | None = None
        self._setting_window = False
        self._ready = False
        self._generation = 0
        configure_world(server)
        self.errors_md = server.gui.add_markdown("", order=ORDER["errors"], visible=False)
        self._build_controls()
        self._load(list(results_list), first=True)
        server.on_client_connect(self._on_connect)
        self._thread = threading.Thread(target=self._clock, name="kanemb-viewer-clock", daemon=True)
        self._thread.start()

    # -- loading ------------------------------------------------------------

    def _load(self, results: list[sc.Results], first: bool) -> None:
        self._ready = False
        if first and len(results) > 1:
            # Several runs: side by side, so that each one is in view.
            self.placement_dd.value = "Side by side"
        self.results = results
        self.t0, self.t1 = sc.time_range(results)
        self.events = sc.collect_events(results)
        # Every load gets fresh node names: a node removed on reload must
        # never take a new node of the same name with it (viser applies
        # removals asynchronously).
        self._generation += 1
        self.scene = PlaybackScene(self.server, results, root=f"/load{self._generation}")
        self.scene.show_trails = bool(self.trails_cb.value)
        self.scene.show_suspension = bool(self.susp_cb.value)
        self.scene.show_wind = bool(self.wind_cb.value)
        self.scene.show_labels = bool(self.labels_cb.value)
        self.scene.set_frames_visible(bool(self.frames_cb.value))
        self.scene.set_placement(sc.PLACEMENTS[self.placement_dd.value])
        self._configure_timeline(first)
        self._build_content()
        if first:
            t = self.t0
            pos, look = self.scene.initial_camera(t, self.camera_mode)
            ic = self.server.initial_camera
            ic.position, ic.look_at, ic.up = pos, look, (0.0, 0.0, 1.0)
        ic = self.server.initial_camera
        ic.near, ic.far = self.scene.clip_planes()
        self._ready = True
        self._render(float(self.slider.value), force_plots=True)

    def reload(self, results_list: Sequence[sc.Results]) -> None:
        """Show new results in place: scene, plots, readouts, peaks and events
        are rebuilt; the time cursor (clamped to the new record), the camera
        and every display option are kept."""
        with self._lock:
            self.scene.remove()
            for h in self._content:
                with contextlib.suppress(Exception):
                    h.remove()
            self._content.clear()
            self._plots.clear()
            self._reduced.clear()
            self._load(list(results_list), first=False)
            self.show_errors([])

    def show_errors(self, messages: Sequence[str], title: str = "Model errors") -> None:
        """Show messages (e.g. ``file:line:col key: message``) at the top of
        the panel, or hide the block when there are none."""
        if not messages:
            self.errors_md.visible = False
            self.errors_md.content = ""
            return
        body = "\n".join(f"- `{m}`" for m in messages)
        self.errors_md.content = f"**{title}** (the last good run stays on screen)\n\n{body}"
        self.errors_md.visible = True

    # -- GUI ----------------------------------------------------------------

    def _build_controls(self) -> None:
        """Controls that survive a reload: playback, camera, display."""
        gui = self.server.gui
        gui.configure_theme(control_width="large")
        # Docked, the panel takes its own strip instead of floating over the
        # right of the 3D view, where the framed system would sit under it.
        gui.main_panel.dock_right()

        with gui.add_folder("Playback", order=ORDER["playback"]):
            self.time_md = gui.add_markdown(self._time_text(0.0))
            self.slider = gui.add_slider("Time [s]", min=0.0, max=1.0, step=1e-3, initial_value=0.0)
            self.play_button = gui.add_button("Play", icon=viser.Icon.PLAYER_PLAY, hint="Space")
            steps = gui.add_button_group("Frame", ("< back", "forward >"), hint="Left / right arrow keys")
            self.speed_dd = gui.add_dropdown("Speed", tuple(SPEEDS), initial_value="1x")
            self.loop_cb = gui.add_checkbox("Loop", True)
            window = gui.add_button_group("Plots", ("Zoom to opening", "Whole record"))
            self.window_slider = gui.add_multi_slider(
                "Plot window [s]", min=0.0, max=1.0, step=1e-3, initial_value=(0.0, 1.0)
            )

        with gui.add_folder("Camera", order=ORDER["camera"]):
            self.camera_dd = gui.add_dropdown("Camera", tuple(CAMERA_MODES), initial_value="Follow system")
            self.placement_dd = gui.add_dropdown(
                "Runs", tuple(sc.PLACEMENTS), initial_value="As recorded", visible=False
            )
            reset = gui.add_button("Reset view", icon=viser.Icon.FOCUS_CENTERED)

        with gui.add_folder("Display", expand_by_default=False, order=ORDER["display"]):
            self.frames_cb = gui.add_checkbox("Body frames", False)
            self.trails_cb = gui.add_checkbox("Trails", True)
            self.susp_cb = gui.add_checkbox("Suspension lines", True)
            self.wind_cb = gui.add_checkbox("Wind arrow", True)
            self.labels_cb = gui.add_checkbox("Canopy labels", True)

        # Keyboard: the command palette's hotkeys reach every client.
        space = gui.add_command("Play / pause", hotkey="space")
        left = gui.add_command("Frame back", hotkey="arrowleft")
        right = gui.add_command("Frame forward", hotkey="arrowright")
        space.on_trigger(lambda _e: self.set_playing(not self.playing))
        left.on_trigger(lambda _e: self.step(-1))
        right.on_trigger(lambda _e: self.step(+1))

        @self.slider.on_update
        def _(_evt) -> None:
            if self._ready:  # not while a (re)load reconfigures the slider
                self._render(float(self.slider.value))

        @self.play_button.on_click
        def _(_evt) -> None:
            self.set_playing(not self.playing)

        @steps.on_click
        def _(_evt) -> None:
            self.step(-1 if steps.value == "< back" else +1)

        @self.window_slider.on_update
        def _(_evt) -> None:
            if self._setting_window:
                return
            lo, hi = (float(v) for v in self.window_slider.value)
            self.set_window(None if (lo <= self.t0 and hi >= self.t1) else (lo, hi))

        @window.on_click
        def _(_evt) -> None:
            if window.value == "Zoom to opening":
                self.zoom_to_opening()
            else:
                self.set_window(None)

        @self.speed_dd.on_update
        def _(_evt) -> None:
            self.speed = SPEEDS[self.speed_dd.value]

        @self.loop_cb.on_update
        def _(_evt) -> None:
            self.loop = bool(self.loop_cb.value)

        @self.camera_dd.on_update
        def _(_evt) -> None:
            self.camera_mode = CAMERA_MODES[self.camera_dd.value]
            # A new follow target comes with its own framing distance.
            if self.camera_mode != "free":
                self.reset_view()

        @self.placement_dd.on_update
        def _(_evt) -> None:
            if not self._ready:
                return
            with self._lock:
                self.scene.set_placement(sc.PLACEMENTS[self.placement_dd.value])
            self.reset_view()
            self._render(float(self.slider.value))

        @reset.on_click
        def _(_evt) -> None:
            self.reset_view()

        @self.frames_cb.on_update
        def _(_evt) -> None:
            self.scene.set_frames_visible(bool(self.frames_cb.value))

        def _display(_evt) -> None:
            self.scene.show_trails = bool(self.trails_cb.value)
            self.scene.show_suspension = bool(self.susp_cb.value)
            self.scene.show_wind = bool(self.wind_cb.value)
            self.scene.show_labels = bool(self.labels_cb.value)
            self._render(float(self.slider.value))

        for cb in (self.trails_cb, self.susp_cb, self.wind_cb, self.labels_cb):
            cb.on_update(_display)

    def _configure_timeline(self, first: bool) -> None:
        span = max(self.t1 - self.t0, 1e-6)
        self.step_size = float(10.0 ** np.floor(np.log10(span / 1000.0)))
        t_now = self.t0 if first else float(np.clip(float(self.slider.value), self.t0, self.t1))
        sl = self.slider
        sl.step = self.step_size
        sl.precision = max(0, int(-np.floor(np.log10(self.step_size))))
        # Round end labels: the record's ends are arbitrary decimals.
        sl._marks = (
            viser._messages.GuiSliderMark(value=self.t0, label=f"{self.t0:.1f} s"),
            viser._messages.GuiSliderMark(value=self.t1, label=f"{self.t1:.1f} s"),
        )
        if float(sl.value) > self.t1:
            sl.value = self.t1
        sl.min, sl.max = self.t0, self.t1
        sl.value = t_now
        n_canopies = max(len(r.canopies) for r in self.results)
        modes = tuple(m for m in CAMERA_MODES if CAMERA_MODES[m] != "cluster" or n_canopies > 1)
        if self.camera_dd.value not in modes:
            self.camera_dd.value = "Follow system"
        self.camera_dd.options = modes
        self.placement_dd.visible = len(self.results) > 1
        if self.window is not None:
            lo, hi = max(self.window[0], self.t0), min(self.window[1], self.t1)
            self.window = (lo, hi) if hi > lo else None
        ws = self.window_slider
        self._setting_window = True
        try:
            ws.step = self.step_size
            ws.precision = sl.precision
            ws._marks = sl._marks
            ws.value = (self.t0, self.t1)
            ws.min, ws.max = self.t0, self.t1
            ws.value = self.window or (self.t0, self.t1)
        finally:
            self._setting_window = False

    def _build_content(self) -> None:
        """Blocks rebuilt on reload: header, colour bar, readouts, peaks, events, plots."""
        gui = self.server.gui
        keep = self._content.append
        files = "\n".join(
            f"- <span style='color:{_css(sc.file_color(k))}'>&#9632;</span> `{r.label}` "
            f"({r.status}, {r.time[-1] - r.time[0]:.2f} s)"
            for k, r in enumerate(self.results)
        )
        keep(gui.add_markdown(f"**kanemb playback**\n\n{files}", order=ORDER["header"]))
        if any(r.two_point or r.riser_lines for r in self.results):
            keep(
                gui.add_html(
                    colourbar_html(self.scene.tension_max, len(self.results)), order=ORDER["colourbar"]
                )
            )
        self.readouts = gui.add_html(readouts_html(self.results, self.t0), order=ORDER["readouts"])
        keep(self.readouts)

        peak_list = [(k, pk) for k, r in enumerate(self.results) for pk in an.peaks(r)]
        if peak_list:
            folder = gui.add_folder("Peaks", order=ORDER["peaks"])
            keep(folder)
            with folder:
                for k, pk in peak_list:
                    who = f"[{self.results[k].label}] " if len(self.results) > 1 else ""
                    b = gui.add_button(who + pk.text(), hint=pk.note or None, disabled=pk.time is None)
                    if pk.time is not None:
                        b.on_click(lambda _e, t=pk.time: self.jump_to(t))

        if self.events:
            folder = gui.add_folder("Events", order=ORDER["events"])
            keep(folder)
            with folder:
                labels = [e.label for e in self.events]
                self.event_dd = gui.add_dropdown("Jump to", tuple(labels), initial_value=labels[0])
                go = gui.add_button("Go to event", icon=viser.Icon.PLAYER_TRACK_NEXT)
                # One button per event is quicker than the dropdown for the
                # usual handful of events; beyond a dozen it clutters.
                if len(self.events) <= 12:
                    for e in self.events:
                        b = gui.add_button(
                            f"{e.name} @ {e.time:.2f} s" + (f" [{e.file_label}]" if e.file_label else "")
                        )
                        b.on_click(lambda _evt, e=e: self.jump_to(e.time))

                @go.on_click
                def _(_evt) -> None:
                    e = self.events[labels.index(self.event_dd.value)]
                    self.jump_to(e.time)

        kinds = plot_kinds(self.results)
        channels = sorted({c for r in self.results for c in r.channels})
        folder = gui.add_folder("Plots", order=ORDER["plots"])
        keep(folder)
        self._plots_folder = folder
        with folder:
            toggles = {}
            for kind in PLOT_KINDS:
                if kind in kinds:
                    toggles[kind] = gui.add_checkbox(PLOT_KINDS[kind], kind in DEFAULT_PLOTS)
            self.channel_dd = None
            if channels:
                default = next((c for c in channels if c.endswith("/tension")), channels[0])
                self.channel_dd = gui.add_dropdown("Channel", tuple(channels), initial_value=default)
                toggles["channel"] = gui.add_checkbox("Plot channel", False)
                kinds["channel"] = self._channel_series(default)
            for kind in PLOT_KINDS:
                if kind not in kinds:
                    continue
                title = PLOT_KINDS[kind] if kind != "channel" else self._channel_title()
                self._plots[kind] = _Plot(
                    self._add_plot(title, kinds[kind], toggles[kind].value), kinds[kind], kind
                )
                toggles[kind].on_update(
                    lambda _e, kind=kind, cb=toggles[kind]: self._toggle_plot(kind, cb.value)
                )
            if self.channel_dd is not None:
                self.channel_dd.on_update(lambda _e: self._change_channel())

    def _channel_title(self) -> str:
        spec = self.channel_dd.value
        units = next((r.channels[spec][1] for r in self.results if spec in r.channels), "-")
        return f"{spec} [{units}]"

    def _channel_series(self, spec: str) -> list[sc.PlotSeries]:
        multi = len(self.results) > 1
        out = []
        for k, r in enumerate(self.results):
            if spec in r.channels:
                v, u = r.channels[spec]
                out.append(sc.PlotSeries(f"{r.label}: {spec}" if multi else spec, r.time, v, u, k))
        return out

    def _change_channel(self) -> None:
        with self._lock:
            old = self._plots.get("channel")
            visible = bool(old.handle.visible) if old else False
            if old is not None:
                old.handle.remove()
            self._reduced.clear()  # keyed by the series lists' identity
            series = self._channel_series(self.channel_dd.value)
            if not series:
                return
            with self._plots_folder:
                handle = self._add_plot(self._channel_title(), series, visible)
            self._plots["channel"] = _Plot(handle, series, "channel")
            self._update_plots(float(self.slider.value))

    def _add_plot(self, title: str, series: list[sc.PlotSeries], visible: bool):
        data = self._plot_data(series, self.t0)
        uplot_series = [{"label": "t [s]"}]
        for s in series:
            color = sc.file_color(s.file_index)
            same = [q for q in series if q.file_index == s.file_index]
            if len(same) > 1:
                # Several curves of one file: vary the shade per curve.
                color = sc.CANOPY_PALETTE[same.index(s) % len(sc.CANOPY_PALETTE)]
            uplot_series.append({"label": s.label, "stroke": _css(color), "width": 1.5, "scale": "y"})
        uplot_series.append(
            {
                "label": "events",
                "stroke": EVENT_LINE_COLOR,
                "width": 1.0,
                "dash": [4, 4],
                "scale": "markers",
                "points": {"show": False},
            }
        )
        uplot_series.append(
            {
                "label": "now",
                "stroke": "rgb(220,30,30)",
                "width": 1.5,
                "scale": "markers",
                "points": {"show": False},
            }
        )
        lo, hi = self.window or (self.t0, self.t1)
        handle = self.server.gui.add_uplot(
            data=data,
            series=tuple(uplot_series),
            title=title,
            scales={
                "x": {"time": False, "auto": False, "range": (lo, hi)},
                "y": {"auto": True},
                "markers": {"auto": False, "range": (0.0, 1.0)},
            },
            # A wider y axis than uPlot's default: tensions of tens of kN.
            axes=({"label": "t [s]"}, {"scale": "y", "size": 64}),
            # The legend shows the values under the mouse (hover).
            legend={"show": True, "live": True},
            aspect=1.7,
            visible=visible,
        )
        return handle

    def _plot_data(self, series: list[sc.PlotSeries], t: float) -> tuple[np.ndarray, ...]:
        # The reduced curves with their event lines depend on the window
        # only; the cursor is inserted on every update.
        key = (id(series), self.window)
        base = self._reduced.get(key)
        if base is None:
            x, ys = an.reduce_series(series, an.PLOT_COLUMNS, self.window)
            x, ys, evm = an.with_markers(x, ys, [e.time for e in self.events])
            base = self._reduced[key] = (x, ys + [evm])
        x, cols, cur = an.with_markers(base[0], base[1], [t])
        return (x, *cols, cur)

    def _toggle_plot(self, kind: str, visible: bool) -> None:
        handle = self._plots[kind].handle
        handle.visible = visible
        if visible:
            self._update_plots(float(self.slider.value))

    def _update_plots(self, t: float) -> None:
        for p in self._plots.values():
            if not p.handle.visible:
                continue
            p.handle.data = self._plot_data(p.series, t)
        self._last_plot = time.monotonic()

    def set_window(self, window: tuple[float, float] | None) -> None:
        """Show ``window = (t_lo, t_hi)`` [s] on every plot, re-read at full
        resolution there (None: the whole record)."""
        with self._lock:
            if window is not None:
                lo, hi = max(float(window[0]), self.t0), min(float(window[1]), self.t1)
                window = (lo, hi) if hi > lo else None
            self.window = window
            lo, hi = window or (self.t0, self.t1)
            self._setting_window = True
            try:
                self.window_slider.value = (lo, hi)
            finally:
                self._setting_window = False
            for p in self._plots.values():
                sc_ = dict(p.handle.scales or {})
                sc_["x"] = {"time": False, "auto": False, "range": (lo, hi)}
                p.handle.scales = sc_
            self._update_plots(float(self.slider.value))

    def opening_window(self) -> tuple[float, float] | None:
        """Window [s] of the first opening: from :data:`OPENING_MARGIN` before
        the first ``line_stretch`` to after the first ``full_open`` (or the
        peak tension), None when the files have no line stretch."""
        ls = [e.time for e in self.events if e.name == "line_stretch"]
        if not ls:
            return None
        t_ls = min(ls)
        after = [e.time for e in self.events if e.name == "full_open" and e.time >= t_ls]
        pk = [p.time for r in self.results for p in an.peaks(r) if p.key.startswith("tension:") and p.time]
        t_end = min(after) if after else (max(pk) if pk else t_ls + 2.0)
        if pk:
            t_end = max(t_end, min(max(pk), t_ls + 10.0))
        return t_ls - OPENING_MARGIN[0], t_end + OPENING_MARGIN[1]

    def zoom_to_opening(self) -> None:
        """Plots to :meth:`opening_window` and the cursor to line stretch."""
        w = self.opening_window()
        if w is None:
            return
        self.set_window(w)
        self.jump_to(w[0] + OPENING_MARGIN[0])

    @staticmethod
    def _time_text(t: float) -> str:
        return f"**t = {t:.3f} s**"

    # -- actions ------------------------------------------------------------

    def set_playing(self, playing: bool) -> None:
        """Start or pause playback (the button label follows)."""
        self.playing = playing
        self.play_button.label = "Pause" if playing else "Play"
        self.play_button.icon = viser.Icon.PLAYER_PAUSE if playing else viser.Icon.PLAYER_PLAY

    def jump_to(self, t: float) -> None:
        """Pause and show time ``t`` [s] (clamped to the timeline)."""
        self.set_playing(False)
        self.set_time(t)

    def step(self, n: int) -> None:
        """Pause and move ``n`` recorded samples of the first file (a frame)."""
        r = self.results[0]
        i = sc.sample_index(r.time, float(self.slider.value))
        j = int(np.clip(i + n, 0, len(r.time) - 1))
        self.jump_to(float(r.time[j]))

    def set_time(self, t: float) -> None:
        """Show time ``t`` [s]; goes through the slider so every client's slider follows."""
        t = float(np.clip(t, self.t0, self.t1))
        # Assigning .value runs the slider's on_update (-> _render) synchronously.
        self.slider.value = t

    def _render(self, t: float, force_plots: bool = False) -> None:
        with self._lock, self.server.atomic():
            self.scene.render(t)
            self.time_md.content = self._time_text(t)
            if force_plots or not self.playing or time.monotonic() - self._last_plot > PLOT_PERIOD:
                self.readouts.content = readouts_html(self.results, t)
                self._update_plots(t)
            self._follow(t)

    def _follow(self, t: float) -> None:
        if self.camera_mode == "free":
            return
        target = self.scene.follow_point(t, self.camera_mode)
        if target is None:
            return
        for client in self.server.get_clients().values():
            cam = client.camera
            try:
                offset = cam.position - cam.look_at
            except AssertionError:  # camera state not reported by the browser yet
                continue
            # Position first: its setter drags look_at along, then look_at
            # pins the target; the user's orbit offset is kept.
            cam.position = target + offset
            cam.look_at = target

    def reset_view(self) -> None:
        """Frame the system at the current time on every client (the follow
        mode then keeps this offset)."""
        for client in self.server.get_clients().values():
            self._frame_client(client)

    def _frame_client(self, client: viser.ClientHandle) -> None:
        pos, look = self.scene.initial_camera(float(self.slider.value), self.camera_mode)
        client.camera.position = pos
        client.camera.look_at = look

    def _on_connect(self, client: viser.ClientHandle) -> None:
        self._frame_client(client)

    def _clock(self) -> None:
        """Playback thread: advances the slider while playing."""
        last = time.monotonic()
        while not self._stop.wait(FRAME_PERIOD):
            now = time.monotonic()
            dt_wall, last = now - last, now
            if not self.playing:
                continue
            t = float(self.slider.value) + dt_wall * self.speed
            if t > self.t1:
                if self.loop:
                    t = self.t0
                else:
                    t = self.t1
                    self.set_playing(False)
            try:
                self.set_time(t)
            except Exception:  # server stopping under us: just end the thread
                if self._stop.is_set():
                    return
                raise

    def close(self) -> None:
        """Stop the playback thread."""
        self._stop.set()
        self._thread.join(timeout=2.0)


def plot_kinds(results_list: Sequence[sc.Results]) -> dict[str, list[sc.PlotSeries]]:
    """Curves of every file grouped by plot kind (see :data:`PLOT_KINDS`)."""
    kinds: dict[str, list[sc.PlotSeries]] = {}
    multi = len(results_list) > 1
    for k, r in enumerate(results_list):
        for kind, series in sc.plot_series(r, k, multi).items():
            kinds.setdefault(kind, []).extend(series)
    return kinds


def _display_host(host: str) -> str:
    return "localhost" if host in ("0.0.0.0", "", "::") else host


def serve(results: Sequence[sc.Results], host: str = "127.0.0.1", port: int = 8080) -> ViewerHandle:
    """Start a viser server with a :class:`ViewerApp` on loaded results (non-blocking)."""
    with _quiet():
        server = viser.ViserServer(host=host, port=port, label="kanemb", verbose=False)
    app = ViewerApp(server, results)
    real_port = server.get_port()
    url = f"http://{_display_host(host)}:{real_port}"
    return ViewerHandle(url=url, port=real_port, server=server, app=app)


def _announce(handle: ViewerHandle, port: int, what: str) -> None:
    note = "" if handle.port == port else f" (port {port} was busy)"
    print(f"kanemb view: serving {what} at {handle.url}{note}", flush=True)


def _block(handle: ViewerHandle) -> None:
    try:
        while True:
            time.sleep(1.0)
    except KeyboardInterrupt:
        print("kanemb view: stopped", flush=True)
    finally:
        handle.stop()


def run_viewer(
    paths: list[str],
    host: str = "127.0.0.1",
    port: int = 8080,
    open_browser: bool = True,
    export: str | None = None,
    block: bool = True,
) -> ViewerHandle:
    """View one or more results files in the browser.

    Args:
        paths: results files (HDF5); several are overlaid, each in its own colour.
        host: interface to bind; 127.0.0.1 keeps the viewer local, 0.0.0.0
            shares it on the network.
        port: preferred TCP port; viser takes the next free one if busy, the
            URL printed is the one really bound.
        open_browser: open the URL in the default browser.
        export: if a path, write a standalone HTML playback there and return
            without serving.
        block: serve until Ctrl-C; with False return at once (tests, notebooks).

    Returns:
        A :class:`ViewerHandle` with ``.url``, ``.port`` and ``.stop()``.
    """
    if not paths:
        raise ValueError("no results file given")
    results = [sc.load_results(p) for p in paths]
    if export is not None:
        from kanemb.viewer.export import export_html

        out = export_html(results, export)
        print(f"kanemb view: wrote {out}")
        return ViewerHandle(url=out.resolve().as_uri(), port=None, export_path=out)

    handle = serve(results, host, port)
    _announce(handle, port, f"{len(results)} file(s)")
    if open_browser:
        # In a thread: webbrowser can block for seconds on some desktops.
        threading.Thread(target=webbrowser.open, args=(handle.url,), daemon=True).start()
    if block:
        _block(handle)
    return handle


def add_view_arguments(parser: argparse.ArgumentParser) -> argparse.ArgumentParser:
    """Add the ``kanemb view`` arguments to ``parser`` (returns it)."""
    parser.add_argument(
        "paths",
        nargs="+",
        metavar="OUT.h5|MODEL.yaml",
        help="results file(s) to play back, or one model file with --watch",
    )
    parser.add_argument(
        "--host", default="127.0.0.1", help="interface to bind (default 127.0.0.1; 0.0.0.0 to share)"
    )
    parser.add_argument(
        "--port", type=int, default=8080, help="preferred port (default 8080; next free one if busy)"
    )
    parser.add_argument("--no-browser", action="store_true", help="do not open a browser")
    parser.add_argument(
        "--export", metavar="playback.html", default=None, help="write a standalone HTML playback and exit"
    )
    parser.add_argument(
        "--watch",
        action="store_true",
        help="MODEL.yaml: run it, play it, and re-check, re-run and reload on every save",
    )
    parser.add_argument(
        "--set", action="append", default=[], metavar="KEY=VALUE", help="with --watch: override a model value"
    )
    parser.add_argument("--t-end", type=float, default=None, help="with --watch: end time [s]")
    return parser


def main_view(args: argparse.Namespace) -> int:
    """Run ``kanemb view`` from parsed arguments; returns the exit code."""
    if getattr(args, "watch", False):
        from kanemb.viewer.watch import main_watch

        return main_watch(args)
    if getattr(args, "set", None) or getattr(args, "t_end", None) is not None:
        print("kanemb view: --set and --t-end go with --watch MODEL.yaml")
        return 2
    models = [p for p in args.paths if p.endswith((".yaml", ".yml"))]
    if models:
        print(f"kanemb view: {models[0]} is a model file; play it with `kanemb view {models[0]} --watch`")
        return 2
    missing = [p for p in args.paths if not Path(p).is_file()]
    if missing:
        print(f"kanemb view: no such file: {', '.join(missing)}")
        return 2
    run_viewer(
        list(args.paths),
        host=args.host,
        port=args.port,
        open_browser=not args.no_browser,
        export=args.export,
        block=True,
    )
    return 0
