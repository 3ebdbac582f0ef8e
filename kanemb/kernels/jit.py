"""The compile decorator of every hot-path kernel: `kernel` (cached, no reference counting).

Kernels never allocate: the Data arrays are made once per run (`kernels.rhs.make_data`). They are
therefore compiled without numba's runtime (NRT). With it, every array read out of the Model and Data
tuples takes an atomic increment and decrement of the array's reference count, and those two
instructions were measured at about 80 % of a 12-DoF PRPS right-hand side (6.8 us of a 1-body chain's
7 us). A kernel that allocates by mistake fails to compile ("NRT required but not enabled") instead
of slowing down silently.

Numba's on-disk cache checks only the stamp of the file that defines a function, yet a cached entry
point holds the compiled code of every kernel it calls or inlines from other files. An edited kernel
(a `git pull`, an editable install) would then keep running stale code. So each cache directory
carries a digest of all kernel sources, and its cached files are dropped when the digest changes.

`notify_compile(callback)` calls back once when a kernel is about to be compiled because neither
this process nor numba's cache holds it (the command line then says `compiling kernels`).

>>> import numpy as np
>>> @kernel(cache=False)  # a doctest has no file for numba's on-disk cache
... def twice(a, out):
...     for i in range(a.shape[0]):
...         out[i] = 2.0 * a[i]
>>> out = np.zeros(2); twice(np.array([1.0, 2.5]), out); out.tolist()
[2.0, 5.0]
"""

from __future__ import annotations

import contextlib
import functools
import glob
import hashlib
import importlib.util
import os

from numba import njit
from numba.core import event as _event

_PACKAGE = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
_STAMP = "kanemb-kernel-sources.sha256"


def kernel(fn=None, *, inline: str = "never", cache: bool = True):
    """Compile fn as a hot-path kernel: `@kernel`, or `@kernel(inline="always")` (numba IR inlining)
    for the bodies that read the Model/Data tuples, so that one entry point holds them whole. Small
    scalar helpers stay plain `@kernel`: LLVM inlines them, and IR inlining at every call site costs
    compile time (measured: about 24 s of a 137 s cold compile of the RHS entry points). cache: numba's on-disk cache."""

    def compile_(f):
        dispatcher = njit(inline=inline, cache=cache, _nrt=False)(f)
        if cache:
            drop_stale_cache(
                getattr(getattr(dispatcher, "_cache", None), "_cache_path", None)
            )  # numba internals
        return dispatcher

    return compile_ if fn is None else compile_(fn)


@functools.lru_cache(maxsize=1)
def kernel_sources_digest() -> str:
    """SHA-256 over every kanemb source file that defines kernels or force-family records (the
    right-hand side is generated from them), this one included, and over the modules of the families
    added through KANEMB_FORCE_FAMILIES."""
    h = hashlib.sha256()
    for path in kernel_source_files():
        with open(path, "rb") as f:
            h.update(os.path.relpath(path, _PACKAGE).encode() + b"\0" + f.read() + b"\0")
    for spec in os.environ.get("KANEMB_FORCE_FAMILIES", "").split(","):
        origin = _module_file(spec.partition(":")[0].strip())
        if origin:
            with open(origin, "rb") as f:
                h.update(spec.encode() + b"\0" + f.read() + b"\0")
    return h.hexdigest()


_MARKERS = (
    b"kanemb.kernels.jit import kernel",
    b"kanemb.forces.family import",
    # description modules whose constants kernels compile in (joint types, solver paths, row layout)
    b"Compiled into kernels: this file is in the kernel-source digest",
)


def kernel_source_files() -> list[str]:
    """The kanemb source files that define kernels or force-family records, this one included
    (sorted paths): what `kernel_sources_digest` covers.

    >>> any(p.endswith(os.path.join("kernels", "rhs.py")) for p in kernel_source_files())
    True
    >>> any(p.endswith("warmup.py") for p in kernel_source_files())  # imports jit, defines no kernel
    False
    >>> any(p.endswith(os.path.join("description", "recording.py")) for p in kernel_source_files())
    True
    """
    out = []
    for path in sorted(glob.glob(os.path.join(_PACKAGE, "**", "*.py"), recursive=True)):
        with open(path, "rb") as f:
            text = f.read()
        if any(m in text for m in _MARKERS) or path == os.path.abspath(__file__):
            out.append(path)
    return out


def _module_file(name: str):
    if not name:
        return None
    try:
        spec = importlib.util.find_spec(name)
    except (ImportError, ValueError):
        return None
    return spec.origin if spec is not None and spec.origin and os.path.isfile(spec.origin) else None


def drop_stale_cache(cache_dir) -> bool:
    """Remove numba's cached files in cache_dir unless its stamp matches the kernel sources' digest;
    True when files were dropped. File-system errors are swallowed: a read-only cache directory is
    one numba cannot write to either."""
    if not cache_dir:
        return False
    stamp = os.path.join(cache_dir, _STAMP)
    if not os.path.isdir(cache_dir):  # nothing cached yet: stamp the directory numba will fill
        try:
            os.makedirs(cache_dir, exist_ok=True)
            with open(stamp, "w") as f:
                f.write(kernel_sources_digest() + "\n")
        except OSError:
            pass
        return False
    digest = kernel_sources_digest()
    try:
        with open(stamp) as f:
            if f.read().strip() == digest:
                return False
    except OSError:
        pass
    dropped = False
    try:
        for path in glob.glob(os.path.join(cache_dir, "*.nbi")) + glob.glob(os.path.join(cache_dir, "*.nbc")):
            try:
                os.remove(path)
                dropped = True
            except FileNotFoundError:  # another process cleaned it first
                pass
        with open(stamp, "w") as f:
            f.write(digest + "\n")
    except OSError:
        pass
    return dropped


#: What the command line says while numba compiles kernels that are not in its cache.
COMPILING = "compiling kernels (first run after install)"


class _CompileNotice(_event.Listener):
    """Calls back once, at the start of the first compilation numba reports (numba emits
    "numba:compile" only for a signature that is neither compiled in this process nor loaded from
    its on-disk cache)."""

    def __init__(self, callback):
        self.callback = callback
        self.compiles = 0

    def on_start(self, event):
        self.compiles += 1
        if self.compiles == 1:
            self.callback()

    def on_end(self, event):
        pass


@contextlib.contextmanager
def notify_compile(callback):
    """While the block runs, call callback() once, just before the first kernel compilation that
    numba's cache cannot serve; yields the listener (its `compiles` counts the compilations).

    >>> import numpy as np
    >>> @kernel(cache=False)
    ... def plus_one(a):
    ...     return a + 1.0
    >>> with notify_compile(lambda: print(COMPILING)) as notice:
    ...     plus_one(1.0), plus_one(2.0)
    compiling kernels (first run after install)
    (2.0, 3.0)
    >>> notice.compiles
    1
    """
    listener = _CompileNotice(callback)
    with _event.install_listener("numba:compile", listener):
        yield listener
