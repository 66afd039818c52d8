"""The preview page in a real headless Chromium: pixels, audio, the clock, and the geometry.

No skip: a missing browser fails here (CI must install chromium and chromium-driver via ./dev).
"""

from __future__ import annotations

import re

import numpy as np
import pytest
from selenium.webdriver.support.ui import WebDriverWait

from animatronic.preview.browser import PreviewBrowser, opening_rows, pixels, skin_fraction
from animatronic.preview.mouth import mouth_paths, profile_paths
from animatronic.preview.page import SCALE_PX_PER_MM
from preview_support import PAPA, aperture, cli, closed_frame, open_frame, papa_plan, write_wav


@pytest.fixture(scope="module")
def browser():
    b = PreviewBrowser()
    yield b
    b.close()


@pytest.fixture(scope="module")
def papa(tmp_path_factory):
    """The page of docs/papa.segs with a 2.4 s WAV, made by the CLI."""
    tmp = tmp_path_factory.mktemp("preview")
    wav, page = tmp / "voice.wav", tmp / "papa.html"
    samples = write_wav(wav, 2.4)
    proc = cli("preview", str(PAPA), "--wav", str(wav), "-o", str(page))
    assert proc.returncode == 0, proc.stderr
    segments, traj = papa_plan()
    return {"page": page, "wav": wav, "samples": samples, "segments": segments, "traj": traj}


def test_the_mouth_is_closed_at_a_bilabial_and_open_at_an_open_vowel(browser, papa):
    browser.load(papa["page"])
    segments, traj = papa["segments"], papa["traj"]
    t_closed, t_open = closed_frame(segments, traj, "m"), open_frame(segments, traj)
    assert aperture(traj)[round(t_closed * 100)] <= 0.0          # the plan itself closes there

    state = browser.seek(t_closed)
    assert state["segment"]["label"] == "m" and state["segment"]["closure"] == "bilabial"
    closed = browser.face_png(0)
    assert skin_fraction(closed) > 0.3                          # a face, not a blank screenshot
    assert opening_rows(closed) <= 3                            # the lip line only

    browser.seek(t_open)
    opened = browser.face_png(0)
    la_mm = aperture(traj)[round(t_open * 100)]
    assert la_mm > 8.0
    # At true scale the opening is LA mm tall, give or take the anti-aliased edge and the lip line.
    assert abs(opening_rows(opened) - la_mm * SCALE_PX_PER_MM) <= 3


def test_seek_draws_the_frame_of_the_plan_at_that_time(browser, papa):
    browser.load(papa["page"])
    traj = papa["traj"]
    for t in (0.0, 0.29, 0.81, 1.5, 2.2):
        state = browser.seek(t)
        k = int(np.floor(t * 100 + 1e-6))
        assert state["frame"] == k
        for c, ch in enumerate(traj.channels):
            assert state["faces"][0]["values"][ch] == pytest.approx(traj.values[k, c], abs=0.005)


def test_the_page_draws_the_outlines_mouth_py_computes(browser, papa):
    """The page's script and the video's Python share one geometry (front and side); check they agree."""
    browser.load(papa["page"])
    rng = np.random.default_rng(7)
    cases = [{}, {"ULO": -3.0, "LLO": -1.0}, {"LW": -40.0, "ULP": -20.0, "LLP": 9.0}]
    cases += [dict(zip(("ULO", "LLO", "ULP", "LLP", "LW", "JO"), rng.uniform(-6, 20, 6))) for _ in range(12)]
    for values in cases:
        js = browser.script("return Object.assign(window.mouthPaths(arguments[0]), "
                            "window.profilePaths(arguments[0]))", values)
        py = {**mouth_paths(values), **profile_paths(values)}
        assert set(js) == set(py)
        for name, outline in py.items():
            assert [op for op, _ in js[name]] == [op for op, _ in outline], name
            assert np.allclose(np.concatenate([xy for _, xy in js[name]] or [[]]),
                               np.concatenate([xy for _, xy in outline] or [[]]), atol=1e-9), name


def test_the_audio_is_the_wav_and_lasts_as_long(browser, papa):
    browser.load(papa["page"])
    duration = browser.script("return document.querySelector('audio').duration")
    assert duration == pytest.approx(papa["samples"] / 16000, abs=0.002)
    src = browser.script("return document.querySelector('audio').src")
    assert src.startswith("data:audio/wav;base64,")


