"""Named parameters and safe arithmetic expressions.

An expression is parsed with :mod:`ast` and evaluated by walking a whitelist of node types: numbers,
parameter names, the constants ``pi``, ``e``, ``tau``, ``inf``, the operators ``+ - * / // % **``
and calls of the functions in :data:`FUNCTIONS` with positional arguments. Anything else (attribute
access, subscripts, strings, lambdas, comprehensions, calls of other names) is rejected before any
evaluation; nothing is ever passed to ``eval``. All arithmetic is done in floats, so ``9**9**9`` is an
overflow error, not a hang.

A value string may end in a unit (see :mod:`kanemb.modelfile.units`): ``"83.5 ft"``, ``"2 * D0 m"``;
the unit applies to the whole expression. Parameters defined with a unit are stored in SI.

>>> s = Scope({"D0": "83.5 ft", "S0": "pi * D0**2 / 4", "n": 2})
>>> round(s.get("D0"), 4), round(s.get("S0"), 3)
(25.4508, 508.736)
>>> evaluate("max(n, 3) + sqrt(16)", s)
7.0
>>> evaluate("__import__('os')", s)
Traceback (most recent call last):
...
kanemb.modelfile.expressions.ExprError: '__import__' is not an allowed function; allowed: abs, acos, asin, atan, atan2, ceil, cos, cosh, degrees, exp, floor, hypot, log, log10, max, min, radians, round, sin, sinh, sqrt, tan, tanh
"""

from __future__ import annotations

import ast
import math
import operator
import re

from kanemb.description.errors import did_you_mean
from kanemb.modelfile.units import UnitError, parse_unit

MAX_LENGTH = 1000


class ExprError(ValueError):
    """A bad expression: syntax, a forbidden construct, an unknown name, or a math error."""


class DependencyError(ExprError):
    """An expression refers to a parameter that is itself invalid (that one carries the reason)."""


def _names_list(names: list[str], limit: int = 20) -> str:
    if len(names) <= limit:
        return ", ".join(names)
    return ", ".join(names[:limit]) + f", ... ({len(names)} names)"


def _checked(f, name):
    def g(*a):
        try:
            r = f(*a)
        except (ValueError, OverflowError) as e:
            raise ExprError(f"{name}({', '.join(_fmt(x) for x in a)}): {e}") from None
        except TypeError as e:
            raise ExprError(f"{name}: {e}") from None
        return float(r)

    return g


def _fmt(x):
    return f"{x:g}" if isinstance(x, float) else repr(x)


FUNCTIONS = {
    n: _checked(f, n)
    for n, f in {
        "abs": abs,
        "acos": math.acos,
        "asin": math.asin,
        "atan": math.atan,
        "atan2": math.atan2,
        "ceil": math.ceil,
        "cos": math.cos,
        "cosh": math.cosh,
        "degrees": math.degrees,
        "exp": math.exp,
        "floor": math.floor,
        "hypot": math.hypot,
        "log": math.log,
        "log10": math.log10,
        "max": max,
        "min": min,
        "radians": math.radians,
        "round": round,
        "sin": math.sin,
        "sinh": math.sinh,
        "sqrt": math.sqrt,
        "tan": math.tan,
        "tanh": math.tanh,
    }.items()
}
CONSTANTS = {"pi": math.pi, "e": math.e, "tau": math.tau, "inf": math.inf}
_BINOPS = {
    ast.Add: operator.add,
    ast.Sub: operator.sub,
    ast.Mult: operator.mul,
    ast.Div: operator.truediv,
    ast.FloorDiv: operator.floordiv,
    ast.Mod: operator.mod,
    ast.Pow: operator.pow,
}
_UNOPS = {ast.UAdd: operator.pos, ast.USub: operator.neg}
_NAME = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")
# a number glued to its unit ("10kg"); the look-ahead keeps an exponent ("2.0e5 N/m") in the number
_NUM_UNIT = re.compile(r"^\s*([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)(?![eE][-+]?\d)([A-Za-z].*)$")


