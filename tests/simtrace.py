"""Reading what the simulated servos received, from a simulator trace (docs/cli.md, Trace CSV)."""

from __future__ import annotations

import csv
import math
from collections.abc import Iterable
from pathlib import Path

from animatronic.cli import main

REPO = Path(__file__).resolve().parents[1]


def stream_trace(robot: str, path: Path) -> list[tuple[float, int, str, float]]:
    """Stream docs/papa.segs with no audio to the shipped robot file `robot` (config/robots/) on
    the simulator, tracing to `path`: its rows as (time_s, servo, command, value)."""
    assert main(["stream", str(REPO / "docs" / "papa.segs"), "--robot",
                 str(REPO / "config" / "robots" / robot), "--no-audio",
                 "--trace", str(path)]) == 0
    with open(path, newline="") as f:
        return [(float(r["time_s"]), int(r["servo"]), r["command"], float(r["value"]))
                for r in csv.DictReader(f)]


def goal_jumps(rows: Iterable[tuple[float, int, str, float]], servo: int, step: float,
               rate_hz: float) -> list[str]:
    """The goals `servo` took that moved more than `step` from the one before: a breach of the
    speed limit, each as a line for an assertion message. Rows are in the trace's order.

    One thing excuses a longer step, and the trace says when: the servo's watchdog tripped
    (`watchdog_expired`: goals reached it late, the firmware refused them and froze the servo).
    The stream's goals moved on by at most `step` a frame meanwhile, and after the re-arm it
    steps on from where the servo froze; so the first goal taken after a trip may be as far from
    the last one taken as the frames in between allow, and no further."""
    last: tuple[float, int] | None = None
    tripped = False
    jumps: list[str] = []
    for t, sid, command, value in rows:
        if int(sid) != servo:
            continue
        if command == "watchdog_expired":
            tripped = True
        elif command == "goal":
            v = int(value)
            if last is not None:
                allowed = step * (1 + math.ceil((float(t) - last[0]) * rate_hz)) if tripped else step
                if abs(v - last[1]) > allowed:
                    jumps.append(f"servo {servo}: {last[1]} -> {v} at {float(t):.3f} s "
                                 f"(at most {allowed:g}{' after a watchdog trip' if tripped else ''})")
            last, tripped = (float(t), v), False
    return jumps
