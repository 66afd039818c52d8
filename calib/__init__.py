"""Calibration: the transmission between the engine's articulatory space (mm) and servo units.

- `calib.models`: what each supported servo model can reach (position range, units, speed).
- `calib.robot`: the robot file (docs/cli.md, "Robot file"), loaded and validated in one place (`load_robot`).
- `calib.transmission`: `Calibration`, the vectorised mm -> device-units mapping and its inverse.
- `calib.check`: what a robot file's calibration means (ranges, table, comparison with a bus).
- `calib.reach`: what a head can do within its limits (each servo's mm, the lips' aperture, the jaw).
- `calib.yamlio`: robot files read with line numbers and written back keeping comments.

Pure maths and file validation: nothing here opens a bus. The interactive tool that measures a
head is `animatronic.calibrate`.
"""
