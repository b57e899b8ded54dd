"""The shared 2D rules of cam/outlines.py: the plane depths count from, and the thinning of
over-sampled outlines (issue 17)."""
from __future__ import annotations

import numpy as np
import pytest

from intaglio.cam import outlines as ol
from intaglio.cam.operations import OperationInputs


def _gap(points, loop):
    """Distance of each point to the closed polygon `loop`."""
    a, b = loop, np.roll(loop, -1, axis=0)
    d = b - a
    t = np.clip(((points[:, None] - a[None]) * d[None]).sum(-1) / (d * d).sum(-1)[None], 0.0, 1.0)
    return np.linalg.norm(points[:, None] - a[None] - t[..., None] * d[None], axis=-1).min(axis=1)


def test_depths_count_from_the_outlines_plane_else_the_stock_top():
    square = np.array([[0.0, 0.0], [10.0, 0.0], [10.0, 10.0], [0.0, 10.0]])
    stock = dict(stock_min=np.array([-5.0, -5.0, -20.0]), stock_max=np.array([15.0, 15.0, 8.0]))
    assert ol.top_z(OperationInputs(loops=[square], **stock)) == 8.0
    assert ol.top_z(OperationInputs(loops=[square])) == 0.0
    lifted = np.column_stack([square, np.full(4, 3.5)])
    assert ol.top_z(OperationInputs(loops=[lifted], **stock)) == 3.5  # its own plane, not the stock top
    bad = lifted.copy()
    bad[2, 2] = np.nan
    with pytest.raises(ValueError, match="outline loop 0 has a point whose height is not a finite number"):
        ol.top_z(OperationInputs(loops=[bad]))


@pytest.mark.parametrize("seed", range(4))
def test_thinning_stays_within_a_quarter_of_the_tolerance_both_ways(seed):
    rng = np.random.default_rng(seed)
    n, tol = 20_000, 0.01
    t = np.sort(rng.uniform(0.0, 2 * np.pi, n))
    r = 10.0 + 0.5 * np.sin(7 * t) + rng.uniform(-0.0005, 0.0005, n)  # a wobble below the tolerance
    loop = np.stack([r * np.cos(t), r * np.sin(t)], axis=1)
    thin = ol.simplify_loop(loop, tol)
    assert 3 <= len(thin) < n / 4
    assert _gap(loop[::41], thin).max() <= 0.25 * tol + 1e-12
    assert np.isin(thin @ [1, 1j], loop @ [1, 1j]).all()  # its vertices are the outline's own


def test_outlines_sampled_at_the_tolerance_are_kept_exactly():
    t = np.arange(400) * (2 * np.pi / 400)  # 0.16 mm chords on a 10 mm circle: not over-sampled at 0.01 mm
    loop = np.stack([10 * np.cos(t), 10 * np.sin(t)], axis=1)
    assert ol.simplify_loop(loop, 0.01) is loop
    # a square with one over-sampled side: only that side's inner points go
    side = np.stack([np.linspace(0.0, 10.0, 2001)[1:-1], np.zeros(1999)], axis=1)
    square = np.vstack([[[0.0, 0.0]], side, [[10.0, 0.0], [10.0, 10.0], [0.0, 10.0]]])
    np.testing.assert_array_equal(ol.simplify_loop(square, 0.01), [[0, 0], [10, 0], [10, 10], [0, 10]])
