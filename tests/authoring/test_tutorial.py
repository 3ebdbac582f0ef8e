"""docs/tutorial.md: every command of the tutorial runs, in order, in one fresh folder, and prints what the
tutorial shows.

The tutorial's console blocks hold ``$ command`` lines, each followed by the output it shows (stdout
and stderr as a terminal shows them: a line rewritten with carriage returns shows its last state). A
line ``...`` stands for omitted lines. Shown lines must appear in order; the words must match exactly and
the numbers to a relative 1e-4 (the spaces between them, which align a table's columns, are not
compared), except on lines with wall-clock figures (``wall``, ``runs/s``,
``created``), where only the words are compared.

After a change of the library's coefficients, refresh the numbers shown with
``python tests/authoring/test_tutorial.py --write`` (it keeps the lines chosen and rewrites their
numbers from a new run).
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
import tempfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
TUTORIAL = ROOT / "docs" / "tutorial.md"
NUM = re.compile(r"[-+]?(?:\d+\.\d*|\.\d+|\d+)(?:[eE][-+]?\d+)?")
VOLATILE = re.compile(r"wall|runs/s|created|Chromium|in \d+(\.\d+)? s\b")
MAX_SECONDS = 600


def blocks(text: str):
    """[(commands, [(command, [expected lines])])] of every ```console block, in order."""
    out = []
    for m in re.finditer(r"```console\n(.*?)```", text, re.S):
        cmds = []
        for line in m.group(1).splitlines():
            if line.startswith("$ "):
                cmds.append((line[2:], []))
            elif cmds:
                cmds[-1][1].append(line)
        out.append(cmds)
    return out


def terminal_lines(raw: str) -> list[str]:
    """What a terminal shows: the last carriage-return state of each line, trailing spaces removed."""
    return [
        ln.split("\r")[-1].rstrip()
        for ln in raw.replace("\r\n", "\n").split("\n")
        if ln.split("\r")[-1].strip()
    ]


def skeleton(line: str) -> str:
    # Runs of spaces are one: a table's columns shift when a number gains or loses a digit.
    return re.sub(r"\s+", " ", NUM.sub("#", line)).strip()


def same(expected: str, actual: str) -> bool:
    if skeleton(expected) != skeleton(actual):
        return False
    if VOLATILE.search(expected):
        return True
    for a, b in zip(NUM.findall(expected), NUM.findall(actual)):
        x, y = float(a), float(b)
        if not (x == y or abs(x - y) <= 1e-4 * max(abs(x), abs(y))):
            return False
    return True


def match(expected: list[str], actual: list[str]):
    """Indices in actual of the expected lines ('...' = any lines; other runs contiguous), or the
    first expected line that could not be matched."""
    runs, cur = [], []
    for e in expected:
        if e.strip() == "...":
            runs.append(cur)
            cur = []
        elif e.strip():
            cur.append(e.rstrip())
    runs.append(cur)
    pos, where = 0, []
    for k, run in enumerate(runs):
        if not run:
            continue
        anchored = k == 0 and expected and expected[0].strip() != "..."
        starts = [pos] if anchored else range(pos, len(actual) - len(run) + 1)
        for s in starts:
            if s + len(run) <= len(actual) and all(same(e, actual[s + i]) for i, e in enumerate(run)):
                where.extend(range(s, s + len(run)))
                pos = s + len(run)
                break
        else:
            return None, run[0]
    return where, None


def run(cmd: str, cwd: str) -> tuple[int, list[str]]:
    env = {
        **os.environ,
        "COLUMNS": "120",
        "PATH": os.path.dirname(sys.executable) + os.pathsep + os.environ["PATH"],
    }
    r = subprocess.run(
        ["bash", "-c", cmd],
        cwd=cwd,
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
        timeout=MAX_SECONDS,
    )
    return r.returncode, terminal_lines(r.stdout)


def test_tutorial_commands_run_and_print_what_it_shows(tmp_path):
    text = TUTORIAL.read_text(encoding="utf-8")
    bs = blocks(text)
    cmds = [c for b in bs for c in b]
    assert len(cmds) >= 12, "the tutorial has lost its commands"
    kinds = " ".join(c for c, _ in cmds)
    for step in (
        "kanemb new drop",
        "kanemb new reefed",
        "kanemb new cluster",
        "kanemb new dispersion",
        "kanemb sweep",
        "kanemb report",
    ):
        assert step in kinds, step
    for cmd, expected in cmds:
        code, lines = run(cmd, str(tmp_path))
        want_fail = any("exit status 2" in e for e in expected)
        assert (code == 2) if want_fail else (code == 0), f"$ {cmd}\n" + "\n".join(lines)
        shown = [e for e in expected if "exit status" not in e]
        where, missing = match(shown, lines)
        assert missing is None, f"$ {cmd}\nexpected line not printed: {missing!r}\nprinted:\n" + "\n".join(
            lines
        )
    # the file excerpts shown (```yaml blocks) are lines of the files the commands wrote
    written = {ln.rstrip() for p in tmp_path.rglob("*.yaml") for ln in p.read_text().splitlines()}
    for m in re.finditer(r"```yaml\n(.*?)```", text, re.S):
        for line in m.group(1).splitlines():
            if line.strip() in ("", "...") or "<path to" in line:
                continue
            assert line.rstrip() in written, f"the tutorial shows a line no written file holds: {line!r}"


