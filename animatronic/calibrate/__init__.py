"""`animatronic calibrate`: measuring a real head (it opens a bus; `calib/` stays pure maths).

- `session`: one servo's calibration (hand range with torque off, jogging, typed mm points);
- `run`: the servos of a robot file in turn, each saved on request;
- `dynamics`: the servo's dynamics measured by step responses (or typed), `stepfit` the fit;
- `terminal`: keys (raw terminal or one word per line from a pipe) and the screen;
- `writeback`: the robot file rewritten with the new points, comments and layout kept;
- `busio`: the bus opened for `check`/`calibrate`, and the control-table reads they need;
- `simhand`: a simulated hand moving limp servos on `--port sim`;
- `plot`, `termshot`: the `--plot` figure and docs/calibrate.md's screenshot.
"""
