"""Step 3 of `animatronic calibrate`: write measured values back into the user's robot file.

Only the servo's `calibration`, `limits`, `neutral` and (when measured or typed) the keys of its
`dynamics` block change; the user's comments, key order and
the rest of the file stay as they were (ruamel.yaml round trip). The new text is validated by the
one loader before it replaces the file, and it replaces it atomically: a failure leaves the old
file untouched.
"""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from animatronic.errors import ConfigError
from animatronic.fileio import atomic_path
from calib.robot import Robot, load_robot
from calib.yamlio import dump_yaml, flow_list, read_yaml


def _trailing_block_comment(seq: Any) -> Any:
    """The full-line comments that follow a sequence's last item (ruamel keeps them on that item)."""
    if not len(seq):
        return None
    entry = seq.ca.items.get(len(seq) - 1)
    token = entry[0] if entry else None
    if token is None or "\n" not in token.value.rstrip("\n"):
        return None
    _, rest = token.value.split("\n", 1)       # drop the old point's own end-of-line comment
    token.value = "\n" + rest
    return token


def _format_mm(mm: float) -> float:
    """A typed or computed mm value without binary noise (0.3, not 0.30000000000000004).

    Ten significant digits keep everything a user can type from calipers (12.345, 10.001 and 10.004
    stay distinct points) while dropping the float noise of arithmetic on the way."""
    return float(f"{mm:.10g}")


def update_servo(doc: Any, name: str, points: Sequence[tuple[float, int]], limits: tuple[int, int],
                 neutral: int, dynamics: Mapping[str, float] | None = None) -> None:
    """Set one servo's calibration points (sorted by mm), limits, neutral and the `dynamics` keys
    given in a round-trip document."""
    from ruamel.yaml.comments import CommentedSeq
    node = doc["servos"][name]
    points = sorted(points)
    old = node.get("calibration")
    if isinstance(old, CommentedSeq):
        # Refill the user's own list, so the comments around it (after `calibration:`, and the
        # full-line ones before the next key) stay; the old points' own comments go with them.
        trailing = _trailing_block_comment(old)
        del old[:]
        old.ca.items.clear()
        seq = old
    else:
        trailing, seq = None, CommentedSeq()
        node["calibration"] = seq
    for mm, u in points:
        seq.append(flow_list([_format_mm(mm), int(u)]))
    for i, (mm, u) in enumerate(points):
        if mm == 0.0 and u == neutral:
            seq.yaml_add_eol_comment("rest pose (neutral)", i)
    if trailing is not None:
        last = len(seq) - 1
        entry = seq.ca.items.get(last)
        if entry and entry[0] is not None:
            entry[0].value = entry[0].value.rstrip("\n") + trailing.value
        else:
            seq.ca.items[last] = [trailing, None, None, None]
    if "limits" in node and hasattr(node["limits"], "__setitem__") and len(node["limits"]) == 2:
        node["limits"][0], node["limits"][1] = int(limits[0]), int(limits[1])
    else:
        node["limits"] = flow_list([int(limits[0]), int(limits[1])])
    if "neutral" in node:
        node["neutral"] = int(neutral)
    else:
        keys = list(node)
        node.insert(keys.index("limits") + 1, "neutral", int(neutral))
    if dynamics:
        block = node.get("dynamics")
        if not hasattr(block, "__setitem__"):
            from ruamel.yaml.comments import CommentedMap
            block = CommentedMap()           # block style, as docs/cli.md's example writes it
            node["dynamics"] = block
        for key, value in dynamics.items():
            block[key] = value


def write_robot(path: str | os.PathLike[str], doc: Any, channels: Sequence[str] | None = None) -> Robot:
    """Validate the document with the one loader, then atomically replace `path` with it."""
    text = dump_yaml(doc)
    target = Path(path)
    with atomic_path(target) as tmp:
        tmp.write_text(text, encoding="utf-8")
        try:
            robot = load_robot(tmp, channels=channels)
        except ConfigError as e:
            raise ConfigError(str(e).replace(str(tmp), str(target))) from None
    return load_robot(target, channels=channels)


def save_servo(path: str | os.PathLike[str], name: str, points: Sequence[tuple[float, int]],
               limits: tuple[int, int], neutral: int, channels: Sequence[str] | None = None,
               dynamics: Mapping[str, float] | None = None) -> Robot:
    """Read `path`, update servo `name`, validate and write it back. Returns the reloaded robot."""
    doc = read_yaml(path)
    update_servo(doc, name, points, limits, neutral, dynamics)
    return write_robot(path, doc, channels)
