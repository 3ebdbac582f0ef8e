"""Errors raised for invalid models, and helpers to make their messages useful."""

from __future__ import annotations

import difflib
import functools
from collections.abc import Iterable


class ModelError(ValueError):
    """An invalid model: the message names the item and says what is allowed.

    `where` is an optional location string ("file.yaml:12:5 bodies.payload.mass") that the model-file
    layer fills in; several errors may be collected in `errors`.
    """

    def __init__(self, message: str, where: str = "", errors: list | None = None):
        self.message = message
        self.where = where
        self.errors = errors or []
        super().__init__(f"{where}: {message}" if where else message)


class SimulationError(RuntimeError):
    """The integration failed (non-finite state, step size underflow, singular mass matrix)."""


def did_you_mean(word: str, choices: Iterable[str]) -> str:
    """Return " (did you mean 'x'?)" for the closest choice, or "".

    >>> did_you_mean("mas", ["mass", "inertia"])
    " (did you mean 'mass'?)"
    """
    return _closest(str(word), tuple(str(c) for c in choices))


@functools.lru_cache(maxsize=1024)
def _closest(word: str, choices: tuple) -> str:
    # kept: a model's load asks the same questions each time (a name that is not a parameter)
    m = difflib.get_close_matches(word, list(choices), n=1, cutoff=0.6)
    return f" (did you mean '{m[0]}'?)" if m else ""
