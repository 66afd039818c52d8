"""Phone-set maps: relabel foreign label sets into the labels of the shipped parameter sets.

    segments = map_labels(segments, phoneset="espeak-it")

A phone set is a YAML file in config/phonesets/ (or any path), documented in its comments:

    name: espeak-it
    target: it              # the shipped parameter set whose labels the values are (params/it.yaml)
    stress_prefix: "'"      # optional: a label `'X` is X, stressed
    stressed: {a: a1}       # optional: the first mapped label found here takes its stressed form
    by_type: {vowel: a}     # optional (espeak sets): labels for a switched-to language's
                            # phonemes the map lacks, by espeak phoneme type
    map:
      a: a                  # one label
      aU: [a, u]            # several: the segment is split into equal parts
      "@-": null            # none: the segment is absorbed by its neighbour (see below)

A segment mapped to null is absorbed by the next segment when that one starts where it ends,
else by the previous one when that one ends where it starts, else it is dropped (a gap, which
the engine fills with silence): absorbing keeps the timeline free of gaps a transient phone
(espeak's epenthetic `@-`, TIMIT's glottal `q`) would otherwise turn into silence.

An unmapped label is an error listing every unknown label and where each first occurs, unless a
`fallback` label is given, which then replaces them all.
"""

from __future__ import annotations

import os
from dataclasses import replace
from functools import lru_cache
from pathlib import Path

from animatronic.errors import ConfigError, TimingError
from animatronic.segments import Segment
from animatronic.timings.base import shown

PHONESETS = ("festival-it", "festival-en", "espeak-it", "espeak-en", "mocha", "timit", "arpabet",
             "polly-it", "polly-en", "rhubarb-it", "rhubarb-en")


class PhoneSet:
    """A loaded map: `name`, `target` language, and `labels_for(label)`."""

    def __init__(self, name: str, target: str, mapping: dict[str, tuple[str, ...]],
                 stress_prefix: str | None, stressed: dict[str, str], path: str,
                 by_type: dict[str, str] | None = None):
        self.name, self.target, self.mapping = name, target, mapping
        self.stress_prefix, self.stressed, self.path = stress_prefix, stressed, path
        self.by_type = by_type or {}

    def labels_for(self, label: str) -> tuple[str, ...] | None:
        """The target labels for `label` (() = absorbed), or None when the set does not know it."""
        if label in self.mapping:
            return self.mapping[label]
        prefix = self.stress_prefix
        if prefix and label.startswith(prefix) and label[len(prefix):] in self.mapping:
            labels = list(self.mapping[label[len(prefix):]])
            for i, target in enumerate(labels):
                if target in self.stressed:
                    labels[i] = self.stressed[target]
                    break
            return tuple(labels)
        return None


def phoneset_path(phoneset: str | os.PathLike[str]) -> Path:
    name = os.fspath(phoneset)
    if name in PHONESETS:
        from animatronic.paths import shipped
        return shipped("phonesets", f"{name}.yaml")
    path = Path(name)
    if path.suffix in (".yaml", ".yml") and path.is_file():
        return path
    raise ConfigError(f"--phoneset: {name!r} is neither a shipped phone set "
                      f"({', '.join(PHONESETS)}) nor a YAML file")


@lru_cache(maxsize=32)
def _load(path: Path) -> PhoneSet:
    import yaml

    where = str(path)
    try:
        doc = yaml.safe_load(path.read_text(encoding="utf-8"))
    except OSError as e:
        raise ConfigError(f"{where}: cannot read: {e.strerror or e}") from None
    except (yaml.YAMLError, UnicodeDecodeError) as e:
        line = getattr(getattr(e, "problem_mark", None), "line", None)
        raise ConfigError(f"{where}{f':{line + 1}' if line is not None else ''}: not valid YAML") from None
    except RecursionError:  # `[[[[...`: the YAML composer recurses once per level
        raise ConfigError(f"{where}: not valid YAML (nested too deeply)") from None
    if not isinstance(doc, dict) or not isinstance(doc.get("map"), dict):
        raise ConfigError(f"{where}: a phone set needs a `map:` of label -> label(s)")
    unknown_keys = set(doc) - {"name", "target", "stress_prefix", "stressed", "map", "by_type"}
    if unknown_keys:
        raise ConfigError(f"{where}: unknown key(s) {', '.join(sorted(map(str, unknown_keys)))}")
    mapping: dict[str, tuple[str, ...]] = {}
    for key, value in doc["map"].items():
        if value is None:
            mapping[str(key)] = ()
        elif isinstance(value, str) and value:
            mapping[str(key)] = (value,)
        elif isinstance(value, list) and value and all(isinstance(v, str) and v for v in value):
            mapping[str(key)] = tuple(value)
        else:
            raise ConfigError(f"{where}: map {key!r}: {value!r} is not a label, a list of labels or null")
    stressed = doc.get("stressed") or {}
    if not isinstance(stressed, dict):
        raise ConfigError(f"{where}: stressed must map labels to stressed labels")
    stress_prefix = doc.get("stress_prefix")
    if stress_prefix is not None and not (isinstance(stress_prefix, str) and stress_prefix):
        raise ConfigError(f"{where}: stress_prefix must be a non-empty string, not {stress_prefix!r}")
    by_type = doc.get("by_type") or {}
    if not isinstance(by_type, dict):
        raise ConfigError(f"{where}: by_type must map phoneme types to labels")
    return PhoneSet(str(doc.get("name", path.stem)), str(doc.get("target", "")), mapping,
                    stress_prefix, {str(k): str(v) for k, v in stressed.items()}, where,
                    {str(k): str(v) for k, v in by_type.items()})


