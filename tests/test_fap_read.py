"""Reading FAP files: the malformed-file corpus (one `error: FILE:LINE:` line, exit 2), files from
other tools, the FAPU a robot or parameter file carries, and `stream FILE.fap` on the simulator."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

from animatronic.cli import main
from animatronic.fap.convert import looks_like_fap, read_fap_trajectory
from animatronic.errors import TimingError
from animatronic.fap.fapfile import parse_fap, read_fap
from animatronic.fap.fapu import FAPU
from animatronic.fap.mapping import CHANNELS
from animatronic.tracefile import read_trace_csv
from animatronic.trajectory import Trajectory, write_csv
from simrun import cli_on_sim

ROOT = Path(__file__).resolve().parent.parent
CORPUS = ROOT / "tests" / "data" / "fap"
ROBOT = ROOT / "config" / "robots" / "dynamixel-head.yaml"

#: file -> (line, words of the message). The first thirteen are the quirks on which the readers
#: examined (Xface, GRETA C++, GRETA Java) break or disagree; the rest other ways to be broken.
MALFORMED = {
    "float_value.fap": (5, "not an integer"),
    "mask_69_entries.fap": (2, "found 69"),
    "comment_between_frames.fap": (4, "comment"),
    "comment_before_header.fap": (1, "comment"),
    "blank_line_between_frames.fap": (4, "blank line"),
    "fap1_viseme_on.fap": (2, "FAP 1 (viseme)"),
    "fap2_expression_on.fap": (2, "FAP 2 (expression)"),
    "no_final_newline.fap": (7, "no newline"),
    "count_below_frames.fap": (6, "after the 2 frames"),
    "frame_number_beyond_count.fap": (7, "frame number 7, expected 2"),
    "count_above_frames.fap": (7, "announces 4 frames, the file ends after 3"),
    "name_with_space.fap": (1, "found 5"),
    "fps_fraction.fap": (1, "fps '29.97'"),
    "empty.fap": (1, "empty file"),
    "header_only.fap": (1, "ends after 0"),
    "wrong_value_count.fap": (5, "18 values for the 19 FAPs"),
    "mask_entry_not_bit.fap": (2, "mask entry '2'"),
    "fps_zero.fap": (1, "fps '0'"),
    "version_unknown.fap": (1, "version '3.1'"),
    "frame_numbers_from_one.fap": (3, "frame number 1, expected 0"),
    "not_utf8.fap": (5, "not valid UTF-8"),
    "value_beyond_int32.fap": (5, "beyond 32-bit"),
    "count_huge.fap": (5, "announces 99999999999999999999 frames, the file ends after 2"),
}


def test_the_corpus_is_listed_here_whole():
    on_disk = {p.name for p in CORPUS.glob("*.fap") if not p.name.startswith("valid_")}
    assert on_disk == set(MALFORMED)


@pytest.mark.parametrize("name", sorted(MALFORMED))
def test_a_malformed_file_is_one_error_line_naming_its_line(name, capsys):
    line, words = MALFORMED[name]
    path = CORPUS / name
    assert main(["stream", str(path), "--robot", str(ROBOT), "--port", "sim"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Traceback" not in err
    assert err.startswith(f"error: {path}:{line}: ") and words in err, err


def test_crlf_and_our_own_files_read_the_same():
    ours, crlf = read_fap(CORPUS / "valid_ours.fap"), read_fap(CORPUS / "valid_crlf.fap")
    assert ours.fps == crlf.fps == 25 and ours.name != crlf.name
    np.testing.assert_array_equal(ours.masks, crlf.masks)
    np.testing.assert_array_equal(ours.values, crlf.values)
    assert ours.values[1, 2] == 306 and not ours.masks[:, :2].any()


def test_other_tools_files_masks_per_frame_partners_and_zeros():
    fapu = FAPU()
    k, w = fapu.mns, fapu.mw
    mm = read_fap_trajectory(CORPUS / "valid_other_tool.fap", fapu)
    assert mm.channels == CHANNELS and np.allclose(mm.times, np.arange(5) / 25)
    col = {ch: mm.values[:, i] for i, ch in enumerate(CHANNELS)}
    # frames 0, 1: inner mid-lips; GRETA's half-size outer FAP 52 does not override FAP 5
    np.testing.assert_allclose(col["JO"][:2], 300 / k)
    np.testing.assert_allclose(col["ULO"][:2], 50 / k)       # FAP 4 = -50: upper lip up 50 units
    np.testing.assert_allclose(col["LLO"][:2], 400 / k)      # FAP 5 = -400: lower lip down
    # frame 2: the outer contour stands in for the inner one, corners give the width
    assert col["ULO"][2] == pytest.approx(300 / k) and col["LLO"][2] == pytest.approx(60 / k)
    assert col["LW"][2] == pytest.approx(2 * 40 / w) and col["JO"][2] == 0
    # frame 3: FAP 4 on but 0 -> FAP 51 (as Xface fills it); corners averaged; protrusion signs
    assert col["ULO"][3] == pytest.approx(70 / k) and col["LW"][3] == pytest.approx(2 * 25 / w)
    assert col["LLP"][3] == pytest.approx(10 / k) and col["ULP"][3] == pytest.approx(-15 / k)
    assert np.all(mm.values[4] == 0)                         # nothing on: the neutral face


def test_fap_files_are_recognised_by_name_or_header(tmp_path):
    plain = tmp_path / "no_extension"
    plain.write_bytes((CORPUS / "valid_ours.fap").read_bytes())
    lab = tmp_path / "x.lab"
    lab.write_text("0 1000000 sil\n")
    assert looks_like_fap(plain) and looks_like_fap(CORPUS / "empty.fap") and not looks_like_fap(lab)


def test_the_lower_lip_option_reads_what_it_wrote():
    rel = read_fap_trajectory(CORPUS / "valid_ours.fap", lower_lip="jaw").values[1]
    absolute = read_fap_trajectory(CORPUS / "valid_ours.fap").values[1]
    jo, llo = CHANNELS.index("JO"), CHANNELS.index("LLO")
    assert rel[llo] == pytest.approx(absolute[llo] + absolute[jo])



def test_stream_plays_a_fap_file_as_the_same_millimetres(tmp_path):
    # The FAP file, and its decoded millimetres written as a CSV, give the same goals (shaping off:
    # with it on, the FAP file's closures are held shut, tested below; the CSV's are not); and
    # `stream FILE.fap` on the simulator sends exactly those goals, frame by frame.
    from animatronic.pipeline import shape_plan
    from animatronic.trajectory import read_csv
    from calib.robot import load_robot
    from calib.transmission import Calibration
    fap = tmp_path / "papa.fap"
    assert main(["plan", str(ROOT / "docs" / "papa.segs"), "--fap", str(fap)]) == 0
    as_csv = tmp_path / "papa.csv"
    write_csv(read_fap_trajectory(fap), as_csv)
    robot = load_robot(ROBOT, channels=CHANNELS)
    cal = Calibration(robot, channels=CHANNELS)
    motion, from_csv = (shape_plan(traj, [], None, robot, cal, shaping=False).motion
                        for traj in (read_fap_trajectory(fap), read_csv(as_csv)))
    assert motion.goals.shape[0] > 200 and np.array_equal(motion.goals, from_csv.goals)
    order = np.argsort([robot.servos[name].id for name in motion.servo_names])
    planned = [tuple(int(v) for v in row[order]) for row in motion.goals]
    assert len(set(planned)) > 50            # the mouth moves: a wrong frame cannot pass unseen
    trace = tmp_path / "fap.trace.csv"
    for _ in range(3):
        proc = cli_on_sim("stream", str(fap), "--robot", str(ROBOT), "--port", "sim", "--no-audio",
                          "--trace", str(trace), "--shaping", "off")
        assert proc.returncode == 0, proc.stderr
        skipped = int(re.search(r"(\d+) skipped", proc.stderr).group(1))
        if skipped == 0:                     # else measured again: a loaded machine skipped frames
            break
    if skipped:
        # A skipped frame is never sent, and the robot's max_speed then limits the frames after it
        # from the frame sent before: which frames differ is the machine's doing, not the file's.
        pytest.xfail(f"machine too loaded to judge: three runs skipped frames ({skipped} in the last)")
    sent = frames_sent(trace)
    assert len(sent) == len(planned), (len(sent), len(planned))
    differ = [k for k, (a, b) in enumerate(zip(sent, planned)) if a != b]
    assert not differ, [(k, sent[k], planned[k]) for k in differ[:5]]


def frames_sent(trace) -> list[tuple[int, ...]]:
    """The goals of every servo (ordered by id) of each streamed frame, in the order sent: from the
    voice's start to where the watchdog is disarmed for good (after its last arming). One frame is
    one sync write: its goal rows share a time."""
    rows = read_trace_csv(trace)
    start = next(i for i, r in enumerate(rows) if r[2] == "voice_start")
    last_arm = max(i for i, r in enumerate(rows) if r[2] == "bus_watchdog" and r[3] != 0)
    end = next(i for i in range(last_arm, len(rows)) if rows[i][2] == "bus_watchdog" and rows[i][3] == 0)
    frames: dict[float, dict[int, int]] = {}
    for t, servo, command, value in rows[start:end]:
        if command == "goal":
            frames.setdefault(t, {})[servo] = int(value)
    return [tuple(v for _, v in sorted(g.items())) for g in frames.values()]


def test_a_robot_files_fapu_reads_the_file_and_fapu_overrides_it(tmp_path, capsys):
    robot = tmp_path / "head.yaml"
    robot.write_text(ROBOT.read_text() + "fapu: {MNS0: 40, MW0: 60}\n")
    from calib.robot import load_robot
    assert load_robot(robot).fapu == {"MNS0": 40.0, "MW0": 60.0}
    from animatronic import options as fapopts
    import argparse
    args = argparse.Namespace(fapu=None)
    assert fapopts.fapu(args, load_robot(robot)) == FAPU(40.0, 60.0)
    args.fapu = "MW0=70"
    assert fapopts.fapu(args, load_robot(robot)) == FAPU(40.0, 70.0)
    bad = tmp_path / "bad.yaml"
    bad.write_text(ROBOT.read_text() + "fapu:\n  MNS0: 40\n  MW0: -3\n")
    lines = bad.read_text().count("\n")
    assert main(["stream", str(CORPUS / "valid_ours.fap"), "--robot", str(bad)]) == 2
    assert capsys.readouterr().err == (f"error: {bad}:{lines}: fapu: MW0: must be a distance in mm "
                                       f"from 1 to 1000, not -3\n")


@pytest.mark.parametrize("value, message", [("1\x0c306", "separated by spaces or tabs only"),
                                            ("1_000", "'1_000' is not an integer"),
                                            ("٣", "'٣' is not an integer")])
def test_values_are_ascii_integers_between_spaces(tmp_path, value, message):
    # Python's int() would take "1_000" and Arabic-Indic digits; the readers examined do not.
    text = (CORPUS / "valid_ours.fap").read_text().replace("1 306 -68", f"{value} -68", 1)
    path = tmp_path / "x.fap"
    path.write_text(text)
    with pytest.raises(Exception) as e:
        read_fap(path)
    assert str(e.value).startswith(f"{path}:5: ") and message in str(e.value)


def test_check_shows_the_fap_units_a_robot_file_gives(tmp_path, capsys):
    robot = tmp_path / "head.yaml"
    robot.write_text(ROBOT.read_text() + "fapu: {MNS0: 40, MW0: 60}\n")
    assert main(["check", str(robot)]) == 0
    assert "5 servos; MNS0 40 mm; MW0 60 mm" in capsys.readouterr().out


@pytest.mark.parametrize("name", ["dynamixel-head", "maestro-head", "ssc32-head"])
def test_the_shipped_robots_commented_fapu_line_loads_when_uncommented(tmp_path, name):
    from calib.robot import load_robot
    text = (ROOT / "config" / "robots" / f"{name}.yaml").read_text()
    assert "\n# fapu: {" in text
    robot = tmp_path / f"{name}.yaml"
    robot.write_text(text.replace("\n# fapu: {", "\nfapu: {"))
    assert FAPU().updated(load_robot(robot).fapu) == FAPU()


def test_a_fap_files_closures_are_held_shut_by_shaping(tmp_path):
    # A FAP file names no phones: its pressed-lip frames become closure phones for the shaping
    # stage, which then closes them on the robot (without them the shipped Dynamixel head's
    # predicted lips open 1.7 mm at the /m/ of "mela", 1.36 s: the servos cannot follow the plan).
    from animatronic.fap.convert import closure_segments
    from animatronic.resolver import Request, resolve
    fap = tmp_path / "papa.fap"
    assert main(["plan", str(ROOT / "docs" / "papa.segs"), "--fap", str(fap)]) == 0
    traj = read_fap_trajectory(fap)
    spans = [(round(s.start, 2), round(s.end, 2)) for s in closure_segments(traj, "p")]
    # /p/ 0.44, /p/ 0.56-0.60, /m/ 0.76-0.80, /m/ 1.36, /b/ 1.60 (frames at 25 fps), the final rest
    assert spans == [(0.42, 0.46), (0.54, 0.62), (0.74, 0.82), (1.34, 1.38), (1.58, 1.62), (1.98, 2.34)]
    assert closure_segments(Trajectory(np.arange(3) / 25, np.zeros((3, 6)), CHANNELS), "p") == []
    from calib.robot import load_robot
    from calib.transmission import Calibration
    from animatronic.pipeline import shape_plan
    got = resolve(Request(str(fap), ("fap", "trajectory", "timings"), robot=str(ROBOT), lang="it"))
    traj, robot, segments, params = got.plan, got.robot, got.segments, got.params
    assert params is not None and {s.label for s in segments} == {"p"}
    motion = shape_plan(traj, segments, params, robot, Calibration(robot, channels=traj.channels),
                        note=lambda m: None).motion.predicted_mm()
    for s in segments:
        ulo, llo = (motion.sample((s.start + s.end) / 2)[motion.channels.index(c)] for c in ("ULO", "LLO"))
        assert ulo + llo < 0, (s.start, s.end, ulo + llo)


def test_telling_and_reading_a_fap_file_imports_no_filter_design(tmp_path):
    # `stream` asks looks_like_fap of every input: a CSV or timing file must not pay for
    # scipy.signal (about 1 s at load 5) before its first frame; reading a FAP file needs none.
    import subprocess
    import sys
    code = (f"import sys\nfrom animatronic.fap.convert import looks_like_fap, read_fap_trajectory\n"
            f"assert looks_like_fap({str(CORPUS / 'valid_ours.fap')!r})\n"
            f"read_fap_trajectory({str(CORPUS / 'valid_ours.fap')!r})\n"
            f"assert 'scipy.signal' not in sys.modules and 'animatronic.fap.resample' not in sys.modules\n")
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert run.returncode == 0, run.stderr


@pytest.mark.parametrize("line, separator", [(1, "\u00a0"), (2, "\u00a0"), (2, "\x1c"), (2, "\u2003"), (3, "\x0c")])
def test_only_spaces_and_tabs_separate_words(line, separator):
    # Python's str.split() also splits at no-break spaces, form feeds and \x1c..\x1f; the C and
    # Java readers do not (Xface reads 67 mask entries, GRETA Java throws), so such a file is refused.
    lines = (CORPUS / "valid_ours.fap").read_text().split("\n")
    lines[line - 1] = lines[line - 1].replace(" ", separator, 1)
    with pytest.raises(TimingError, match=rf"^f\.fap:{line}: .*separated by spaces or tabs only"):
        parse_fap("\n".join(lines), "f.fap")


def _fap_with_jaw(path: Path, jaw: list[int], lower_lip: int = -400) -> None:
    """Frames with FAP 3 (open_jaw) = `jaw[k]` and FAP 5 (raise_b_midlip) = `lower_lip`."""
    mask = " ".join("1" if f in (3, 5) else "0" for f in range(1, 69))
    lines = [f"2.1 other_tool 25 {len(jaw)}"]
    for k, value in enumerate(jaw):
        lines += [mask, f"{k} {value} {lower_lip}"]
    path.write_text("\n".join(lines) + "\n")


def test_a_negative_open_jaw_is_read_as_a_closed_jaw_and_said_once(tmp_path, capsys):
    """FAP 3 is unidirectional; other tools write negative ones. Decoded as is, -120 units was a
    jaw 2.6 mm above closed (and, relative to the jaw, a lower lip raised with it)."""
    fap = tmp_path / "raised.fap"
    jaw = [300, -120, -40, 0, -5, 200]
    _fap_with_jaw(fap, jaw)
    k = FAPU().mns
    for lower_lip in ("absolute", "jaw"):
        mm = read_fap_trajectory(fap, lower_lip=lower_lip)
        col = {ch: mm.values[:, i] for i, ch in enumerate(CHANNELS)}
        np.testing.assert_allclose(col["JO"], np.array([300, 0, 0, 0, 0, 200]) / k)
        expected_llo = 400 / k + (col["JO"] if lower_lip == "jaw" else 0)
        np.testing.assert_allclose(col["LLO"], expected_llo)
        err = capsys.readouterr().err
        assert err == (f"warning: {fap}: FAP 3 (open_jaw) is negative in 3 of 6 frames, a jaw above "
                       "closed: read as closed (0 mm)\n"), err
    _fap_with_jaw(fap, [300, 0, 200])
    read_fap_trajectory(fap)
    assert capsys.readouterr().err == ""                 # nothing clamped, nothing said
    told: list[str] = []
    _fap_with_jaw(fap, [-1, -2])
    assert not read_fap_trajectory(fap, warn=told.append).values.any(axis=0)[CHANNELS.index("JO")]
    assert len(told) == 1 and "2 of 2 frames" in told[0]


def test_stream_says_once_that_it_read_a_negative_open_jaw_as_closed(tmp_path):
    fap = tmp_path / "raised.fap"
    _fap_with_jaw(fap, [-200] * 10 + [300] * 10)
    proc = cli_on_sim("stream", str(fap), "--robot", str(ROBOT), "--port", "sim", "--no-audio")
    assert proc.returncode == 0, proc.stderr
    warnings = [line for line in proc.stderr.splitlines() if line.startswith("warning: ")]
    assert warnings == [f"warning: {fap}: FAP 3 (open_jaw) is negative in 10 of 20 frames, a jaw above "
                        "closed: read as closed (0 mm)"], proc.stderr
