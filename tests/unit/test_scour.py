"""Scour metrics on synthetic beds whose answers are known."""
import numpy as np
import pytest

from taichi_sph.validation.scour import scour_metrics

DX = 0.01


def _bed(pit_left=0.05, pit_right=0.05, depth_left=0.04, depth_right=0.04):
    """A bed 1 m long with its top at 0.2 m and a rectangular pit about x = 0.5 m, cut
    ``pit_left``/``pit_right`` to each side and as deep, at geostatic stress."""
    xs = np.arange(DX / 2, 1.0, DX)
    ys = np.arange(DX / 2, 0.2, DX)
    gx, gy = np.meshgrid(xs, ys)
    x = np.column_stack([gx.ravel(), gy.ravel()])
    left = (x[:, 0] > 0.5 - pit_left) & (x[:, 0] < 0.5) & (x[:, 1] > 0.2 - depth_left)
    right = (x[:, 0] > 0.5) & (x[:, 0] < 0.5 + pit_right) & (x[:, 1] > 0.2 - depth_right)
    x = x[~(left | right)]
    return x, -2000.0 * 9.81 * (0.2 - x[:, 1])


def test_a_symmetric_pit():
    x, syy = _bed()
    m = scour_metrics(x, syy, DX, 0.2, 0.5, (0.0, 1.0), 2000.0, 9.81)
    assert m["max_depth_m"] == pytest.approx(0.04)
    assert m["left_depth_m"] == pytest.approx(0.04) and m["right_depth_m"] == pytest.approx(0.04)
    assert m["width_m"] == pytest.approx(0.10)
    assert m["left_width_m"] == pytest.approx(0.05) and m["right_width_m"] == pytest.approx(0.05)
    assert m["pit_area_m2"] == pytest.approx(0.10 * 0.04)
    assert m["heap_area_m2"] == pytest.approx(0.0)
    assert m["stress_front_depth_m"] == 0.0                 # geostatic everywhere


def test_an_asymmetric_pit_and_a_stress_wave():
    x, syy = _bed(pit_left=0.03, pit_right=0.08, depth_left=0.02, depth_right=0.06)
    wave = (x[:, 1] > 0.2 - 0.105) & (np.abs(x[:, 0] - 0.5) < 0.1)
    syy[wave] *= 1.5                                        # 50% above geostatic, 10 cm deep
    m = scour_metrics(x, syy, DX, 0.2, 0.5, (0.0, 1.0), 2000.0, 9.81, fraction=0.1)
    assert m["left_depth_m"] == pytest.approx(0.02) and m["right_depth_m"] == pytest.approx(0.06)
    assert m["left_width_m"] == pytest.approx(0.03) and m["right_width_m"] == pytest.approx(0.08)
    assert m["pit_area_m2"] == pytest.approx(0.03 * 0.02 + 0.08 * 0.06)
    assert m["stress_front_depth_m"] == pytest.approx(0.105 - DX / 2, abs=DX / 2)
