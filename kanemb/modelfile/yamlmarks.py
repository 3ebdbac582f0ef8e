"""Safe YAML loading that remembers where every node came from (file, line, column).

Only ``yaml.SafeLoader`` is used: no Python object is ever constructed from a tag. Mappings become
:class:`MDict` and sequences :class:`MList`; both carry the marks of their children so that a key
path such as ``bodies.payload.mass`` can be reported as ``model.yaml:12:11``.

>>> d = load_text("a: 1\\nb:\\n  c: [1, 2]\\n", "m.yaml")
>>> d.vmark("b")
Mark(file='m.yaml', line=3, col=3)
>>> d["b"].vmark("c"), d["b"]["c"].vmark(1)
(Mark(file='m.yaml', line=3, col=6), Mark(file='m.yaml', line=3, col=10))
>>> Problems.format(Mark("m.yaml", 3, 6), "b.c", "must be a number")
'm.yaml:3:6: b.c: must be a number'
"""

from __future__ import annotations

import collections
import threading
from collections import namedtuple

import yaml

from kanemb.description.errors import ModelError

Mark = namedtuple("Mark", "file line col")
"""A source location: file name, 1-based line and column."""


class MDict(dict):
    """A dict that remembers the marks of its keys (`kmarks`) and values (`vmarks`), its own mark
    (`mark`) and the parameter scope of the file it came from (`scope`; per key in `kscope`)."""

    def __init__(self, *a, mark: Mark | None = None, scope=None, **k):
        super().__init__(*a, **k)
        self.mark = mark
        self.kmarks: dict = {}
        self.vmarks: dict = {}
        self.scope = scope
        self.kscope: dict = {}

    def kmark(self, key) -> Mark:
        return self.kmarks.get(key) or self.vmarks.get(key) or self.mark

    def vmark(self, key) -> Mark:
        return self.vmarks.get(key) or self.kmarks.get(key) or self.mark

    def scope_of(self, key):
        return self.kscope.get(key, self.scope)

    def put(self, key, value, kmark=None, vmark=None, scope=None):
        """Set a value with its marks (and optionally the scope it is evaluated in)."""
        self[key] = value
        if kmark is not None:
            self.kmarks[key] = kmark
        if vmark is not None:
            self.vmarks[key] = vmark
        if scope is not None:
            self.kscope[key] = scope

    def copy_marks_from(self, other: MDict, key, newkey=None):
        newkey = key if newkey is None else newkey
        if key in other.kmarks:
            self.kmarks[newkey] = other.kmarks[key]
        if key in other.vmarks:
            self.vmarks[newkey] = other.vmarks[key]
        if key in other.kscope:
            self.kscope[newkey] = other.kscope[key]


class MList(list):
    """A list that remembers the marks of its elements (`marks`), its own mark and scope."""

    def __init__(self, *a, mark: Mark | None = None, scope=None):
        super().__init__(*a)
        self.mark = mark
        self.marks: list = []
        self.scope = scope

    def vmark(self, i) -> Mark:
        if isinstance(i, int) and 0 <= i < len(self.marks) and self.marks[i] is not None:
            return self.marks[i]
        return self.mark

    def kmark(self, i) -> Mark:
        return self.vmark(i)

    def scope_of(self, i):
        return self.scope


def deep_copy(x, scope=None):
    """Copy MDict/MList trees keeping marks (scalars are immutable and shared)."""
    if isinstance(x, MDict):
        d = MDict(mark=x.mark, scope=x.scope if scope is None else scope)
        for k, v in x.items():
            d[k] = deep_copy(v, scope)
        d.kmarks = dict(x.kmarks)
        d.vmarks = dict(x.vmarks)
        d.kscope = dict(x.kscope) if scope is None else {}
        return d
    if isinstance(x, MList):
        lst = MList([deep_copy(v, scope) for v in x], mark=x.mark, scope=x.scope if scope is None else scope)
        lst.marks = list(x.marks)
        return lst
    if isinstance(x, dict):
        return {k: deep_copy(v, scope) for k, v in x.items()}
    if isinstance(x, list):
        return [deep_copy(v, scope) for v in x]
    return x


def unshare(x, budget: int = 2_000_000):
    """Copy a loaded tree so that YAML aliases no longer share containers; refuse alias bombs."""
    left = [budget]

    def rec(v):
        left[0] -= 1
        if left[0] < 0:
            raise ModelError("the document expands to too many nodes (YAML aliases?)")
        if isinstance(v, MDict):
            d = MDict(mark=v.mark, scope=v.scope)
            for k, w in v.items():
                d[k] = rec(w)
            d.kmarks, d.vmarks, d.kscope = dict(v.kmarks), dict(v.vmarks), dict(v.kscope)
            return d
        if isinstance(v, MList):
            lst = MList([rec(w) for w in v], mark=v.mark, scope=v.scope)
            lst.marks = list(v.marks)
            return lst
        return v

    return rec(x)


