"""The JSON-lines protocol of `animatronic serve` (docs/cli.md): requests in, events out.

One JSON object per line. A request is `{"id": ID, "op": OP, ...}` with OP one of say, play, stop,
status, reset, quit, hello; an event is `{"id": ID, "event": EVENT, ...}`. `parse` turns a line into a
`Request` whose fields are checked (types, no unknown keys), or raises `ProtocolError` with the id
when the line had one, so that the error event can carry it.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from typing import Any

#: op -> {field: (accepted types, required)}
FIELDS: dict[str, dict[str, tuple[tuple[type, ...], bool]]] = {
    "say": {"text": ((str,), True), "lang": ((str,), False), "voice": ((str,), False),
            "speed": ((int, float), False), "no_audio": ((bool,), False)},
    "play": {"timings": ((str,), False), "wav": ((str,), False), "text": ((str,), False),
             "audio_base64": ((str,), False), "timings_text": ((str,), False),
             "format": ((str,), False),
             "lang": ((str,), False), "no_audio": ((bool,), False), "no_check": ((bool,), False)},
    "stop": {"flush": ((bool,), False)},
    "status": {},
    "reset": {},
    "quit": {},
    # The first line of a connection when the server wants a token; harmless otherwise.
    "hello": {"token": ((str,), False)},
}


class ProtocolError(Exception):
    """A line that is not a valid request; `id` is its id when it had a usable one."""

    def __init__(self, message: str, id: Any = None) -> None:
        super().__init__(message)
        self.id = id


@dataclass
class Request:
    id: Any
    op: str
    fields: dict[str, Any]


def valid_id(value: Any) -> bool:
    return (isinstance(value, str) or (isinstance(value, int) and not isinstance(value, bool))) \
        and len(str(value)) <= 200


def parse(line: str | bytes) -> Request:
    """One line -> a checked Request; ProtocolError (with the id, if any) otherwise."""
    try:
        text = line.decode("utf-8") if isinstance(line, bytes) else line
        obj = json.loads(text)
    except UnicodeDecodeError:
        raise ProtocolError("malformed line: not UTF-8") from None
    except json.JSONDecodeError as e:
        raise ProtocolError(f"malformed line: not JSON ({e.msg} at column {e.colno})") from None
    if not isinstance(obj, dict):
        raise ProtocolError("malformed line: a request is a JSON object")
    rid = obj.get("id")
    if obj.get("op") == "hello" and "id" not in obj:
        rid = None                           # `hello` may come without an id
    elif not valid_id(rid):
        raise ProtocolError("request: 'id' must be a string or an integer" if "id" in obj
                            else "request: no 'id'")
    op = obj.get("op")
    if op not in FIELDS:
        raise ProtocolError(f"request: unknown op {op!r} (one of {', '.join(FIELDS)})"
                            if "op" in obj else "request: no 'op'", rid)
    spec = FIELDS[op]
    fields = {k: v for k, v in obj.items() if k not in ("id", "op")}
    for key, value in fields.items():
        if key not in spec:
            raise ProtocolError(f"{op}: unknown field {key!r}"
                                + (f" (fields: {', '.join(spec)})" if spec else ""), rid)
        types, _ = spec[key]
        if not isinstance(value, types) or (bool not in types and isinstance(value, bool)):
            names = {str: "a string", int: "a number", float: "a number", bool: "true or false"}
            kind = " or ".join(dict.fromkeys(names[t] for t in types))
            raise ProtocolError(f"{op}: {key!r} must be {kind}", rid)
        if isinstance(value, float) and not math.isfinite(value):
            raise ProtocolError(f"{op}: {key!r} must be finite", rid)
    for key, (_, required) in spec.items():
        if required and key not in fields:
            raise ProtocolError(f"{op}: {key!r} is required", rid)
    return Request(rid, op, fields)


def event(id: Any, name: str, **fields: Any) -> bytes:
    """One event line (UTF-8, newline-terminated)."""
    return (json.dumps({"id": id, "event": name, **fields}, ensure_ascii=False,
                       separators=(", ", ": ")) + "\n").encode("utf-8")
