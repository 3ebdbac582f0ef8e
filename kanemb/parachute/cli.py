"""`kanemb canopies`: the canopy library, every value with its unit and its basis (published source,
engineering estimate or calibration).

>>> import io
>>> buf = io.StringIO(); canopies_main(["ringslot"], out=buf)
0
>>> lines = buf.getvalue().splitlines()
>>> lines[0]
'ringslot: Ringslot: concentric slots; low opening force, good stability, lower drag.'
>>> [l for l in lines if l.split()[:1] == ["Cd0"]][0].split()[:3]
['Cd0', '0.6', '-']
>>> any("estimate" in l for l in lines) and any("published" in l for l in lines)
True
"""

from __future__ import annotations

import sys

from kanemb.description.errors import did_you_mean
from kanemb.parachute.library import (
    AM_AXIAL,
    AM_NORMAL,
    AM_PITCH,
    AM_ROLL,
    CANOPY_SOURCES,
    CANOPY_TABLE,
    CANOPY_TYPES,
)

EXAMPLE = "kanemb canopies\n  kanemb canopies ringsail --estimates"


def add_canopies_arguments(p) -> None:
    """Arguments of `kanemb canopies` on an argparse parser."""
    p.add_argument("types", nargs="*", help="canopy types to list (default: all)")
    p.add_argument("--estimates", action="store_true", help="list only estimated and calibrated values")


def canopies_main(types=None, estimates: bool = False, out=None) -> int:
    """Print the library (all types, or `types`) to `out` (stdout). Exit code 0, or 2 for an unknown type."""

    out = out or sys.stdout
    types = list(types or CANOPY_TYPES)
    for t in types:
        if t not in CANOPY_TYPES:
            print(
                f"kanemb canopies: unknown canopy type '{t}'{did_you_mean(t, CANOPY_TYPES)}; "
                f"known: {', '.join(CANOPY_TYPES)}",
                file=sys.stderr,
            )
            return 2
    units = {p.name: p.unit for p in CANOPY_TABLE.params}
    counts = {"published": 0, "estimate": 0, "calibration": 0}
    for n, t in enumerate(types):
        d, src = CANOPY_TYPES[t], CANOPY_SOURCES[t]
        if n:
            print(file=out)
        print(f"{t}: {d.get('doc', '')}", file=out)
        print(f"  {'parameter':<20} {'value':>8} {'unit':<5} {'basis':<12} source / note", file=out)
        for k, v in d.items():
            if k == "doc" or k not in src:
                continue
            kind, note = src[k]
            counts[kind] += 1
            if estimates and kind == "published":
                continue
            tag, _, text = note.partition(":")
            ref = {"E": "", "C": ""}.get(tag, f"[{tag}] ")
            print(f"  {k:<20} {v!s:>8} {units.get(k, ''):<5} {kind:<12} {ref}{text.strip()}", file=out)
    print(
        "\nShared by every type (apparent mass on rho 4/3 pi R^3 and rho 4/3 pi R^5, R = Dp/2, times "
        "am_porosity_factor):\n"
        f"  am_axial {AM_AXIAL:.4f} published [L] disk broadside; am_pitch {AM_PITCH:.4f} published [L] disk "
        f"about a diameter;\n  am_normal {AM_NORMAL} estimate; am_roll {AM_ROLL} (axisymmetric potential flow).\n"
        "Parachute defaults that are estimates: fill_rounding 0.2 (end-of-fill blend), "
        "cluster_interference.fill_crowding 1.0.",
        file=out,
    )
    print(
        f"\n{counts['published']} published, {counts['estimate']} estimated, {counts['calibration']} "
        "calibrated values. Sources: [K5] Knacke NWC TP 6575 ch. 5 tables 5-1..5-3; [K6] Knacke ch. 6-7 "
        "(filling time); [P] Pflanz law as given by Knacke; [L] Lamb, Hydrodynamics. Estimates are engineering "
        "judgement (replace them with test data); calibrations are fitted to the named figure.",
        file=out,
    )
    return 0
