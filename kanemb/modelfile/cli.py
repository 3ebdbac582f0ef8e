"""Entry points for `kanemb check MODEL.yaml [--set K=V ...]` and `kanemb schema`."""

from __future__ import annotations

import sys

from kanemb.modelfile.loader import check_file
from kanemb.modelfile.schema import schema_text


def check_main(path, sets: list[str] | None = None) -> int:
    """Validate a model file; print every message to stderr. Returns 0 if valid, 2 otherwise."""

    try:
        msgs = check_file(path, list(sets or []))
    except Exception as e:  # never a traceback for the user; the message says what happened
        msgs = [f"{path}:1:1: (model): internal error while checking the model: {type(e).__name__}: {e}"]
    for m in msgs:
        print(m, file=sys.stderr)
    if not msgs:
        print(f"{path}: ok", file=sys.stderr)
    return 2 if msgs else 0


def schema_main() -> int:
    """Print the JSON Schema of model files to stdout."""

    sys.stdout.write(schema_text())
    return 0
