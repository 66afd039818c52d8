"""The project's exception family. Only the CLI turns these into `error: ` lines.

Raise the most specific class; put the file (and line, where there is one) or the option in the
message, since the message is exactly what the user sees after `error: `.
"""

from __future__ import annotations


class AnimatronicError(Exception):
    """Base of every error the user is meant to see as one `error: ` line (exit 2)."""

    exit_code = 2


class ConfigError(AnimatronicError):
    """A parameter file, robot file or option value is invalid."""


class TimingError(AnimatronicError):
    """A timing/label file is malformed, or names labels the parameter set does not know."""


class TTSError(AnimatronicError):
    """The speech synthesiser is missing, failed, or timed out."""


class BusError(AnimatronicError):
    """A port does not open, or a bus transaction fails outside of streaming."""


class FaultError(AnimatronicError):
    """A fault while hardware was moving (lost servo, hardware error, bus error).

    Raised only after the servos that still answer were brought to their safe pose; exit 1.
    """

    exit_code = 1


class Stopped(KeyboardInterrupt):
    """SIGINT (Ctrl-C), SIGTERM or SIGHUP: "stop safely now".

    A KeyboardInterrupt subclass, so every path that brings the servos to rest on Ctrl-C runs for
    all three. Raised by the handlers `animatronic.signals.install` sets; exit status 128 + signal.
    """

    def __init__(self, signum: int) -> None:
        import signal
        self.signum = int(signum)
        super().__init__(signal.Signals(self.signum).name)

    @property
    def exit_code(self) -> int:
        return 128 + self.signum
