"""The languages the shipped parameter sets speak: the one list every command, the head and the
engine read (a new shipped set `config/params/<lang>.yaml` is added here, once)."""

from __future__ import annotations

from animatronic.errors import ConfigError

#: Languages with a shipped parameter set, in the order `--help` and messages list them.
LANGUAGES: tuple[str, ...] = ("it", "en")
#: The language of every command and of `Head` when none is named.
DEFAULT_LANGUAGE = "it"


def check_language(lang: str, what: str = "--lang") -> str:
    """`lang` when it is one of LANGUAGES; a ConfigError naming `what` (the option or field) otherwise."""
    if lang not in LANGUAGES:
        raise ConfigError(f"{what}: {lang!r} is not one of {', '.join(LANGUAGES)}")
    return lang
