"""Events: a condition on time or a recorded signal, and actions that change the model between segments.

Condition grammar: ``<signal> <op> <number>`` with op one of < <= > >=, where signal is ``time`` or
``bodies.<body>.<position|velocity|angular_velocity>[i]``, ``bodies.<body>.altitude`` (CM z),
``bodies.<body>.speed``, ``joints.<joint>.<q|u>[i]``, ``forces.<force>.<channel>[i]``.
The event fires when the condition becomes true (at the start of the run if it already is), located to
the integrator's event tolerance; it fires once unless `repeat` is true.

Actions (a list; each a one-key mapping):
  stop: <reason>                        end the run
  lock: <joint> / unlock: <joint>       freeze or free a joint's speeds
  release: <joint>                      replace the joint by a free joint (the child flies on its own)
  remove: <body>                        drop a body, its subtree and the forces on them
  set: {forces.<f>.<param>: value}      switch a force parameter; value may be a number, 'time', or a signal

>>> e = Event("ground", condition="bodies.payload.altitude <= 0", actions=[{"stop": "ground"}])
>>> e.signal, e.op, e.threshold
('bodies.payload.altitude', '<=', 0.0)
"""

from __future__ import annotations

import re

from kanemb.description.errors import ModelError, did_you_mean
from kanemb.description.params import REQUIRED, Param, ParamTable

EVENT_TABLE = ParamTable(
    "event",
    [
        Param(
            "condition",
            "str",
            REQUIRED,
            "",
            "'<signal> <op> <number>', e.g. 'bodies.payload.altitude <= 0' or 'time >= 5'.",
        ),
        Param("actions", "list", [], "", "Actions: stop, lock, unlock, release, remove, set."),
        Param("repeat", "bool", False, "", "Fire at every crossing, not only the first."),
        Param("detail", "str", "", "", "Text recorded with the event."),
    ],
    doc="A condition and the actions to take when it becomes true.",
)
ACTIONS = ("stop", "lock", "unlock", "release", "remove", "set")
_COND = re.compile(r"^\s*([A-Za-z_][\w\.\[\]]*)\s*(<=|>=|<|>)\s*(\S.*?)\s*$")


class Event:
    """An event: condition (see module doc) and actions."""

    def __init__(self, name: str, **values):
        self.name = name
        v = EVENT_TABLE.resolve(values, item=name)
        m = _COND.match(v["condition"])
        if not m:
            raise ModelError(
                f"event '{name}': condition must be '<signal> <op> <number>' with op one of <, <=, >, >= (got {v['condition']!r})"
            )
        self.signal, self.op = m.group(1), m.group(2)
        try:
            self.threshold = float(m.group(3))
        except ValueError:
            raise ModelError(
                f"event '{name}': the right side of the condition must be a number (got {m.group(3)!r})"
            ) from None
        self.condition = v["condition"]
        self.repeat = v["repeat"]
        self.detail = v["detail"]
        self.actions = []
        for a in v["actions"]:
            if not isinstance(a, dict) or len(a) != 1:
                raise ModelError(
                    f"event '{name}': each action must be a one-key mapping such as {{lock: riser_swing}} (got {a!r})"
                )
            ((k, val),) = a.items()
            if k not in ACTIONS:
                raise ModelError(
                    f"event '{name}': unknown action '{k}'{did_you_mean(k, ACTIONS)}; allowed: {', '.join(ACTIONS)}"
                )
            if k == "set" and not isinstance(val, dict):
                raise ModelError(
                    f"event '{name}': 'set' takes a mapping {{forces.<name>.<param>: value}} (got {val!r})"
                )
            self.actions.append((k, val))

    @property
    def direction(self) -> int:
        """-1 when the event fires on the signal going below the threshold, +1 going above."""
        return -1 if self.op in ("<", "<=") else 1

    def __repr__(self) -> str:
        return f"Event({self.name!r}, {self.condition!r})"