def set_scope(x, scope):
    """Attach `scope` to every container of a freshly loaded tree."""
    if isinstance(x, MDict):
        x.scope = scope
        for v in x.values():
            set_scope(v, scope)
    elif isinstance(x, MList):
        x.scope = scope
        for v in x:
            set_scope(v, scope)


def plain(x):
    """MDict/MList tree -> plain dicts and lists (for YAML dumping)."""
    if isinstance(x, dict):
        return {k: plain(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [plain(v) for v in x]
    if hasattr(x, "tolist"):
        return x.tolist()
    return x


class Problems:
    """Collects error messages `<file>:<line>:<col>: <key.path>: <message>`."""

    def __init__(self):
        self.messages: list[str] = []

    @staticmethod
    def format(mark: Mark | None, path: str, message: str) -> str:
        if mark is None:
            mark = Mark("<model>", 1, 1)
        path = "".join(
            c
            if c.isprintable() and not c.isspace()
            else (f"\\x{ord(c):02x}" if ord(c) < 256 else f"\\u{ord(c):04x}")
            for c in str(path)
        )
        return f"{mark.file}:{mark.line}:{mark.col}: {path or '(model)'}: {message}"

    def add(self, mark: Mark | None, path: str, message: str) -> None:
        m = self.format(mark, path, message)
        if m not in self.messages:
            self.messages.append(m)

    def __bool__(self) -> bool:
        return bool(self.messages)

    def __len__(self) -> int:
        return len(self.messages)

    def raise_if_any(self) -> None:
        if self.messages:
            raise ModelError("\n".join(self.messages), errors=list(self.messages))


def _mark(node, filename: str) -> Mark:
    return Mark(filename, node.start_mark.line + 1, node.start_mark.column + 1)


class _Loader(getattr(yaml, "CSafeLoader", yaml.SafeLoader)):
    """SafeLoader building MDict/MList with marks; duplicate keys are errors."""

    filename = "<string>"


def _construct_mapping(loader: _Loader, node):
    # YAML merge keys (`<<: *base`): the merged pairs come first, the mapping's own keys override
    # them; a key given twice among the mapping's own keys is an error.
    own = [k for k, _ in node.value if k.tag != "tag:yaml.org,2002:merge"]
    n_own = len(own)
    loader.flatten_mapping(node)
    n_merged = len(node.value) - n_own
    d = MDict(mark=_mark(node, loader.filename))
    d.own_marks = set()
    for i, (knode, vnode) in enumerate(node.value):
        key = loader.construct_object(knode, deep=True)
        km = _mark(knode, loader.filename)
        if isinstance(key, (dict, list)) or key is None or isinstance(key, (bytes, bytearray)):
            raise _YamlProblem(km, f"a mapping key must be a plain name (got {type(key).__name__})")
        if not isinstance(key, str):
            key = str(key) if not isinstance(key, bool) else str(key).lower()
        if key in d and i >= n_merged and d.kmarks[key] in d.own_marks:
            first = d.kmarks[key]
            raise _YamlProblem(km, f"duplicate key '{key}' (first defined at line {first.line})")
        d[key] = loader.construct_object(vnode, deep=True)
        d.kmarks[key] = km
        d.vmarks[key] = _mark(vnode, loader.filename)
        if i >= n_merged:
            d.own_marks.add(km)
    del d.own_marks
    return d


def _construct_sequence(loader: _Loader, node):
    lst = MList(mark=_mark(node, loader.filename))
    for child in node.value:
        lst.append(loader.construct_object(child, deep=True))
        lst.marks.append(_mark(child, loader.filename))
    return lst


_Loader.add_constructor("tag:yaml.org,2002:map", _construct_mapping)
_Loader.add_constructor("tag:yaml.org,2002:omap", _construct_mapping)
_Loader.add_constructor("tag:yaml.org,2002:seq", _construct_sequence)


class _YamlProblem(Exception):
    def __init__(self, mark: Mark, message: str):
        super().__init__(message)
        self.mark = mark
        self.message = message


#: Largest model file [bytes]. Shipped models are below 20 KB; parsing is about 1 s per 100 KB.
MAX_BYTES = 1_000_000
#: Largest number of nodes (mappings, lists, scalars) of a document after YAML aliases are expanded.
MAX_NODES = 500_000
#: Deepest nesting of mappings and lists in a document.
MAX_DEPTH = 64


def check_tree(
    x, mark: Mark, what: str = "the document", max_nodes: int = MAX_NODES, max_depth: int = MAX_DEPTH
):
    """Refuse a tree that is too deep or that expands (through YAML aliases) to too many nodes.

    Walks without recursion, counting a node each time it is reached (an alias counts as a copy), so
    an alias bomb stops after ``max_nodes`` steps. Raises ModelError ``file:line:col: yaml: ...``.

    >>> a = ["x"] * 10
    >>> check_tree([a] * 10, Mark("m.yaml", 1, 1), max_nodes=50)
    Traceback (most recent call last):
    ...
    kanemb.description.errors.ModelError: m.yaml:1:1: yaml: the document expands to more than 50 nodes (YAML aliases repeat their target); make it smaller
    """
    stack = [(x, 1, mark)]
    n = 0
    while stack:
        v, d, m = stack.pop()
        n += 1
        if n > max_nodes:
            msg = Problems.format(
                mark,
                "yaml",
                f"{what} expands to more than {max_nodes} nodes (YAML aliases repeat their target); make it smaller",
            )
            raise ModelError(msg, errors=[msg])
        if isinstance(v, (dict, list)):
            m = getattr(v, "mark", None) or m
            if d > max_depth:
                msg = Problems.format(m, "yaml", f"{what} is nested deeper than {max_depth} levels")
                raise ModelError(msg, errors=[msg])
            stack.extend((w, d + 1, m) for w in (v.values() if isinstance(v, dict) else v))


def load_text(text: str, filename: str = "<string>"):
    """Parse YAML text into MDict/MList/scalars; raise ModelError `file:line:col: yaml: ...` on bad syntax."""
    if len(text) > MAX_BYTES:
        raise ModelError(Problems.format(Mark(filename, 1, 1), "yaml", f"file larger than {MAX_BYTES} bytes"))
    try:
        loader = _Loader(text)
        loader.filename = filename
        try:
            data = loader.get_single_data()
        finally:
            loader.dispose()
        check_tree(data, Mark(filename, 1, 1))
        return data
    except ModelError:
        raise
    except _YamlProblem as e:
        msg = Problems.format(e.mark, "yaml", e.message)
        raise ModelError(msg, errors=[msg]) from None
    except yaml.MarkedYAMLError as e:
        m = e.problem_mark or e.context_mark
        mark = Mark(filename, m.line + 1, m.column + 1) if m else Mark(filename, 1, 1)
        what = " ".join(x for x in (e.context, e.problem) if x)
        msg = Problems.format(mark, "yaml", f"YAML syntax error: {what}")
        raise ModelError(msg, errors=[msg]) from None
    except yaml.reader.ReaderError as e:
        line = text.count("\n", 0, e.position) + 1
        col = e.position - (text.rfind("\n", 0, e.position) + 1) + 1
        msg = Problems.format(
            Mark(filename, line, col),
            "yaml",
            f"YAML error: unacceptable character #x{e.character:04x} (special characters are not allowed)",
        )
        raise ModelError(msg, errors=[msg]) from None
    except yaml.YAMLError as e:
        msg = Problems.format(Mark(filename, 1, 1), "yaml", f"YAML error: {e}")
        raise ModelError(msg, errors=[msg]) from None
    except RecursionError:
        msg = Problems.format(
            Mark(filename, 1, 1), "yaml", f"the document is nested deeper than {MAX_DEPTH} levels"
        )
        raise ModelError(msg, errors=[msg]) from None


def _read_file(path, name: str) -> tuple[bytes, str]:
    """The bytes and the UTF-8 text of a file; ModelError ``name:1:1: file: ...`` if it cannot be read."""
    try:
        with open(path, "rb") as f:
            raw = f.read(MAX_BYTES + 1)
    except OSError as e:
        msg = Problems.format(Mark(name, 1, 1), "file", f"cannot read the model file ({e.strerror or e})")
        raise ModelError(msg, errors=[msg]) from None
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as e:
        msg = Problems.format(Mark(name, 1, 1), "file", f"not UTF-8 text ({e.reason} at byte {e.start})")
        raise ModelError(msg, errors=[msg]) from None
    return raw, text


def load_file(path, display: str | None = None):
    """Read and parse a YAML file; returns (data, raw bytes)."""
    name = display or str(path)
    raw, text = _read_file(path, name)
    return load_text(text, name), raw


#: Parsed trees kept by `load_file_shared`, by (display name, file bytes); the oldest go first.
_PARSED: collections.OrderedDict = collections.OrderedDict()
#: How many parsed files `load_file_shared` keeps.
PARSED_CACHE_SIZE = 32
_PARSED_LOCK = threading.Lock()  # runs of a study may load in threads (a Dask worker)


def load_file_shared(path, display: str | None = None):
    """`load_file` for a reader that copies the tree before it changes it (`unshare`): the parsed tree
    of the same bytes under the same name is parsed once per process and shared between the calls.
    The file is read every time, so an edited file is parsed anew; what fails to parse is never kept
    (the error is raised again, the same, on every call).

    >>> import os, tempfile
    >>> p = os.path.join(tempfile.mkdtemp(), "m.yaml")
    >>> _ = open(p, "w").write("a: [1, 2]\\n")
    >>> load_file_shared(p)[0] is load_file_shared(p)[0]
    True
    >>> _ = open(p, "w").write("a: [1, 3]\\n")
    >>> load_file_shared(p)[0]
    {'a': [1, 3]}
    """
    name = display or str(path)
    raw, text = _read_file(path, name)
    key = (name, raw)
    with _PARSED_LOCK:
        data = _PARSED.get(key)
        if data is not None:
            _PARSED.move_to_end(key)
            return data, raw
    data = load_text(text, name)
    with _PARSED_LOCK:
        _PARSED[key] = data
        while len(_PARSED) > PARSED_CACHE_SIZE:
            _PARSED.popitem(last=False)
    return data, raw
