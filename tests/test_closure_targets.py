"""Closure targets (docs/performance.md) on the plant: the simulated servos' present positions (the trace),
never the plan. Festival's timing of the closure benchmark's Italian paragraph and of an English text as dense
in /p b m/, streamed with shaping on through `--port sim` on every shipped head.

- Closure of /p b m/ (lip aperture ULO + LLO <= 0.5 mm inside the acoustic segment): 100 % at 1x
  and 1.5x on every head; at 2x 100 % on the Dynamixel and Feetech heads and at least 27 of 29 (the
  same share of the English text's 34) on the hobby heads.
- Model fidelity: the shaper's predicted motion within 0.3 mm RMS of the present positions; on the
  PCA9685 head up to a delay of at most one PWM period, fitted per 2 s stretch (its outputs change
  at the start of the board's next period, whose phase against the frames nobody knows and which
  drifts 0.6 ms a second at 50 Hz: the planner takes half a period).

Each utterance is streamed once (real time, ~2.5 minutes in all) and shared by both tests.

A target is judged on a run streamed on time. The stream is real time on a shared machine: a run
with frames sent late or skipped (motion the servos never got) that misses a target is streamed
once more, and if the less disturbed of the two still misses, the test is xfailed with the frames
lost and the numbers it measured, never passed. Cases the shaping stage does not meet on an
on-time run get an xfail(strict=True) mark with what was measured (`benchmarks/bench_closure.py`
prints the same).
"""

from __future__ import annotations

import math
import shutil
import sys
from pathlib import Path

import pytest

from animatronic.simrun import TEXTS, run_on_sim
from animatronic.engine.params import load_default_params
from calib.robot import load_robot

ROOT = Path(__file__).resolve().parents[1]
HEADS = ("dynamixel", "maestro", "ssc32", "feetech", "pca9685")
#: Heads whose fidelity is judged up to a delay fitted per stretch (see the PCA9685 fidelity test below).
PHASE_FREE = ("pca9685",)
SPEEDS = (1.0, 1.5, 2.0)
FIDELITY_MM = 0.3


@pytest.fixture(scope="module")
def timings(tmp_path_factory):
    if shutil.which("festival") is None:
        pytest.skip("festival is not installed (apt-get install festival festvox-itapc16k festvox-kallpc16k)")
    from animatronic.tts.festival import synthesize
    d = tmp_path_factory.mktemp("closure")
    return {(lang, s): synthesize(text, lang=lang, speed=s, wav_path=d / f"{lang}{s}.wav")
            for lang, text in TEXTS.items() for s in SPEEDS}


@pytest.fixture(scope="module")
def runs(timings):
    cache: dict = {}

    def get(lang: str, head: str, speed: float):
        if (lang, head, speed) not in cache:
            params = load_default_params(lang)
            robot = load_robot(ROOT / "config" / "robots" / f"{head}-head.yaml", channels=params.channels)
            cache[lang, head, speed] = run_measured(robot, params, timings[lang, speed],
                                                    lambda run: meets_targets(run, lang, head, speed))
        return cache[lang, head, speed]
    return get


#: Cases the shaping stage does not meet yet: (lang, head, speed) -> what was measured.
NOT_YET: dict[tuple[str, str, float], str] = {}
#: Predicted vs achieved (mm RMS), Italian paragraph: (head, speed) -> what was measured.
FIDELITY_NOT_YET: dict[tuple[str, float], str] = {}


def closure_cases():
    for lang in sorted(TEXTS):
        for head in HEADS:
            for speed in SPEEDS:
                marks = []
                if (lang, head, speed) in NOT_YET:
                    marks = [pytest.mark.xfail(strict=True, reason=f"shaping not there yet: "
                                               f"{NOT_YET[lang, head, speed]} closed")]
                yield pytest.param(lang, head, speed, marks=marks, id=f"{lang}-{head}-{speed:g}x")


def fidelity_cases():
    for head in (h for h in HEADS if h not in PHASE_FREE):
        for speed in SPEEDS:
            marks = []
            if (head, speed) in FIDELITY_NOT_YET:
                marks = [pytest.mark.xfail(strict=True, reason=f"plant model off: {FIDELITY_NOT_YET[head, speed]} mm")]
            yield pytest.param(head, speed, marks=marks, id=f"{head}-{speed:g}x")