def test_play_at_half_speed_moves_the_mouth_on_the_audio_clock(browser, papa):
    browser.load(papa["page"])
    browser.seek(0.0)
    browser.driver.find_element("css selector", "button.rate[data-rate='0.5']").click()
    browser.driver.find_element("id", "play").click()
    audio_time = "return document.querySelector('audio').currentTime"
    WebDriverWait(browser.driver, 5, poll_frequency=0.05).until(lambda d: d.execute_script(audio_time) > 0.3)
    assert browser.script("return document.querySelector('audio').playbackRate") == 0.5
    # The animation loop follows the audio: the readout's clock is past the start.
    clock = float(browser.driver.find_element("id", "clock").text.split()[0])
    assert clock > 0.2
    browser.driver.find_element("id", "play").click()
    WebDriverWait(browser.driver, 5, poll_frequency=0.05).until(
        lambda d: d.execute_script("return document.querySelector('audio').paused"))


def test_the_timeline_marks_the_closure_phones(browser, papa):
    browser.load(papa["page"])
    marked = browser.script("return Array.from(document.querySelectorAll('#timeline text.label.closure'))"
                            ".map(e => e.textContent)")
    expected = [s.label for s in papa["segments"] if s.label in ("p", "b", "m")]
    assert marked == expected and len(marked) == 5


def test_the_page_loads_nothing_from_outside(browser, papa):
    html = papa["page"].read_text(encoding="utf-8")
    urls = set(re.findall(r"(?:https?|ftp)://[^\s\"'<>)]+", html))
    assert urls <= {"http://www.w3.org/2000/svg"}           # the SVG namespace names, fetches nothing
    browser.load(papa["page"])
    fetched = browser.script("return performance.getEntriesByType('resource')"
                             ".map(e => e.name).filter(n => !n.startsWith('data:'))")
    assert fetched == []


def test_a_sentence_is_synthesised_and_its_speech_embedded(browser, tmp_path):
    page = tmp_path / "ciao.html"
    proc = cli("preview", "Ciao, come stai?", "-o", str(page))
    assert proc.returncode == 0, proc.stderr
    browser.load(page)
    duration = browser.script("return document.querySelector('audio').duration")
    data = browser.script("return window.previewData")
    assert data["segments"][-1]["end"] == pytest.approx(duration, abs=0.05)
    assert data["title"] == "Ciao, come stai?"


ROBOT = PAPA.parent.parent / "config" / "robots" / "dynamixel-head.yaml"


def _robot_setup():
    from animatronic.engine.params import load_default_params
    from animatronic.shaping import shape
    from calib.robot import load_robot
    from calib.transmission import Calibration
    params = load_default_params("it")
    robot = load_robot(ROBOT, channels=params.channels)
    return params, robot, Calibration(robot, channels=params.channels), shape


def test_the_robot_face_differs_where_the_robot_cannot_follow(browser, tmp_path):
    page = tmp_path / "robot.html"
    proc = cli("preview", str(PAPA), "--robot", str(ROBOT), "-o", str(page))
    assert proc.returncode == 0, proc.stderr
    params, robot, cal, shape = _robot_setup()
    segments, traj = papa_plan()
    predicted = shape(traj, segments, params, robot, cal).predicted_mm()
    la_plan = np.maximum(aperture(traj), 0.0)
    la_robot = np.maximum(aperture(predicted.sample(traj.times) if len(predicted.times) != len(traj.times)
                                   else predicted), 0.0)
    k = int(np.argmax(np.abs(la_plan - la_robot)))
    assert abs(la_plan[k] - la_robot[k]) > 2.0, "the shipped head follows this plan everywhere?"
    browser.load(page)
    captions = browser.script("return Array.from(document.querySelectorAll('figcaption')).map(e => e.textContent)")
    assert captions == ["plan", "as the robot will move"]
    state = browser.seek(traj.times[k] + 1e-4)
    assert state["frame"] == k
    rows = [opening_rows(browser.face_png(i)) for i in (0, 1)]
    for la, drawn in zip((la_plan[k], la_robot[k]), rows):
        assert abs(drawn - la * SCALE_PX_PER_MM) <= 3 if la > 0.5 else drawn <= 3
    assert abs(rows[0] - rows[1]) >= 2.0 * SCALE_PX_PER_MM


