"""The terminal model behind docs/calibrate.md's screenshot: CR, erase-line, backspace, wrapping."""

from animatronic.calibrate.termshot import render


def test_render_keeps_what_a_terminal_would_show() -> None:
    raw = "abc\r\x1b[Kxy\n12345\r\x1b[K9\nab\bX\n\x1b[1mbold\x1b[0m\n"
    assert render(raw) == ["xy", "9", "aX", "bold", ""]


def test_status_line_rewritten_in_place_then_a_message_above_it() -> None:
    raw = "\r\x1b[Kat 1\r\x1b[Kat 2\r\x1b[Ksaid\nat 2"
    assert render(raw) == ["said", "at 2"]
    assert render("x" * 7, width=5) == ["xxxxx", "xx"]