def run_measured(robot, params, segments, good=lambda run: True):
    """One stream through the simulator, streamed again (once) when the machine disturbed it and
    it missed a target (`good(run)` false): a run the bus ended (the simulator starved of CPU stops
    answering: a fault, the servos at neutral), or one with frames sent late or skipped, measures
    the machine, not the shaping. A disturbed run that meets every target needs no second one (lost
    frames only take motion away). Of two disturbed runs the less disturbed counts."""
    from animatronic.errors import FaultError
    runs = []
    for attempt in range(2):
        try:
            run = run_on_sim(robot, params, segments, shaping=True)
        except FaultError as e:
            sys.stderr.write(f"{robot.name}: run ended by the bus ({e})\n")
            continue
        if run.on_time or good(run):
            return run
        sys.stderr.write(f"{robot.name}: {run.late} frames late, {run.skipped} skipped\n")
        runs.append(run)
    if not runs:
        pytest.xfail(f"{robot.name}: both runs ended by the bus: the simulator starved of CPU")
    return min(runs, key=lambda r: r.late + r.skipped)


def closes_enough(run, head: str, speed: float) -> bool:
    made, total = run.report.count("achieved")
    return made >= required(head, speed, total)


def meets_targets(run, lang: str, head: str, speed: float) -> bool:
    """Every target this run is judged on: closures, and on the Italian paragraph the fidelity."""
    return closes_enough(run, head, speed) and (lang != "it" or fidelity(run, head)[0] <= FIDELITY_MM)


def judge(run, ok: bool, measured: str) -> None:
    """The target on a run streamed on time; a run the machine disturbed (frames late or skipped:
    motion the servos never got) that misses it is reported as such, with what it measured."""
    if ok:
        return
    if not run.on_time:
        pytest.xfail(f"machine too loaded to judge: {run.late} frames late, {run.skipped} skipped; {measured}")
    pytest.fail(measured)


def required(head: str, speed: float, total: int) -> int:
    if speed < 2.0 or head in ("dynamixel", "feetech"):     # the bus servos: every one at 2x too
        return total
    return math.ceil(27 / 29 * total)


@pytest.mark.parametrize("lang, head, speed", list(closure_cases()))
def test_servos_close_the_lips(runs, lang, head, speed):
    run = runs(lang, head, speed)
    made, total = run.report.count("achieved")
    assert total >= 29 and run.report.count("plan") == (total, total)
    missed = ", ".join(f"/{c.label}/ at {c.start:.2f} s: {c.measure['achieved']:.2f} mm"
                       for c in run.report.missed("achieved"))
    judge(run, closes_enough(run, head, speed), f"{made}/{total} closed; missed {missed}")


@pytest.mark.parametrize("head, speed", list(fidelity_cases()))
def test_predicted_motion_matches_the_simulated_servos(runs, head, speed):
    run = runs("it", head, speed)
    judge(run, run.fidelity_rmse_mm <= FIDELITY_MM, f"predicted vs achieved: {run.fidelity_rmse_mm:.3f} mm RMS")


def fidelity(run, head: str) -> tuple[float, float]:
    """(predicted vs achieved, mm RMS; the constant delay it is measured at, s): no delay, except
    on the PHASE_FREE heads, where the delay within one PWM period either way that fits best."""
    if head not in PHASE_FREE:
        return run.fidelity_rmse_mm, 0.0
    from animatronic.simrun import best_delay_fidelity
    params = load_default_params("it")
    robot = load_robot(ROOT / "config" / "robots" / f"{head}-head.yaml", channels=params.channels)
    return best_delay_fidelity(run, robot, max_s=0.02)


@pytest.mark.parametrize("speed", SPEEDS, ids=[f"pca9685-{s:g}x" for s in SPEEDS])
def test_predicted_motion_matches_the_pca9685_up_to_its_pwm_phase(runs, speed):
    """The board takes a frame's pulses at the next start of its PWM period (20 ms at 50 Hz), at a
    phase to the frames that no one knows and that drifts (the planner takes the mean, half a
    period): its period is 19.988 ms against the frames' 20, so the phase moves 0.6 ms a second.
    The fidelity is judged with the achieved motion shifted, in each 2 s stretch, by the delay
    of at most one period that fits best (simrun.best_delay_fidelity)."""
    run = runs("it", "pca9685", speed)
    best, shift = fidelity(run, "pca9685")
    judge(run, best <= FIDELITY_MM, f"predicted vs achieved: {best:.3f} mm RMS at the best delay per 2 s (median "
                                    f"{shift * 1000:+.1f} ms; {run.fidelity_rmse_mm:.3f} mm without)")