#: Parse outcomes by text (`parse`): the checked AST body, or the message of a syntax error.
_PARSED: dict = {}
#: How many texts `_PARSED` holds before it is emptied.
PARSED_CACHE_SIZE = 4096


def parse(text: str) -> ast.AST:
    """Parse and whitelist-check an expression; returns the AST body.

    The outcome for a text is kept (a model's expressions are parsed again for every load, and a
    value with a unit, "28 ft", is first tried as an expression): the same body is returned for the
    same text, so callers read it and never change it; a syntax error is raised again with the same
    message. Other refusals are checked anew on every call.

    >>> parse("2 * D0") is parse("2 * D0"), type(parse(" 2 * D0 ")).__name__
    (True, 'BinOp')
    """
    hit = _PARSED.get(text) if isinstance(text, str) else None
    if hit is not None:
        if isinstance(hit, str):
            raise ExprError(hit)
        return hit
    try:
        body = _parse(text)
    except _SyntaxProblem as e:
        _keep(text, str(e))
        raise ExprError(str(e)) from None
    _keep(text, body)
    return body


class _SyntaxProblem(ExprError):
    pass


def _keep(text, outcome) -> None:
    if len(_PARSED) >= PARSED_CACHE_SIZE:
        _PARSED.clear()
    _PARSED[text] = outcome


def _parse(text: str) -> ast.AST:
    if not isinstance(text, str):
        raise ExprError(f"an expression must be a string (got {text!r})")
    if len(text) > MAX_LENGTH:
        raise ExprError(f"expression longer than {MAX_LENGTH} characters")
    src = text.strip()
    if not src:
        raise ExprError("empty expression")
    try:
        tree = ast.parse(src, mode="eval")
    except SyntaxError as e:
        raise _SyntaxProblem(f"invalid expression {text!r} ({e.msg})") from None
    except (ValueError, MemoryError, RecursionError):
        raise ExprError(f"invalid expression {text!r}") from None
    try:
        _check(tree.body, text)
    except RecursionError:
        raise ExprError(f"expression nested deeper than {MAX_DEPTH} levels") from None
    return tree.body


#: Deepest expression tree: a sum of 500 terms (1000 characters) fits.
MAX_DEPTH = 600


def _check(node, text, depth=0):
    if depth > MAX_DEPTH:
        raise ExprError(f"expression nested deeper than {MAX_DEPTH} levels")
    if isinstance(node, ast.Constant):
        if isinstance(node.value, bool) or not isinstance(node.value, (int, float)):
            raise ExprError(
                f"only numbers are allowed as literals in an expression (got {node.value!r} in {text!r})"
            )
    elif isinstance(node, ast.Name):
        pass
    elif isinstance(node, ast.BinOp):
        if type(node.op) not in _BINOPS:
            raise ExprError(f"operator not allowed in {text!r}; allowed: + - * / // % **")
        _check(node.left, text, depth + 1)
        _check(node.right, text, depth + 1)
    elif isinstance(node, ast.UnaryOp):
        if type(node.op) not in _UNOPS:
            raise ExprError(f"operator not allowed in {text!r}; allowed: unary + and -")
        _check(node.operand, text, depth + 1)
    elif isinstance(node, ast.Call):
        if not isinstance(node.func, ast.Name):
            raise ExprError(
                f"only calls of the allowed functions are allowed in {text!r}; allowed: {', '.join(FUNCTIONS)}"
            )
        if node.func.id not in FUNCTIONS:
            raise ExprError(
                f"'{node.func.id}' is not an allowed function{did_you_mean(node.func.id, FUNCTIONS)}; allowed: {', '.join(FUNCTIONS)}"
            )
        if node.keywords or any(isinstance(a, ast.Starred) for a in node.args):
            raise ExprError(f"functions take positional arguments only in {text!r}")
        for a in node.args:
            _check(a, text, depth + 1)
    elif isinstance(node, ast.Attribute):
        raise ExprError(f"attribute access is not allowed in expressions (got {text!r})")
    else:
        raise ExprError(
            f"{type(node).__name__} is not allowed in expressions (got {text!r}); allowed: numbers, parameter names, "
            f"{', '.join(CONSTANTS)}, + - * / // % ** and the functions {', '.join(FUNCTIONS)}"
        )


