"""Bytes the hobby-servo drivers put on the wire, against the vendors' worked examples (docs/hardware.md)."""

from __future__ import annotations

from hypothesis import given, strategies as st

from animatronic.bus.maestro import frame_bytes, set_multiple_targets, set_target
from animatronic.bus.ssc32 import group_move


def test_maestro_set_target_matches_the_users_guide_example():
    # 1500 us = 6000 quarter-microseconds on channel 2 -> 84 02 70 2E
    assert set_target(2, 6000) == bytes.fromhex("84 02 70 2E")


def test_maestro_set_multiple_targets_layout():
    assert set_multiple_targets(3, [6000, 7000]) == bytes.fromhex("9F 02 03 70 2E 58 36")


def test_maestro_frame_groups_consecutive_channels():
    goals = {0: 6000, 1: 6000, 2: 6000, 5: 4000}
    assert frame_bytes(goals, multiple=True) == (set_multiple_targets(0, [6000, 6000, 6000])
                                                 + set_target(5, 4000))
    assert frame_bytes(goals, multiple=False) == b"".join(set_target(c, v) for c, v in sorted(goals.items()))


@given(st.dictionaries(st.integers(0, 23), st.integers(0, 16383), min_size=1, max_size=24))
def test_maestro_frame_decodes_to_the_goals(goals):
    data = frame_bytes(goals, multiple=True)
    decoded: dict[int, int] = {}
    i = 0
    while i < len(data):
        if data[i] == 0x84:
            decoded[data[i + 1]] = data[i + 2] | data[i + 3] << 7
            i += 4
        else:
            assert data[i] == 0x9F
            n, first = data[i + 1], data[i + 2]
            for j in range(n):
                decoded[first + j] = data[i + 3 + 2 * j] | data[i + 4 + 2 * j] << 7
            i += 3 + 2 * n
    assert decoded == goals
    assert all(b < 0x80 for b in data if b not in (0x84, 0x9F))


def test_ssc32_group_move_is_one_line_with_the_frame_time():
    assert group_move({1: 1600, 0: 1500}, 10) == b"#0P1500 #1P1600 T10\r"
    assert group_move({0: 1500}, None, {0: 500}) == b"#0P1500S500\r"