def load_phoneset(phoneset: str | os.PathLike[str]) -> PhoneSet:
    return _load(phoneset_path(phoneset).resolve())


VISEME_FORMATS = ("polly", "rhubarb")


def guess_phoneset(labels: list[str] | set[str], target: str, fmt: str | None = None) -> str | None:
    """The shipped phone set for language `target` that `labels` are in, or None.

    A viseme format (`fmt` "polly"/"rhubarb", as read_timings detected it) names its set. Else
    every shipped set for `target` that maps all of `labels` is a candidate; the first (Festival's
    own, the identity, comes first) is returned only when all candidates map every label alike.
    When they disagree the labels are ambiguous (espeak's `J` is a palatal stop, Festival's the
    nasal of "gn"; Rhubarb's `X` shape is espeak's velar fricative), and None asks for
    --phoneset rather than guessing.
    """
    if fmt in VISEME_FORMATS:
        return f"{fmt}-{target}" if f"{fmt}-{target}" in PHONESETS else None
    wanted = sorted(set(labels))
    covering = []
    for name in PHONESETS:
        ps = load_phoneset(name)
        if ps.target == target:
            mapped = [ps.labels_for(label) for label in wanted]
            if all(m is not None for m in mapped):
                covering.append((name, mapped))
    if not covering or any(mapped != covering[0][1] for _, mapped in covering[1:]):
        return None
    return covering[0][0]


def map_labels(segments: list[Segment], phoneset: str | os.PathLike[str] = "espeak-it",
               fallback: str | None = None) -> list[Segment]:
    """Relabel `segments` through `phoneset`; keeps times, sources and lines."""
    ps = load_phoneset(phoneset)
    unknown: dict[str, Segment] = {}
    pieces: list[Segment | None] = []  # None marks a segment to be absorbed
    for seg in segments:
        labels = ps.labels_for(seg.label)
        if labels is None:
            if fallback is None:
                unknown.setdefault(seg.label, seg)
                continue
            labels = (fallback,)
        if not labels:
            pieces.append(replace(seg, label=""))
            continue
        step = (seg.end - seg.start) / len(labels)
        for i, label in enumerate(labels):
            start = seg.start + i * step
            end = seg.end if i == len(labels) - 1 else seg.start + (i + 1) * step
            pieces.append(replace(seg, label=label, start=start, end=end))
    if unknown:
        first = next(iter(unknown.values()))
        listed = ", ".join(f"{shown(label)} ({seg.where})" for label, seg in unknown.items())
        raise TimingError(f"{first.where}: label(s) the phone set {ps.name} does not map: {listed}; "
                          f"add them to {ps.path} or give a fallback")
    return _absorb(pieces)


def _absorb(pieces: list[Segment]) -> list[Segment]:
    out: list[Segment] = []
    pending: Segment | None = None  # an absorbed segment waiting for the next one
    for seg in pieces:
        if seg.label == "":
            if pending is not None and pending.end != seg.start:
                pending = _to_previous(out, pending)
            pending = seg if pending is None else replace(pending, end=seg.end)
            continue
        if pending is not None:
            if pending.end == seg.start:
                seg = replace(seg, start=pending.start)
            else:
                _to_previous(out, pending)
            pending = None
        out.append(seg)
    if pending is not None:
        _to_previous(out, pending)
    return out


def _to_previous(out: list[Segment], absorbed: Segment) -> None:
    """Extend the previous segment over `absorbed` if they touch; otherwise it becomes a gap."""
    if out and out[-1].end == absorbed.start:
        out[-1] = replace(out[-1], end=absorbed.end)
    return None