def test_a_trace_shows_what_the_servos_did(browser, tmp_path):
    from animatronic.shaping.achieved import present_readings, units_to_mm
    from animatronic.tracefile import read_trace_csv
    trace, segs, page = tmp_path / "run.csv", tmp_path / "papa.segs", tmp_path / "trace.html"
    proc = cli("say", "Il papà mangia una mela buona.", "--no-audio", "--trace", str(trace),
               "--timings", str(segs), "--robot", str(ROBOT))
    assert proc.returncode == 0, proc.stderr
    proc = cli("preview", str(segs), "--robot", str(ROBOT), "--trace", str(trace), "-o", str(page))
    assert proc.returncode == 0, proc.stderr
    params, robot, cal, _ = _robot_setup()
    readings = present_readings(read_trace_csv(trace), cal)      # per servo: (voice-clock times, units)
    browser.load(page)
    data = browser.script("return window.previewData")
    assert data["faces"][1]["caption"] == "recorded (run.csv)"
    times = data["t0"] + np.arange(data["frames"]) / data["rate"]
    # where every servo has a reading before and after: each servo's readings interpolated there
    inside = (times >= max(t[0] for t, _ in readings)) & (times <= min(t[-1] for t, _ in readings))
    assert inside.sum() > 0.9 * len(times)
    recorded = units_to_mm(cal, times[inside], np.column_stack([np.interp(times[inside], t, v) for t, v in readings]))
    for c, ch in enumerate(recorded.channels):
        drawn = np.asarray(data["faces"][1]["values"][ch])[inside]
        assert np.allclose(drawn, recorded.values[:, c], atol=0.006), ch
    # and the pixels follow the recorded aperture where it is widest
    la = np.asarray(data["faces"][1]["values"]["ULO"]) + np.asarray(data["faces"][1]["values"]["LLO"])
    k = int(np.argmax(la))
    browser.seek(float(times[k]) + 1e-4)
    assert abs(opening_rows(browser.face_png(1)) - la[k] * SCALE_PX_PER_MM) <= 3


def test_without_a_voice_the_page_plays_on_its_own_clock(browser, tmp_path):
    page = tmp_path / "silent.html"
    proc = cli("preview", str(PAPA), "-o", str(page))
    assert proc.returncode == 0, proc.stderr
    browser.load(page)
    assert browser.script("return document.querySelector('audio')") is None
    browser.seek(0.0)
    browser.driver.find_element("css selector", "button.rate[data-rate='1']").click()
    browser.driver.find_element("id", "play").click()
    clock = "return parseFloat(document.getElementById('clock').textContent)"
    WebDriverWait(browser.driver, 5, poll_frequency=0.05).until(lambda d: d.execute_script(clock) > 0.3)
    browser.driver.find_element("id", "play").click()                    # pause
    held = browser.script(clock)
    WebDriverWait(browser.driver, 1, poll_frequency=0.05).until(
        lambda d: d.find_element("id", "play").text.endswith("play"))
    assert browser.script(clock) == held


def test_labiodentals_are_marked_apart_from_bilabials(browser, tmp_path):
    segs = tmp_path / "fv.csv"
    segs.write_text("start,end,label\n0,0.2,#\n0.2,0.3,f\n0.3,0.45,a\n0.45,0.55,m\n0.55,0.7,a\n0.7,0.9,#\n")
    page = tmp_path / "fv.html"
    proc = cli("preview", str(segs), "-o", str(page))
    assert proc.returncode == 0, proc.stderr
    browser.load(page)
    kinds = browser.script("return Array.from(document.querySelectorAll('#timeline rect.closure'))"
                           ".map(e => e.getAttribute('class'))")
    assert kinds == ["seg closure labiodental", "seg closure bilabial"]
    legend = browser.driver.find_element("css selector", ".legend").text
    assert "bilabial, the lips meet: m" in legend and "labiodental, the lower lip meets the upper teeth: f" in legend


