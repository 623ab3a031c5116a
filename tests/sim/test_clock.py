"""The controller clock is a whole number of cycles times the cycle: no float sum that drifts."""

from __future__ import annotations

import hexaband


def test_the_clock_is_an_integer_count_of_cycles():
    ctl = hexaband.connect("sim")
    cycle = ctl.cycle_time
    for _ in range(30):
        ctl.sleep(0.1)
    n = round(ctl.time / cycle)
    assert n == 3000 and ctl.time == n * cycle           # exactly, not 3000 additions of 0.001
    total = 0.0
    for _ in range(3000):
        total += cycle
    assert total != 3000 * cycle                          # what a float sum would have given
    ctl.close()
