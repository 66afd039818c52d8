"""The handle of one utterance: its state, its result, `wait()` and `cancel()`.

An utterance goes queued -> (preparing -> ready) -> speaking -> finished, or ends early as
stopped (cancelled, or cut by `Head.stop`), error (it could not be prepared: the message is the
`error:` line the CLI would print) or fault (the head faulted while it spoke). The head's threads
move it along (`end` marks it ended, once); `wait()` blocks the caller until it has ended. It
knows nothing of the head: cancelling calls the `canceller` it was made with.
"""

from __future__ import annotations

import itertools
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from animatronic.head.chain import Reply
    from animatronic.head.prepare import Prepared

#: States after which nothing more happens to an utterance.
ENDED = frozenset({"finished", "stopped", "error", "fault"})

_ids = itertools.count(1)


@dataclass
class UtteranceResult:
    """What happened: the state it ended in and the stream's numbers."""

    state: str
    frames: int = 0              # frames sent
    late: int = 0
    skipped: int = 0
    latency_s: float | None = None     # request to first frame
    message: str = ""            # the error or fault line, when there is one
    sent_frames: list[int] = field(default_factory=list, repr=False)   # frame index of each goal sent


class Utterance:
    """A `say` or `play` request on a `Head`. Returned by `Head.say` / `Head.play`."""

    def __init__(self, canceller: Callable[["Utterance"], None], kind: str, request: dict[str, Any],
                 id: Any = None) -> None:
        # What cancelling asks of whoever queued it (`Head.cancel`): this module knows no head.
        self._canceller = canceller
        self.kind = kind                  # "say" or "play"
        self.request = request            # what to prepare (text, lang... or timings, wav)
        self.id = next(_ids) if id is None else id
        self.state = "queued"
        self.requested_at = time.monotonic()
        self.first_frame_at: float | None = None
        self.prepared: "Prepared | Reply | None" = None   # a Reply: a long one, in parts
        self.result: UtteranceResult | None = None
        self.error: BaseException | None = None   # why it could not be prepared
        self.cancelled = threading.Event()
        self._ended = threading.Event()

    def __repr__(self) -> str:
        return f"Utterance({self.id!r}, {self.kind}, {self.state})"

    @property
    def done(self) -> bool:
        return self._ended.is_set()

    def wait(self, timeout: float | None = None) -> UtteranceResult:
        """Block until the utterance has ended; its result (state finished, stopped, error or
        fault). Raises TimeoutError if it has not ended within `timeout` seconds."""
        if not self._ended.wait(timeout):
            raise TimeoutError(f"utterance {self.id!r} still {self.state} after {timeout} s")
        assert self.result is not None
        return self.result

    def cancel(self) -> None:
        """Stop it: if it is speaking the audio stops and the mouth goes to neutral within the
        speed limits; if it is still queued it will not be spoken. No effect once it has ended."""
        self._canceller(self)

    def end(self, result: UtteranceResult, announce: Callable[[], object] | None = None) -> bool:
        """Mark it ended (once), `announce()` its last event, then wake `wait()`; False if it had
        already ended. (The event comes first, so whoever waited has seen every event.)"""
        if self.result is not None:
            return False
        self.state = result.state
        self.result = result
        if self.prepared is not None:
            self.prepared.discard()
        try:
            if announce is not None:
                announce()
        finally:
            self._ended.set()
        return True