def names_in(tree: ast.AST) -> set[str]:
    return {n.id for n in ast.walk(tree) if isinstance(n, ast.Name) and not _is_func(n, tree)}


def _is_func(n, tree) -> bool:
    return any(isinstance(c, ast.Call) and c.func is n for c in ast.walk(tree))


class Scope:
    """Parameters of one model file: name -> number, expression string, or quantity with a unit.
    Values are evaluated lazily (a parameter may refer to others); cycles are errors."""

    def __init__(self, raw: dict | None = None, label: str = "parameters"):
        self.raw = dict(raw or {})
        self.values: dict[str, float] = {}
        self.label = label
        self._busy: list[str] = []
        self._failed: dict[str, ExprError] = {}
        self._preparing = False

    def names(self) -> list[str]:
        return list(self.raw) + list(CONSTANTS)

    def set_value(self, name: str, value: float) -> None:
        self.raw[name] = value
        self.values[name] = value
        self._failed.clear()

    def get(self, name: str) -> float:
        if name in self.values:
            return self.values[name]
        if name not in self.raw:
            if name in CONSTANTS:
                return CONSTANTS[name]
            raise ExprError(
                f"unknown name '{name}'{did_you_mean(name, self.names())}; known: {_names_list(self.names())}"
            )
        if name in self._failed:
            raise self._failed[name]
        if name in self._busy:
            cyc = self._busy[self._busy.index(name) :] + [name]
            raise ExprError(f"parameters refer to each other in a cycle: {' -> '.join(cyc)}")
        if not self._busy and not self._preparing:
            self._preparing = True
            try:
                self._prepare(name)
            finally:
                self._preparing = False
        self._busy.append(name)
        try:
            v = value_of(self.raw[name], self, what=f"parameter '{name}'")
        except RecursionError:
            err = ExprError(f"parameter '{name}': parameters refer to each other too deeply")
            self._failed[name] = err
            raise err from None
        except ExprError as e:
            if not self._cycle_in(e):
                self._failed[name] = e
            raise
        finally:
            self._busy.pop()
        self.values[name] = v
        return v

    @staticmethod
    def _cycle_in(e: ExprError) -> bool:
        return "in a cycle" in str(e)

    def _deps(self, name: str) -> list[str]:
        raw = self.raw.get(name)
        if not isinstance(raw, str):
            return []
        try:
            expr, _unit = split_unit(raw)
            return sorted(names_in(parse(expr)))
        except (ExprError, UnitError):
            return []

    def _prepare(self, name: str) -> None:
        """Evaluate the parameters `name` depends on first, deepest first, without recursion, so a
        chain of hundreds of parameters (a = b + 1, b = c + 1, ...) needs no deep call stack."""
        state = {name: 1}
        order = []
        stack = [(name, iter(self._deps(name)))]
        while stack:
            n, it = stack[-1]
            for d in it:
                if d in self.values or d in self._failed or d not in self.raw or d in state:
                    continue  # known, a constant or unknown name, or visited (a cycle is reported later)
                state[d] = 1
                stack.append((d, iter(self._deps(d))))
                break
            else:
                stack.pop()
                order.append(n)
        for n in order[:-1]:
            try:
                self.get(n)
            except ExprError:
                pass  # cached in _failed (cycles are not: they are reported from where they start)


