"""Measurement readers: CSV and HDF5 columns -> time and value arrays in SI units.

CSV: comma-separated, lines starting with ``#`` are comments, the first other line names the columns;
an empty cell is a missing sample (dropped for that channel). HDF5: ``column`` is a dataset path of a
1-D float dataset (``/loadcell/tension``), all of one file's datasets of the same length.

>>> import os, tempfile
>>> p = os.path.join(tempfile.mkdtemp(), "d.csv")
>>> _ = open(p, "w").write("# drop 7\\nt,alt\\n0,1000\\n1,\\n2,980\\n")
>>> cols = read_csv(p, "d.csv")
>>> cols["alt"].tolist()[0], len(cols["t"])
(1000.0, 3)
"""

from __future__ import annotations

import math

import numpy as np

from kanemb.modelfile.yamlmarks import Mark, Problems


class DataError(ValueError):
    """A data file that cannot be read; the message starts with 'file:line:col:'."""


def read_csv(path: str, display: str) -> dict[str, np.ndarray]:
    """{column name: float array} of a CSV file (NaN for empty cells)."""
    try:
        with open(path, encoding="utf-8") as fh:
            lines = fh.read().splitlines()
    except (OSError, UnicodeDecodeError) as e:
        raise DataError(
            Problems.format(Mark(display, 1, 1), "file", f"cannot read the data file ({e})")
        ) from None
    header = None
    rows: list[list[float]] = []
    for ln, line in enumerate(lines, start=1):
        s = line.strip()
        if not s or s.startswith("#"):
            continue
        cells = [c.strip() for c in line.split(",")]
        if header is None:
            header = cells
            hline = ln
            if len(set(header)) != len(header):
                dup = next(h for h in header if header.count(h) > 1)
                raise DataError(
                    Problems.format(Mark(display, ln, 1), "header", f"column '{dup}' appears twice")
                )
            continue
        if len(cells) != len(header):
            raise DataError(
                Problems.format(
                    Mark(display, ln, 1),
                    "row",
                    f"{len(cells)} cells, the header (line {hline}) names {len(header)} columns",
                )
            )
        vals = []
        col = 1
        for name, c in zip(header, cells):
            if c == "":
                vals.append(math.nan)
            else:
                try:
                    vals.append(float(c))
                except ValueError:
                    raise DataError(
                        Problems.format(Mark(display, ln, col), f"columns.{name}", f"'{c}' is not a number")
                    ) from None
            col += len(c) + 1
        rows.append(vals)
    if header is None:
        raise DataError(Problems.format(Mark(display, 1, 1), "header", "no header line naming the columns"))
    arr = np.array(rows, dtype=float).reshape(len(rows), len(header))
    return {h: arr[:, i].copy() for i, h in enumerate(header)}


def read_hdf5(path: str, display: str, names) -> dict[str, np.ndarray]:
    """{dataset path: float array} for the requested dataset paths that exist (missing ones left out)."""
    import h5py  # lazy: h5py only where a file is read or written

    out = {}
    try:
        with h5py.File(path, "r") as f:
            for n in names:
                key = n.lstrip("/")
                if key in f and isinstance(f[key], h5py.Dataset):
                    d = f[key]
                    if d.ndim != 1 or d.dtype.kind not in "fiu":
                        raise DataError(
                            Problems.format(
                                Mark(display, 1, 1),
                                n,
                                f"dataset {n} must be 1-D numbers (it is {d.shape} {d.dtype})",
                            )
                        )
                    out[n] = np.asarray(d[()], dtype=float)
    except OSError as e:
        raise DataError(
            Problems.format(Mark(display, 1, 1), "file", f"cannot read the HDF5 file ({e})")
        ) from None
    return out


def hdf5_datasets(path: str) -> list[str]:
    """Every 1-D dataset path of an HDF5 file (for error messages)."""
    import h5py  # lazy: h5py only where a file is read or written

    found = []
    with h5py.File(path, "r") as f:
        f.visititems(
            lambda n, o: found.append("/" + n) if isinstance(o, h5py.Dataset) and o.ndim == 1 else None
        )
    return found
