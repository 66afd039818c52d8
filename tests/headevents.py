"""The `Head`'s event callback as the head tests record it: every (uid, name, fields) in order."""

from __future__ import annotations

import threading


class Events:
    """An `on_event` callback that keeps what it was told (the head calls it from its threads)."""

    def __init__(self) -> None:
        self.rows: list[tuple[object, str, dict]] = []
        self.lock = threading.Lock()

    def __call__(self, uid, name, fields) -> None:
        with self.lock:
            self.rows.append((uid, name, fields))

    def of(self, uid) -> list[str]:
        return [n for u, n, _ in self.rows if u == uid]

    def field(self, uid, name, key):
        return next(f[key] for u, n, f in self.rows if u == uid and n == name)