def test_the_scrubber_and_the_timeline_move_the_mouth(browser, papa):
    browser.load(papa["page"])
    segments, traj = papa["segments"], papa["traj"]
    t_closed = closed_frame(segments, traj, "m")
    # Drag the slider to the closure (a multiple of its 0.01 s step) ...
    browser.script("const s = document.getElementById('scrub'); s.value = arguments[0];"
                   "s.dispatchEvent(new Event('input'));", f"{t_closed:.2f}")
    assert browser.script("return document.querySelector('audio').currentTime") == pytest.approx(t_closed, abs=0.011)
    assert opening_rows(browser.face_png(0)) <= 3
    assert browser.driver.find_element("id", "phone").text.startswith("/m/")
    # ... then click the timeline at the widest /a/: the page seeks there.
    t_open = open_frame(segments, traj)
    timeline = browser.driver.find_element("id", "timeline")
    from selenium.webdriver.common.action_chains import ActionChains
    width = timeline.size["width"]
    duration = browser.script("return window.previewData.duration")
    x = t_open / duration * width - width / 2                   # offsets are from the element's centre
    ActionChains(browser.driver).move_to_element_with_offset(timeline, round(x), 0).click().perform()
    clock = float(browser.driver.find_element("id", "clock").text.split()[0])
    assert clock == pytest.approx(t_open, abs=0.005 + 2 * duration / width)   # the clock shows 0.01 s
    assert opening_rows(browser.face_png(0)) >= 0.8 * aperture(traj)[round(t_open * 100)] * SCALE_PX_PER_MM


def test_the_side_view_shows_protrusion(browser, papa):
    """Rounded /O/ pushes the lips forward; in profile their front moves right by ULP, at true scale."""
    from animatronic.preview.browser import pixels, colour_mask
    browser.load(papa["page"])
    traj = papa["traj"]
    ulp = traj.channel("ULP")
    k_out, k_back = int(np.argmax(ulp)), int(np.argmin(ulp))
    assert ulp[k_out] - ulp[k_back] > 1.0

    def lip_front(k: int) -> int:
        browser.seek(traj.times[k] + 1e-4)
        rgb = pixels(browser.driver.find_element("id", "side-0").screenshot_as_png)
        cols = np.flatnonzero(colour_mask(rgb, (0xC8, 0x60, 0x6A)).any(axis=0))
        return int(cols[-1])

    moved = lip_front(k_out) - lip_front(k_back)
    assert abs(moved - (ulp[k_out] - ulp[k_back]) * SCALE_PX_PER_MM) <= 2.5


def test_a_long_utterances_phone_timeline_stays_readable(browser, tmp_path):
    """25 s of speech (about 300 phones) used to be squeezed into the 900 px view, 3 px a phone,
    every label drawn over its neighbours. The timeline now keeps a readable scale and scrolls,
    following the cursor; a label that would not fit its phone is left out. Checked on the page
    Chromium renders: the labels' own boxes, and the screenshot of what is in view."""
    from animatronic.timings import csvfmt
    from animatronic.segments import Segment
    from animatronic.timings import read_timings
    papa = read_timings(str(PAPA))
    length = papa[-1].end
    segments = [Segment(s.label, s.start + k * length, s.end + k * length)
                for k in range(11) for s in papa]
    assert segments[-1].end > 25.0 and len(segments) > 250
    timings, page = tmp_path / "long.csv", tmp_path / "long.html"
    with open(timings, "w", encoding="utf-8", newline="") as f:
        csvfmt.write(segments, f)
    proc = cli("preview", str(timings), "-o", str(page))
    assert proc.returncode == 0, proc.stderr
    browser.load(page)
    browser.seek(12.5)
    shown = browser.script("""
        const box = document.getElementById('timeline-box').getBoundingClientRect();
        return Array.from(document.querySelectorAll('#timeline text.label')).map(e => {
            const r = e.getBoundingClientRect();
            return [r.left, r.right, e.textContent, r.left >= box.left && r.right <= box.right];
        });""")
    in_view = sorted((l, r, text) for l, r, text, visible in shown if visible)
    assert len(in_view) >= 20                                   # a readable stretch of phones
    for (l0, r0, a), (l1, r1, b) in zip(in_view, in_view[1:]):
        assert l1 >= r0, f"label {b!r} overlaps {a!r}"
    # The cursor (12.5 s, in the middle of the utterance) was scrolled into view...
    box = browser.driver.find_element("id", "timeline-box")
    rgb = pixels(box.screenshot_as_png)
    cursor = (np.abs(rgb.astype(int) - (0, 0x50, 0xC8)).sum(axis=2) < 60).any(axis=0)
    assert cursor.any()
    # ... and the labels are ink on the screenshot all along the view, not one smudge.
    ink = (rgb.sum(axis=2) < 200).any(axis=0)
    columns = np.array_split(ink, 9)
    assert all(c.any() for c in columns)
    assert ink.mean() < 0.6
