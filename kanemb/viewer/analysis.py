"""Numbers a drop-test engineer reads off a run: plot reduction, readouts, peaks, export times.

Pure functions of :class:`kanemb.viewer.scene.Results` (no viser), shared by
the live viewer and the HTML export and unit tested against closed forms.

* :func:`minmax_indices` / :func:`reduce_series`: curves reduced for drawing
  so that every extremum of the data is a drawn point (per-column min and
  max), never a resampled value between samples;
* :func:`readouts`: the values at the cursor time (altitude, speed, dynamic
  pressure, tensions, drag area and inflation, angle of attack, flyout
  angle, contact force and nearest gap);
* :func:`peaks`: peak tension and its time, opening-load factor, peak
  deceleration, touchdown speed;
* :func:`export_times`: frame times for the HTML export, dense around
  events and tension peaks.

Units are SI throughout except where a name says otherwise (``deg``, ``g``).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence

import numpy as np

from kanemb.viewer import scene as sc

#: Standard gravity [m/s^2] (the unit "g" of decelerations and load factors).
G0 = 9.80665
#: Default number of columns a curve is reduced to (two points each: the
#: column's minimum and maximum), about the pixel width of a docked plot.
PLOT_COLUMNS = 400


# --------------------------------------------------------------------------
# Extremum-preserving reduction
# --------------------------------------------------------------------------


def minmax_indices(time: np.ndarray, values: np.ndarray, lo: float, hi: float, columns: int) -> np.ndarray:
    """Sample indices that draw ``values`` over ``[lo, hi]`` without losing an extremum.

    The window is split into ``columns`` equal time columns; each column
    keeps the samples of its minimum and its maximum (in time order), and of
    its first NaN (so gaps stay gaps).  With no more than ``2 * columns``
    samples in the window every sample is kept (full resolution).  One
    sample on each side of the window is kept too, so the curve runs to the
    window's edges.

    Args:
        time: (N,) increasing sample times [s].
        values: (N,) samples.
        lo, hi: window [s].
        columns: number of columns (>= 1).

    Returns:
        Increasing indices into ``time``.

    >>> import numpy as np
    >>> t = np.linspace(0.0, 1.0, 1001)
    >>> y = np.where(t == 0.5, 7.0, 0.0)
    >>> idx = minmax_indices(t, y, 0.0, 1.0, 10)
    >>> float(y[idx].max()), len(idx) < 50
    (7.0, True)
    """
    n = len(time)
    if n == 0:
        return np.zeros(0, dtype=int)
    i0 = int(np.searchsorted(time, lo, side="left"))
    i1 = int(np.searchsorted(time, hi, side="right"))
    a, b = max(i0 - 1, 0), min(i1 + 1, n)
    if i1 - i0 <= 2 * columns:
        return np.arange(a, b)
    edges = np.searchsorted(time, np.linspace(lo, hi, columns + 1), side="left")
    edges[-1] = i1
    keep = [a, b - 1]
    v = np.asarray(values, dtype=float)
    for k in range(columns):
        s, e = int(edges[k]), int(edges[k + 1])
        if e <= s:
            continue
        seg = v[s:e]
        fin = np.isfinite(seg)
        if not fin.all():
            keep.append(s + int(np.argmin(fin)))
        if fin.any():
            keep.append(s + int(np.nanargmin(seg)))
            keep.append(s + int(np.nanargmax(seg)))
        else:
            keep.append(s)
    return np.unique(np.asarray(keep, dtype=int))


def reduce_series(
    series: Sequence[sc.PlotSeries],
    columns: int = PLOT_COLUMNS,
    window: tuple[float, float] | None = None,
) -> tuple[np.ndarray, list[np.ndarray]]:
    """Put curves on one shared x array for uPlot, keeping each curve's extrema.

    Each curve contributes the times of its :func:`minmax_indices` over the
    window; the shared x is the union of those times, and each curve is
    evaluated there by linear interpolation between its own samples (exact
    at its own sample times, NaN outside its record and next to its NaN
    samples).  So every drawn maximum is a recorded sample, and a zoomed
    window is drawn at full resolution once it holds fewer than
    ``2 * columns`` samples.

    Args:
        series: curves (may have different time bases).
        columns: columns per curve.
        window: ``(t_lo, t_hi)`` [s]; default the span of all curves.

    Returns:
        ``(x [s], [y per series])``, all the same length.
    """
    t0 = min(float(s.time[0]) for s in series)
    t1 = max(float(s.time[-1]) for s in series)
    lo, hi = (t0, t1) if window is None else (float(window[0]), float(window[1]))
    xs = [s.time[minmax_indices(s.time, s.values, lo, hi, columns)] for s in series]
    x = np.unique(np.concatenate(xs))
    if len(x) < 2:
        x = np.array([lo, max(hi, lo + 1e-6)])
    ys = []
    for s in series:
        y = np.interp(x, s.time, s.values)
        k = np.clip(np.searchsorted(s.time, x, side="right") - 1, 0, len(s.time) - 1)
        exact = np.abs(s.time[k] - x) <= 1e-12 * max(1.0, abs(float(x[-1])))
        kn = np.where(exact, k, np.clip(k + 1, 0, len(s.time) - 1))
        bad = ~np.isfinite(s.values[k]) | ~np.isfinite(s.values[kn])
        bad |= (x < s.time[0] - 1e-12) | (x > s.time[-1] + 1e-12)
        ys.append(np.where(bad, np.nan, y))
    return x, ys


#: Value of a marker series away from its markers, on its private 0..1
#: scale: far below the plot, so the clipped line is invisible there.
MARKER_OFF = -1.0e3


def with_markers(
    x: np.ndarray, ys: Sequence[np.ndarray], times: Sequence[float]
) -> tuple[np.ndarray, list[np.ndarray], np.ndarray]:
    """Add vertical marker lines at ``times`` to aligned plot data.

    Three samples at each marker time are inserted in every curve (the
    curve's interpolated value, so curves are unchanged), and a marker
    series for a fixed 0..1 scale jumps from :data:`MARKER_OFF` up to 1.05
    and back there, drawing a full-height line.  Used for the time cursor
    and for the event lines.

    Returns:
        ``(x', [y'...], marker)``.
    """
    x = np.asarray(x, dtype=float)
    cols = [np.asarray(y, dtype=float) for y in ys]
    mark = np.full(len(x), MARKER_OFF)
    for t in sorted(float(np.clip(t, x[0], x[-1])) for t in times):
        k = int(np.searchsorted(x, t, side="right"))
        vals = [np.interp(t, x, y) for y in cols]
        x = np.concatenate([x[:k], [t, t, t], x[k:]])
        cols = [np.concatenate([y[:k], [v, v, v], y[k:]]) for y, v in zip(cols, vals)]
        mark = np.concatenate([mark[:k], [MARKER_OFF, 1.05, MARKER_OFF], mark[k:]])
    return x, cols, mark


# --------------------------------------------------------------------------
# Values at a time
# --------------------------------------------------------------------------


def value_at(time: np.ndarray, values: np.ndarray, t: float) -> float:
    """The recorded sample at or before ``t`` (the frame the scene shows at ``t``)."""
    return float(values[sc.sample_index(time, t)])


def channel(results: sc.Results, spec: str) -> np.ndarray | None:
    """Values of a scalar channel spec (see :attr:`Results.channels`), or None."""
    c = results.channels.get(spec)
    return None if c is None else c[0]


@dataclasses.dataclass(frozen=True)
class Readout:
    """One value shown at the cursor.

    Attributes:
        key: stable identifier (``altitude``, ``tension:riser``, ...).
        label: text shown.
        value: value in ``units`` (NaN when not defined at that time).
        units: unit string.
    """

    key: str
    label: str
    value: float
    units: str

    def text(self) -> str:
        """``label = value units`` with engineering precision."""
        return f"{self.label} = {format_value(self.value, self.units)}"


def format_value(value: float, units: str) -> str:
    """A value with its unit, digits chosen for reading (N as kN above 10 kN)."""
    if value is None or not math.isfinite(value):
        return "-"
    if not units:
        return f"{value:.3g}"
    if units == "N" and abs(value) >= 1e4:
        return f"{value / 1e3:,.2f} kN"
    if units == "N":
        return f"{value:,.0f} N"
    if abs(value) >= 1000:
        return f"{value:,.0f} {units}"
    if abs(value) >= 100:
        return f"{value:.1f} {units}"
    return f"{value:.3g} {units}" if abs(value) < 0.01 and value != 0 else f"{value:.2f} {units}"


def readouts(results: sc.Results, t: float) -> list[Readout]:
    """The values of one file at time ``t`` [s] (the sample shown at ``t``).

    Altitude [m] and speed [m/s] of the payload; its free-stream dynamic
    pressure [Pa] (:func:`payload_dynamic_pressure`; without a density
    channel, the first parachute's ``dynamic_pressure``); the tension [N] of
    every two-point force; per parachute its drag area [m^2], inflation
    (projected diameter over its largest recorded one, %), angle of attack
    [deg], and with more than one canopy its flyout angle [deg], nearest gap
    [m], contact force [N] and penetration [m].  Only what the file records is listed.
    """
    i = sc.sample_index(results.time, t)
    out: list[Readout] = [Readout("time", "t", float(results.time[i]), "s")]
    p = results.payload
    if p is not None:
        out.append(Readout("altitude", "altitude", float(p.position[i, 2]), "m"))
        if p.velocity is not None:
            out.append(Readout("speed", "speed", float(np.linalg.norm(p.velocity[i])), "m/s"))
    q = payload_dynamic_pressure(results, float(results.time[i]))
    if q is None:
        for pc in results.parachutes:
            qc = channel(results, f"forces/{pc.name}/dynamic_pressure")
            if qc is not None:
                q = float(qc[i])
                break
    if q is not None:
        out.append(Readout("dynamic_pressure", "dynamic pressure", q, "Pa"))
    for tp in results.two_point:
        out.append(Readout(f"tension:{tp.name}", f"{tp.name} tension", float(tp.tension[i]), "N"))
    multi = len(results.parachutes) > 1
    for pc in results.parachutes:
        pre = f"forces/{pc.name}/"
        cds = channel(results, pre + "drag_area")
        if cds is not None:
            out.append(Readout(f"drag_area:{pc.name}", f"{pc.name} CdS", float(cds[i]), "m^2"))
        d = pc.diameter
        dmax = np.nanmax(d) if np.isfinite(d).any() else np.nan
        if dmax > 0:
            out.append(
                Readout(f"inflation:{pc.name}", f"{pc.name} inflation", 100.0 * float(d[i]) / dmax, "%")
            )
        if pc.angle_of_attack is not None:
            out.append(
                Readout(
                    f"aoa:{pc.name}", f"{pc.name} angle of attack", math.degrees(pc.angle_of_attack[i]), "deg"
                )
            )
        if multi:
            for key, label, conv, units in (
                ("flyout_angle", "flyout", math.degrees, "deg"),
                ("nearest_gap", "nearest gap", float, "m"),
                ("contact_force", "contact force", float, "N"),
                ("penetration", "penetration", float, "m"),
            ):
                v = channel(results, pre + key)
                if v is not None:
                    x = float(v[i])
                    out.append(
                        Readout(
                            f"{key}:{pc.name}",
                            f"{pc.name} {label}",
                            conv(x) if math.isfinite(x) else x,
                            units,
                        )
                    )
    return out


# --------------------------------------------------------------------------
# Peaks
# --------------------------------------------------------------------------


@dataclasses.dataclass(frozen=True)
class Peak:
    """A figure of merit of one run, with the time it occurs.

    Attributes:
        key: stable identifier.
        label: text shown.
        value: in ``units``.
        units: unit string.
        time: time it occurs [s] (the viewer jumps there), or None.
        note: how it is defined (tooltip / docs).
    """

    key: str
    label: str
    value: float
    units: str
    time: float | None
    note: str = ""

    def text(self) -> str:
        at = f" at {self.time:.3f} s" if self.time is not None else ""
        return f"{self.label}: {format_value(self.value, self.units)}{at}"


def _event_time(results: sc.Results, name: str) -> float | None:
    for e in results.events:
        if e.name == name:
            return e.time
    return None


def payload_acceleration(results: sc.Results) -> np.ndarray | None:
    """(N, 3) payload CM acceleration [m/s^2] by second-order central
    differences of the recorded velocity (one-sided at the ends), or None."""
    p = results.payload
    if p is None or p.velocity is None or len(results.time) < 3:
        return None
    return np.gradient(p.velocity, results.time, axis=0)


def payload_dynamic_pressure(results: sc.Results, t: float) -> float | None:
    """Free-stream dynamic pressure of the payload at ``t`` [Pa]:
    ``0.5 rho |v - w|^2`` with the recorded density and wind
    (``environment/density``, ``environment/wind``; no wind when not
    recorded), linearly interpolated between samples.  None without a
    payload velocity or a density channel."""
    p = results.payload
    rho = channel(results, "environment/density")
    if p is None or p.velocity is None or rho is None:
        return None
    tt = results.time

    def at(a):
        return np.array([np.interp(t, tt, a[:, c]) for c in range(a.shape[1])])

    v = at(p.velocity)
    if results.wind is not None:
        v = v - at(results.wind)
    return 0.5 * float(np.interp(t, tt, rho)) * float(v @ v)


def peaks(results: sc.Results) -> list[Peak]:
    """Peak values of one file.

    * peak tension of every two-point force [N] and its time: the largest the
      integration reached, between samples too, when the file records it;
    * opening-load factor ``Cx = F_max / (q_ls CdS_o)`` of every parachute
      that records ``drag_area``, in a file with a ``line_stretch`` event and
      a recorded density (Knacke, NWC TP 6575, eq. of the opening
      force ``F = Cx q CdS``): ``F_max`` the peak tension after line stretch
      of the two-point forces (risers) attached to the canopy (any two-point
      force when the file has one parachute), ``q_ls`` the payload's free-stream dynamic pressure
      at line stretch (:func:`payload_dynamic_pressure`), ``CdS_o`` the drag
      area at the ``full_open`` event (the last sample without one);
    * peak deceleration of the payload [g]: the largest ``-a . v/|v|`` over
      ``g0``, with ``a`` from the recorded velocity (:func:`payload_acceleration`);
    * touchdown speed [m/s]: payload speed where its altitude first reaches
      0 (interpolated between samples), when it does.
    """
    t = results.time
    out: list[Peak] = []
    for tp in results.two_point:
        if tp.peak is not None:  # the integration's peak, between samples too
            out.append(Peak(f"tension:{tp.name}", f"peak {tp.name} tension", tp.peak[0], "N", tp.peak[1]))
            continue
        ten = tp.tension
        if np.isfinite(ten).any():
            k = int(np.nanargmax(ten))
            out.append(Peak(f"tension:{tp.name}", f"peak {tp.name} tension", float(ten[k]), "N", float(t[k])))
    t_ls = _event_time(results, "line_stretch")
    q_ls = payload_dynamic_pressure(results, t_ls) if t_ls is not None else None
    if q_ls is not None and q_ls > 0:
        t_fo = _event_time(results, "full_open")
        for pc in results.parachutes:
            cds = channel(results, f"forces/{pc.name}/drag_area")
            lines = [tp for tp in results.two_point if pc.body in tp.bodies]
            if not lines and len(results.parachutes) == 1:
                lines = list(results.two_point)  # the one canopy's riser, whatever its bodies attribute says
            i_o = sc.sample_index(t, t_fo) if t_fo is not None else len(t) - 1
            if cds is None or not lines or not cds[i_o] > 0:
                continue
            f = np.fmax.reduce(np.array([np.where(t >= t_ls, tp.tension, np.nan) for tp in lines]), axis=0)
            if not np.isfinite(f).any():
                continue
            k = int(np.nanargmax(f))
            out.append(
                Peak(
                    f"cx:{pc.name}",
                    f"{pc.name} opening-load factor Cx",
                    float(f[k]) / (q_ls * float(cds[i_o])),
                    "",
                    float(t[k]),
                    note="peak riser tension / (q at line stretch x CdS at full open)",
                )
            )
    acc = payload_acceleration(results)
    p = results.payload
    if acc is not None:
        v = p.velocity
        speed = np.linalg.norm(v, axis=1)
        with np.errstate(invalid="ignore", divide="ignore"):
            decel = -np.sum(acc * v, axis=1) / speed / G0
        if np.isfinite(decel).any():
            k = int(np.nanargmax(decel))
            out.append(Peak("deceleration", "peak deceleration", float(decel[k]), "g", float(t[k])))
    if p is not None and p.velocity is not None:
        z = p.position[:, 2]
        below = np.nonzero(z <= 0.0)[0]
        if below.size and below[0] > 0:
            k = int(below[0])
            s = z[k - 1] / (z[k - 1] - z[k])
            td = float(t[k - 1] + s * (t[k] - t[k - 1]))
            sp = np.linalg.norm(p.velocity[k - 1] + s * (p.velocity[k] - p.velocity[k - 1]))
            out.append(Peak("touchdown", "touchdown speed", float(sp), "m/s", td))
    return out


# --------------------------------------------------------------------------
# Export frame times
# --------------------------------------------------------------------------


def export_times(
    results_list: Sequence[sc.Results],
    base_dt: float,
    fine_dt: float,
    max_frames: int,
    window: float = 0.5,
) -> np.ndarray:
    """Frame times [s] for the HTML export: coarse in steady phases, fine near what matters.

    The union of an even grid of ``base_dt`` over the record, grids of
    ``fine_dt`` over ``[t - window, t + window]`` around every event and
    every peak of :func:`peaks`, and those times themselves, plus both ends.
    When that exceeds ``max_frames`` the even grid is coarsened first, then
    the fine grids; the start, end, event and peak times are always kept.

    Returns:
        Increasing times; the first is the earliest start of the files.
    """
    t0, t1 = sc.time_range(results_list)
    marks = []
    for r in results_list:
        marks += [e.time for e in r.events]
        marks += [pk.time for pk in peaks(r) if pk.time is not None]
    marks = np.clip(np.asarray(sorted(set(marks)), dtype=float), t0, t1)
    must = np.unique(np.concatenate([[t0, t1], marks]))

    def build(bdt: float, fdt: float) -> np.ndarray:
        parts = [must, np.arange(t0, t1, bdt)]
        for m in marks:
            lo, hi = max(t0, m - window), min(t1, m + window)
            parts.append(np.arange(lo, hi, fdt))
        x = np.unique(np.concatenate(parts))
        return x[(x >= t0) & (x <= t1)]

    bdt, fdt = float(base_dt), float(fine_dt)
    times = build(bdt, fdt)
    while len(times) > max_frames:
        # Coarsen the even grid first (down to a tenth of the record per
        # frame), then the fine grids.
        if bdt < (t1 - t0) / 10.0:
            bdt *= 1.5
        else:
            fdt *= 1.5
            if fdt > 2.0 * window:
                return must[:max_frames] if len(must) > max_frames else must
        times = build(bdt, fdt)
    return times
