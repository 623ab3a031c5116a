"""The Welch segment of a modal analysis follows the record and the modes' bandwidths (``modal.resolution``)."""

from __future__ import annotations

import numpy as np
import pytest

from hexaband.analysis.modal.measured import analyse_measured
from hexaband.data import write_shaker_csv
from hexaband.analysis.modal.resolution import (LINES_PER_BANDWIDTH, choose_segment, longest_segment,
                                                resolution_warnings, segment_for)

MODES = ((12.0, 0.02, 1.0), (47.0, 0.015, 0.6))


def two_mode_csv(path, seconds: float, rate: float = 500.0, seed: int = 5):
    """A shaker test on MODES, force → acceleration (the sample data's generator)."""
    return write_shaker_csv(path, MODES, seconds, rate, seed, fmt="%.9g")


def test_segment_rules():
    assert longest_segment(120_000) == 16384        # ≤ a quarter of the record: 7 Welch averages at 50 % overlap
    assert longest_segment(100) == 16
    # 12 Hz at ζ 0.02: 0.48 Hz wide; five lines of it at 2 kHz need a segment of at least 20 834 samples.
    assert segment_for(2000.0, 0.48) == 32768 and 2000.0 / segment_for(2000.0, 0.48) <= 0.48 / LINES_PER_BANDWIDTH
    assert resolution_warnings(np.array([12.0]), np.array([0.02]), 0.24, "record longer")[0].startswith(
        "mode at 12 Hz")
    assert resolution_warnings(np.array([12.0]), np.array([0.02]), 0.1, "record longer") == ()


def test_default_resolution_gives_the_damping(tmp_path):
    r = analyse_measured(two_mode_csv(tmp_path / "daq.csv", 240.0), "force")
    fn, zeta = r.identified.natural_hz, r.identified.damping_ratio
    for f_true, z_true, _ in MODES:
        k = int(np.argmin(np.abs(fn - f_true)))
        assert fn[k] == pytest.approx(f_true, rel=0.01) and zeta[k] == pytest.approx(z_true, rel=0.1)
    assert r.resolution.automatic and not r.resolution.warnings
    assert r.resolution.resolution_hz <= 2 * 0.015 * 47.0 / 3


def test_a_coarse_resolution_is_warned_about(tmp_path):
    path = two_mode_csv(tmp_path / "daq.csv", 240.0)
    given = analyse_measured(path, "force", nperseg=2048)        # 0.24 Hz lines: 2 across the 12 Hz peak
    assert not given.resolution.automatic and given.resolution.nperseg == 2048
    assert [w.split(":")[0] for w in given.resolution.warnings] == ["mode at 12.1 Hz"]
    assert "--nperseg" in given.resolution.warnings[0]
    short = analyse_measured(two_mode_csv(tmp_path / "short.csv", 30.0), "force")    # 0.24 Hz at most
    assert any("record longer" in w for w in short.resolution.warnings)


def test_choose_segment_keeps_a_given_segment_and_refines_once():
    calls = []

    def run(segment):
        calls.append(segment)
        return segment

    result, res = choose_segment(run, lambda s: (np.array([10.0]), np.array([0.2])), 100_000, 1000.0)
    # 4 Hz wide: the longest segment (16384) is finer than needed; 2048 gives Δf ≤ 0.8 Hz and more averages.
    assert calls == [16384, 2048] and result == 2048 and res.automatic and not res.warnings
    calls.clear()
    _, res = choose_segment(run, lambda s: (np.array([10.0]), np.array([0.2])), 100_000, 1000.0, nperseg=256)
    assert calls == [256] and res.nperseg == 256 and res.warnings