def _eval(node, scope: Scope) -> float:
    if isinstance(node, ast.Constant):
        try:
            return float(node.value)
        except OverflowError:
            raise ExprError(f"number too large: {node.value!r}") from None
    if isinstance(node, ast.Name):
        if scope is None:
            return _const(node.id)
        try:
            return scope.get(node.id)
        except DependencyError:
            raise
        except ExprError as e:
            if node.id in scope.raw and not Scope._cycle_in(e):
                raise DependencyError(f"depends on parameter '{node.id}', which is invalid") from None
            raise
    if isinstance(node, ast.BinOp):
        a, b = _eval(node.left, scope), _eval(node.right, scope)
        try:
            r = _BINOPS[type(node.op)](a, b)
        except ZeroDivisionError:
            raise ExprError(f"division by zero ({_fmt(a)} / {_fmt(b)})") from None
        except OverflowError:
            raise ExprError(f"numeric overflow ({_fmt(a)} ** {_fmt(b)})") from None
        if isinstance(r, complex):
            raise ExprError(f"complex result ({_fmt(a)} ** {_fmt(b)})")
        return float(r)
    if isinstance(node, ast.UnaryOp):
        return float(_UNOPS[type(node.op)](_eval(node.operand, scope)))
    if isinstance(node, ast.Call):
        return FUNCTIONS[node.func.id](*[_eval(a, scope) for a in node.args])
    raise ExprError(f"{type(node).__name__} is not allowed")  # unreachable after _check


def _const(name):
    if name in CONSTANTS:
        return CONSTANTS[name]
    raise ExprError(f"unknown name '{name}'; known: {', '.join(CONSTANTS)}")


def _eval_top(tree, scope):
    try:
        return _eval(tree, scope)
    except RecursionError:
        raise ExprError(f"expression nested deeper than {MAX_DEPTH} levels") from None


def evaluate(text: str, scope: Scope | None = None) -> float:
    """Evaluate an expression without unit."""
    return _eval_top(parse(text), scope)


def split_unit(text: str):
    """'<expression> [unit]' -> (expression text, unit text or None).

    >>> split_unit("83.5 ft"), split_unit("pi * D0**2 / 4"), split_unit("10kg m^2")
    (('83.5', 'ft'), ('pi * D0**2 / 4', None), ('10', 'kg m^2'))
    >>> split_unit("2.0e5 N/m"), split_unit("1.5e3 kg"), split_unit("1e-3kg")
    (('2.0e5', 'N/m'), ('1.5e3', 'kg'), ('1e-3', 'kg'))
    """
    s = text.strip()
    try:
        parse(s)
        return s, None
    except ExprError as first:
        m = _NUM_UNIT.match(s)
        if m:
            s = f"{m.group(1)} {m.group(2)}"
        toks = s.split()
        for k in range(1, len(toks)):
            unit = " ".join(toks[-k:])
            expr = " ".join(toks[:-k])
            try:
                parse_unit(unit)
            except UnitError:
                continue
            try:
                parse(expr)
            except ExprError:
                continue
            return expr, unit
        if len(toks) >= 2 and re.match(r"^[A-Za-z][A-Za-z0-9^/*]*$", toks[-1]):
            expr = " ".join(toks[:-1])
            try:
                parse(expr)
            except ExprError:
                raise first from None
            parse_unit(toks[-1])  # raises UnitError naming the unknown unit
        raise first


def quantity(text: str, scope: Scope | None):
    """Evaluate '<expression> [unit]' -> (value, unit or None); the value is in `unit` (not yet SI)."""
    expr, unit = split_unit(text)
    return _eval_top(parse(expr), scope), unit


def value_of(raw, scope: Scope, what: str = "value") -> float:
    """A parameter's value in SI: a number, an expression, or an expression with a unit."""
    if isinstance(raw, bool) or not isinstance(raw, (int, float, str)):
        raise ExprError(f"{what} must be a number or an expression string (got {raw!r})")
    if isinstance(raw, str):
        v, unit = quantity(raw, scope)
        if unit is not None:
            v = v * parse_unit(unit).scale
        return float(v)
    try:
        return float(raw)
    except OverflowError:
        raise ExprError(f"{what}: number too large") from None