def write() -> None:
    """Refresh the numbers of the tutorial's shown output from a new run (keeps the chosen lines)."""
    text = TUTORIAL.read_text(encoding="utf-8")
    with tempfile.TemporaryDirectory() as d:

        def fix(m):
            body = m.group(1).splitlines()
            out, i = [], 0
            while i < len(body):
                line = body[i]
                if not line.startswith("$ "):
                    out.append(line)
                    i += 1
                    continue
                j = i + 1
                while j < len(body) and not body[j].startswith("$ "):
                    j += 1
                exp = body[i + 1 : j]
                _, lines = run(line[2:], d)
                new = []
                k = 0
                for e in exp:
                    if e.strip() in ("...", "") or "exit status" in e:
                        new.append(e)
                        continue
                    while k < len(lines) and skeleton(lines[k]) != skeleton(e):
                        k += 1
                    if k == len(lines):
                        raise SystemExit(
                            f"$ {line[2:]}: no printed line like {e!r}; edit the tutorial by hand"
                        )
                    new.append(e if VOLATILE.search(e) else lines[k])
                    k += 1
                out.append(line)
                out.extend(new)
                i = j
            return "```console\n" + "\n".join(out) + "\n```"

        text = re.sub(r"```console\n(.*?)\n```", fix, text, flags=re.S)
    TUTORIAL.write_text(text, encoding="utf-8")
    print(f"rewrote {TUTORIAL}")


def test_matcher_is_strict():
    actual = ["wrote a.h5: 10 samples to t = 1.500 s", "x", "events (2)", "  0.5 s  line_stretch"]
    assert (
        match(["wrote a.h5: 10 samples to t = 1.5 s", "...", "  0.50001 s  line_stretch"], actual)[1] is None
    )
    assert match(["wrote a.h5: 10 samples to t = 1.6 s"], actual)[1] is not None
    assert match(["events (2)", "x"], actual)[1] is not None  # order matters
    assert match(["x", "events (2)"], actual)[1] is not None  # the first line is anchored without '...'
    assert same("in 2.8 s, 1.05 runs/s", "in 9.1 s, 0.3 runs/s") and not same("t = 2 s", "t = 3 s")
    # column alignment is not a word: a number one digit shorter shifts the columns after it
    assert same("  force      6528.59 N   at t = 0.85 s", "  force       6528.6 N   at t = 0.85 s")
    assert not same("  force  6528.59 N", "  force  6528.59 kN") and not same("force 1 N", "forces 1 N")


if __name__ == "__main__":  # pragma: no cover
    if "--write" in sys.argv:
        write()
    else:
        sys.exit(pytest.main([__file__, "-q"]))
