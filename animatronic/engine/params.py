"""Parameter files (docs/model.md, docs/cli.md "Parameter file"): loading, validation, lookup, writing back.

A file is validated once, here, into a `ParamSet` whose coefficients are one dense table
`table[coefficient, phoneme, channel]`, resolved through the lookup chain
channel level -> phoneme level -> `defaults` -> docs/model.md's default column.
Every error names the file, the phoneme and the key.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass, field, replace
from pathlib import Path
from collections.abc import Iterable
from typing import Any

import numpy as np
import yaml

from animatronic.errors import ConfigError
from animatronic.languages import DEFAULT_LANGUAGE, LANGUAGES, check_language
from animatronic.fileio import atomic_write
from animatronic.paths import shipped

#: Every per-phoneme, per-channel coefficient, in the order of `ParamSet.table`'s first axis.
COEFFICIENTS: tuple[str, ...] = (
    "target", "alpha", "theta_bw", "theta_fw", "c_bw", "c_fw", "resistance",
    "beta_bw", "beta_fw", "p_bw", "p_fw", "anchor",
)
#: docs/model.md's default column (target has none: it is required).
DEFAULTS: dict[str, float] = {
    "alpha": 1.0, "theta_bw": 15.0, "theta_fw": 15.0, "c_bw": 1.0, "c_fw": 1.0,
    "resistance": 0.97, "beta_bw": 0.0, "beta_fw": 0.0, "p_bw": 1.0, "p_fw": 1.0, "anchor": 0.5,
}
MODELS = ("cosi", "cohen-massaro")
SHAPES = ("look-ahead", "time-locked")
DEFAULT_CHANNELS = ("ULO", "LLO", "ULP", "LLP", "LW", "JO")
TOP_KEYS = ("model", "shape", "silence", "silence_max", "lead", "channels", "defaults", "aliases", "closures",
            "phonemes", "fapu")
#: The kinds of lip closure a parameter file may declare (`closures:`): which phones the shaping
#: stage must close on the robot (bilabial: the lips meet) or bring the lower lip to its target
#: (labiodental: the lower lip at the upper teeth).
CLOSURE_KINDS = ("bilabial", "labiodental")
#: The largest |lead| (s) a file may give: real lips lead the acoustic boundaries by tens of ms.
MAX_LEAD_S = 0.5
IDX = {name: i for i, name in enumerate(COEFFICIENTS)}


@dataclass(frozen=True)
class ParamSet:
    """A validated parameter file. `table[IDX[name], p, c]` is coefficient `name` of phoneme p, channel c."""

    path: str
    model: str
    shape: str
    channels: tuple[str, ...]
    phonemes: tuple[str, ...]
    table: np.ndarray
    aliases: dict[str, str] = field(default_factory=dict)  # label -> phoneme key
    silence: str | None = None
    silence_max: float | None = None
    closures: dict[str, str] = field(default_factory=dict)  # phoneme key -> closure kind
    fapu: dict[str, float] | None = None   # optional face units for FAP export (animatronic.fap.fapu)
    lead: float = 0.0      # s: the movement runs this far ahead of the timings (docs/model.md, "Lead")

    def coefficient(self, name: str) -> np.ndarray:
        """The (phonemes x channels) array of one coefficient."""
        return self.table[IDX[name]]

    def __post_init__(self) -> None:
        object.__setattr__(self, "_index", {ph: i for i, ph in enumerate(self.phonemes)})

    def phoneme_index(self, phoneme: str) -> int:
        return self._index[phoneme]  # type: ignore[attr-defined]

    def resolve_label(self, label: str) -> str | None:
        """The phoneme key a timing label names (itself or through `aliases`), or None."""
        if label in self._index:  # type: ignore[attr-defined]
            return label
        return self.aliases.get(label)

    def closure_kind(self, label: str) -> str | None:
        """'bilabial', 'labiodental' or None for a timing label (a phoneme key or an alias)."""
        ph = self.resolve_label(label)
        return None if ph is None else self.closures.get(ph)

    def with_table(self, table: np.ndarray) -> "ParamSet":
        """The same set with new coefficients (shape-checked only; used by the fitter)."""
        table = np.asarray(table, dtype=float)
        if table.shape != self.table.shape:
            raise ValueError(f"table shape {table.shape} != {self.table.shape}")
        return replace(self, table=table)

    def with_model(self, model: str) -> "ParamSet":
        if model not in MODELS:
            raise ConfigError(f"model: {model!r} is not one of {', '.join(MODELS)}")
        return replace(self, model=model)

    def select_channels(self, names: list[str] | tuple[str, ...]) -> "ParamSet":
        """The set restricted to some channels, in the order given."""
        missing = [n for n in names if n not in self.channels]
        if missing:
            raise ConfigError(f"{self.path}: no channel {', '.join(missing)} (channels: {', '.join(self.channels)})")
        idx = [self.channels.index(n) for n in names]
        return replace(self, channels=tuple(names), table=self.table[:, :, idx].copy())


# --------------------------------------------------------------------------- loading

class _Loader(getattr(yaml, "CSafeLoader", yaml.SafeLoader)):  # libyaml's parser: 20x faster
    """PyYAML's safe loader, refusing a key given twice in one mapping (YAML would silently keep
    the last, so a pasted-over phoneme would quietly vanish). Keys merged in with `<<` may still
    be overridden: that is what a merge is for."""

    def construct_mapping(self, node: yaml.MappingNode, deep: bool = False) -> dict:
        seen: set = set()
        for key_node, _ in node.value:
            if key_node.tag == "tag:yaml.org,2002:merge" or not isinstance(key_node, yaml.ScalarNode):
                continue
            key = key_node.value
            if key in seen:
                raise yaml.constructor.ConstructorError(
                    None, None, f"key {key!r} is given twice in one mapping", key_node.start_mark)
            seen.add(key)
        return super().construct_mapping(node, deep=deep)


def default_params_path(lang: str) -> Path:
    return shipped("params", f"{check_language(lang)}.yaml")


def load_default_params(lang: str = DEFAULT_LANGUAGE) -> ParamSet:
    return load_params(default_params_path(lang))


def shipped_set_knowing(labels: Iterable[str]) -> str | None:
    """The language of a shipped set that knows every one of `labels` (for an error's hint), if any."""
    wanted = list(labels)
    for lang in LANGUAGES:
        try:
            known = load_default_params(lang)
        except ConfigError:  # a damaged installation: no hint rather than a second error
            continue
        if all(known.resolve_label(label) is not None for label in wanted):
            return lang
    return None


def load_params(path: str | os.PathLike[str]) -> ParamSet:
    """Read and validate a parameter file; ConfigError naming file, phoneme and key on any fault."""
    name = str(path)
    try:
        with open(path, "rb") as f:
            raw = f.read()
    except OSError as e:
        raise ConfigError(f"{name}: cannot read parameter file: {e.strerror or e}") from None
    try:
        doc = yaml.load(raw.decode("utf-8"), Loader=_Loader)  # noqa: S506 (a SafeLoader)
    except UnicodeDecodeError as e:
        raise ConfigError(f"{name}: not UTF-8 text (byte {e.start})") from None
    except yaml.YAMLError as e:
        mark = getattr(e, "problem_mark", None)
        where = f"{name}:{mark.line + 1}" if mark is not None else name
        raise ConfigError(f"{where}: not valid YAML: {getattr(e, 'problem', None) or e}") from None
    return parse_params(doc, name)


def parse_params(doc: Any, name: str = "<params>") -> ParamSet:
    """Validate an already-parsed parameter document (see `load_params`)."""
    if not isinstance(doc, dict):
        raise ConfigError(f"{name}: a parameter file is a mapping with keys {', '.join(TOP_KEYS)}")
    for key in doc:
        if key not in TOP_KEYS:
            raise ConfigError(f"{name}: unknown key {key!r} (allowed: {', '.join(TOP_KEYS)})")

    model = doc.get("model", "cosi")
    if model not in MODELS:
        raise ConfigError(f"{name}: model: {model!r} is not one of {', '.join(MODELS)}")
    shape = doc.get("shape", "look-ahead")
    if shape not in SHAPES:
        raise ConfigError(f"{name}: shape: {shape!r} is not one of {', '.join(SHAPES)}")

    channels = _channels(doc.get("channels", list(DEFAULT_CHANNELS)), name)
    defaults = _coefficients(doc.get("defaults") or {}, name, "defaults", "defaults")

    phon_doc = doc.get("phonemes")
    if not isinstance(phon_doc, dict) or not phon_doc:
        raise ConfigError(f"{name}: phonemes: a non-empty mapping of phoneme -> coefficients is required")
    phonemes: list[str] = []
    table = np.empty((len(COEFFICIENTS), len(phon_doc), len(channels)))
    for p, (key, body) in enumerate(phon_doc.items()):
        ph = _phoneme_key(key, name)
        phonemes.append(ph)
        table[:, p, :] = _phoneme_table(ph, body, channels, defaults, name)

    aliases = _aliases(doc.get("aliases") or {}, phonemes, name)
    closures = _closures(doc.get("closures"), phonemes, aliases, name)
    silence = doc.get("silence")
    if silence is not None:
        silence = str(silence)
        if silence not in phonemes:
            raise ConfigError(f"{name}: silence: {silence!r} is not a phoneme of this file")
    silence_max = doc.get("silence_max")
    if silence_max is not None:
        silence_max = _number(silence_max, name, "silence_max", "silence_max")
        if silence_max <= 0:
            raise ConfigError(f"{name}: silence_max: must be positive seconds, got {silence_max}")
        if silence is None:
            raise ConfigError(f"{name}: silence_max: needs `silence` to name the silence phoneme")
    lead = 0.0
    if doc.get("lead") is not None:
        lead = _number(doc["lead"], name, "lead", "lead")
        if not -MAX_LEAD_S <= lead <= MAX_LEAD_S:
            raise ConfigError(f"{name}: lead: must be seconds between -{MAX_LEAD_S:g} and {MAX_LEAD_S:g}, got {lead}")
    fapu = None
    if doc.get("fapu") is not None:
        from animatronic.fap.fapu import FAPUValueError, fapu_from_mapping
        try:
            fapu = fapu_from_mapping(doc["fapu"])
        except FAPUValueError as e:
            raise ConfigError(f"{name}: fapu: {e}") from None
    return ParamSet(path=name, model=model, shape=shape, channels=channels, phonemes=tuple(phonemes),
                    table=table, aliases=aliases, silence=silence, silence_max=silence_max,
                    closures=closures, fapu=fapu, lead=lead)


def _channels(value: Any, name: str) -> tuple[str, ...]:
    if not isinstance(value, list) or not value or not all(isinstance(c, str) and c for c in value):
        raise ConfigError(f"{name}: channels: a non-empty list of channel names is required")
    if len(set(value)) != len(value):
        dup = next(c for c in value if value.count(c) > 1)
        raise ConfigError(f"{name}: channels: {dup!r} is listed twice")
    clash = [c for c in value if c in COEFFICIENTS]
    if clash:
        raise ConfigError(f"{name}: channels: {clash[0]!r} is a coefficient name, not a channel")
    return tuple(value)


def _phoneme_key(key: Any, name: str) -> str:
    if isinstance(key, bool) or not isinstance(key, (str, int)):
        # YAML 1.1 reads unquoted yes/no/on/off as booleans: the user meant a label.
        raise ConfigError(f"{name}: phoneme {key!r}: the key is not text; quote it (e.g. \"{key}\")")
    return str(key)


def _number(value: Any, name: str, where: str, key: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ConfigError(f"{name}: {where}: {key}: {value!r} is not a number")
    v = float(value)
    if not math.isfinite(v):
        raise ConfigError(f"{name}: {where}: {key}: {value!r} is not finite")
    return v


#: Upper bounds beyond docs/model.md's validity rules, far outside any face: they keep every term of
#: F finite (|tau|^c, (tau/g)^p, T * S) for any input the engine accepts, so no output is NaN or inf.
MAX_EXPONENT = 20.0
MAX_MAGNITUDE = 1e6


def _check_range(coef: str, v: float, name: str, where: str) -> None:
    bad = None
    if coef in ("theta_bw", "theta_fw") and v < 0:
        bad = "must not be negative"
    elif coef in ("alpha", "c_bw", "c_fw", "p_bw", "p_fw") and v <= 0:
        bad = "must be positive"
    elif coef in ("c_bw", "c_fw", "p_bw", "p_fw") and v > MAX_EXPONENT:
        bad = f"is above {MAX_EXPONENT:g}, which no movement needs and which overflows"
    elif abs(v) > MAX_MAGNITUDE:
        bad = f"is beyond +-{MAX_MAGNITUDE:g}"
    elif coef == "resistance" and not 0.0 <= v <= 1.0:
        bad = "must lie in [0, 1]"
    elif coef == "anchor" and not 0.0 <= v <= 1.0:
        # Outside [0, 1] the target instant leaves its segment and target instants stop being ordered.
        bad = "must lie in [0, 1] (a fraction of the segment)"
    if bad:
        raise ConfigError(f"{name}: {where}: {coef}: {v:g} {bad}")


def _coefficients(body: Any, name: str, where: str, level: str) -> dict[str, float]:
    """A mapping of coefficient -> value, every key known and every value valid."""
    if not isinstance(body, dict):
        raise ConfigError(f"{name}: {where}: expected a mapping of coefficients, got {body!r}")
    out: dict[str, float] = {}
    for key, value in body.items():
        if key not in COEFFICIENTS:
            raise ConfigError(f"{name}: {where}: unknown key {key!r} (coefficients: {', '.join(COEFFICIENTS)})")
        v = _number(value, name, where, key)
        _check_range(key, v, name, where)
        out[key] = v
    return out


def _phoneme_table(ph: str, body: Any, channels: tuple[str, ...], defaults: dict[str, float],
                   name: str) -> np.ndarray:
    """The (coefficients x channels) block of one phoneme, resolved through the lookup chain."""
    where = f"phoneme {ph!r}"
    if body is None:
        body = {}
    if not isinstance(body, dict):
        raise ConfigError(f"{name}: {where}: expected a mapping of channels and coefficients, got {body!r}")
    phon_level: dict[str, float] = {}
    chan_level: dict[str, dict[str, float]] = {}
    for key, value in body.items():
        if key in COEFFICIENTS:
            v = _number(value, name, where, key)
            _check_range(key, v, name, where)
            phon_level[key] = v
        elif key in channels:
            cw = f"{where}: channel {key}"
            if isinstance(value, dict):
                chan_level[key] = _coefficients(value, name, cw, "channel")
            else:
                v = _number(value, name, cw, "target")
                _check_range("target", v, name, cw)
                chan_level[key] = {"target": v}
        elif isinstance(key, str) and key.isupper():
            raise ConfigError(f"{name}: {where}: channel {key!r} is not in channels ({', '.join(channels)})")
        else:
            raise ConfigError(f"{name}: {where}: unknown key {key!r} "
                              f"(channels: {', '.join(channels)}; coefficients: {', '.join(COEFFICIENTS)})")
    block = np.empty((len(COEFFICIENTS), len(channels)))
    for c, ch in enumerate(channels):
        own = chan_level.get(ch, {})
        for k, coef in enumerate(COEFFICIENTS):
            for level in (own, phon_level, defaults, DEFAULTS):
                if coef in level:
                    block[k, c] = level[coef]
                    break
            else:
                raise ConfigError(f"{name}: {where}: channel {ch}: target: missing "
                                  f"(give it on the channel, the phoneme or in defaults)")
    return block


def _label_list(labels: Any, where: str, what: str) -> list[str]:
    """A YAML list of labels (or one label) as text; YAML's booleans and mappings refused."""
    if isinstance(labels, (str, int)) and not isinstance(labels, bool):
        labels = [labels]
    if not isinstance(labels, list):
        raise ConfigError(f"{where}: expected a list of {what}")
    for label in labels:
        if isinstance(label, bool) or not isinstance(label, (str, int, float)):
            raise ConfigError(f"{where}: label {label!r} is not text; quote it")
    return [str(label) for label in labels]


def _aliases(doc: Any, phonemes: list[str], name: str) -> dict[str, str]:
    if not isinstance(doc, dict):
        raise ConfigError(f"{name}: aliases: expected a mapping of phoneme -> list of labels")
    known = set(phonemes)
    out: dict[str, str] = {}
    for key, labels in doc.items():
        ph = _phoneme_key(key, name)
        if ph not in known:
            raise ConfigError(f"{name}: aliases: {ph!r} is not a phoneme of this file")
        for label in _label_list(labels, f"{name}: aliases: {ph}", "labels"):
            if label in known and label != ph:
                raise ConfigError(f"{name}: aliases: {ph}: label {label!r} is itself a phoneme")
            if label in out and out[label] != ph:
                raise ConfigError(f"{name}: aliases: {ph}: label {label!r} is already an alias of {out[label]!r}")
            out[label] = ph
    return out


def _closures(doc: Any, phonemes: list[str], aliases: dict[str, str], name: str) -> dict[str, str]:
    """`closures: {bilabial: [p, b, m], labiodental: [f, v]}` -> phoneme key -> kind."""
    if doc is None:
        return {}
    if not isinstance(doc, dict):
        raise ConfigError(f"{name}: closures: expected a mapping like {{bilabial: [p, b, m], labiodental: [f, v]}}")
    known = set(phonemes)
    out: dict[str, str] = {}
    for kind, labels in doc.items():
        if kind not in CLOSURE_KINDS:
            raise ConfigError(f"{name}: closures: {kind!r} is not a closure kind ({', '.join(CLOSURE_KINDS)})")
        for label in _label_list(labels, f"{name}: closures: {kind}", "phonemes"):
            ph = label if label in known else aliases.get(label)
            if ph is None:
                raise ConfigError(f"{name}: closures: {kind}: {label!r} is not a phoneme of this file")
            if ph in out and out[ph] != kind:
                raise ConfigError(f"{name}: closures: {kind}: {label!r} is already {out[ph]}")
            out[ph] = kind
    return out


# --------------------------------------------------------------------------- writing

def to_document(ps: ParamSet) -> dict[str, Any]:
    """A complete, explicit parameter document: every coefficient of every phoneme and channel."""
    aliases: dict[str, list[str]] = {}
    for label, ph in ps.aliases.items():
        aliases.setdefault(ph, []).append(label)
    doc: dict[str, Any] = {"model": ps.model, "shape": ps.shape}
    if ps.silence is not None:
        doc["silence"] = ps.silence
    if ps.silence_max is not None:
        doc["silence_max"] = ps.silence_max
    if ps.lead:
        doc["lead"] = ps.lead
    doc["channels"] = list(ps.channels)
    if ps.fapu:
        doc["fapu"] = dict(ps.fapu)
    if aliases:
        doc["aliases"] = aliases
    if ps.closures:
        doc["closures"] = {kind: [ph for ph, k in ps.closures.items() if k == kind]
                           for kind in CLOSURE_KINDS if kind in ps.closures.values()}
    phonemes: dict[str, Any] = {}
    for p, ph in enumerate(ps.phonemes):
        phonemes[ph] = {ch: {coef: _clean(ps.table[k, p, c]) for k, coef in enumerate(COEFFICIENTS)}
                        for c, ch in enumerate(ps.channels)}
    doc["phonemes"] = phonemes
    return doc


def _clean(v: float) -> float | int:
    """Integers print as integers; floats keep every digit (YAML floats round-trip exactly)."""
    v = float(v)
    return int(v) if v.is_integer() and abs(v) < 1e15 else v


def dump_params(ps: ParamSet, path: str | os.PathLike[str], comment: str = "") -> None:
    """Write `ps` as a complete parameter file (atomically) that `load_params` reads back equal."""
    text = yaml.safe_dump(to_document(ps), sort_keys=False, allow_unicode=True, width=120)
    header = "".join(f"# {line}\n" if line else "#\n" for line in comment.splitlines())
    with atomic_write(path) as f:
        f.write(header + text)
