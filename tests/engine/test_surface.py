"""intaglio_native.Surface: validation, degenerate counting, bounds; cutter validation."""
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import intaglio_native as ig

QUAD = np.array([[0, 0, 0], [10, 0, 0], [10, 10, 1], [0, 10, 1]], dtype=np.float64)
QUAD_TRIS = np.array([[0, 1, 2], [0, 2, 3]])


def test_counts_and_bounds():
    s = ig.Surface(QUAD, QUAD_TRIS)
    assert (s.vertex_count, s.triangle_count, s.input_triangle_count, s.degenerate_count) == (4, 2, 2, 0)
    np.testing.assert_array_equal(s.bounds, [[0, 0, 0], [10, 10, 1]])


@pytest.mark.parametrize("bad, what", [(np.nan, "NaN"), (np.inf, "infinite"), (-np.inf, "infinite")])
def test_non_finite_vertex_is_named(bad, what):
    v = QUAD.copy()
    v[2, 1] = bad
    with pytest.raises(ValueError, match=f"vertex 2 has a {what} y coordinate"):
        ig.Surface(v, QUAD_TRIS)


@pytest.mark.parametrize("index", [4, 100, -1])
def test_out_of_range_index_is_named(index):
    tris = QUAD_TRIS.copy()
    tris[1, 2] = index
    with pytest.raises(ValueError, match=f"triangle 1 refers to vertex {index}, but there are only 4 vertices"):
        ig.Surface(QUAD, tris)


def test_shapes_and_dtypes_are_checked():
    with pytest.raises(ValueError, match=r"vertices must have shape \(N, 3\), got \(4, 2\)"):
        ig.Surface(QUAD[:, :2], QUAD_TRIS)
    with pytest.raises(ValueError, match=r"triangles must have shape \(N, 3\), got \(6,\)"):
        ig.Surface(QUAD, QUAD_TRIS.ravel())
    with pytest.raises(ValueError, match="triangles must be integer vertex indices"):
        ig.Surface(QUAD, QUAD_TRIS.astype(np.float64))


def test_degenerate_triangles_are_skipped_and_counted():
    v = np.vstack([QUAD, [[5, 0, 0], [20, 20, 20]]])  # vertex 4 is on the edge 0-1
    tris = np.array([[0, 1, 2], [0, 0, 1], [0, 4, 1], [3, 3, 3], [0, 2, 3]])
    s = ig.Surface(v, tris)
    assert s.triangle_count == 2 and s.degenerate_count == 3
    np.testing.assert_array_equal(s.bounds, [[0, 0, 0], [10, 10, 1]])  # the unused vertex 5 does not count


def test_empty_surface_has_nan_bounds():
    s = ig.Surface(np.zeros((0, 3)), np.zeros((0, 3), dtype=np.int32))
    assert s.triangle_count == 0 and np.isnan(s.bounds).all()


def test_int32_and_int64_indices_agree():
    a = ig.Surface(QUAD, QUAD_TRIS.astype(np.int32))
    b = ig.Surface(QUAD, QUAD_TRIS.astype(np.int64))
    np.testing.assert_array_equal(a.bounds, b.bounds)


@settings(max_examples=50, deadline=None)
@given(st.integers(1, 200), st.integers(0, 2**31 - 1))
def test_random_soups_validate(n, seed):
    rng = np.random.default_rng(seed)
    v = rng.normal(size=(n + 2, 3)) * 50
    t = rng.integers(0, n + 2, size=(n, 3))
    s = ig.Surface(v, t)
    repeated = (t[:, 0] == t[:, 1]) | (t[:, 1] == t[:, 2]) | (t[:, 0] == t[:, 2])
    assert s.triangle_count + s.degenerate_count == n
    assert s.degenerate_count >= int(repeated.sum())
    if s.triangle_count:
        used = v[np.unique(t[~repeated])]
        assert (s.bounds[0] >= used.min(axis=0) - 1e-12).all() and (s.bounds[1] <= used.max(axis=0) + 1e-12).all()


@pytest.mark.parametrize("make, message", [
    (lambda: ig.FlatCutter(0, 10), "FlatCutter: diameter must be a positive number of mm, got 0"),
    (lambda: ig.BallCutter(-3, 10), "BallCutter: diameter must be a positive number of mm, got -3"),
    (lambda: ig.FlatCutter(3, 0), "cutting length must be a positive"),
    (lambda: ig.BullCutter(6, 3.5, 10), "corner radius 3.5 mm is larger than the radius 3 mm"),
    (lambda: ig.BullCutter(6, 0, 10), "corner radius must be a positive"),
    (lambda: ig.VCutter(6, 0, 10), "included angle must be between 0 and 180 degrees, got 0"),
    (lambda: ig.VCutter(6, 180, 10), "got 180"),
    (lambda: ig.FlatCutter(float("nan"), 10), "diameter must be a positive number of mm, got nan"),
])
def test_bad_cutters_are_rejected(make, message):
    with pytest.raises(ValueError, match=message):
        make()


def test_cutter_profiles():
    assert ig.FlatCutter(6, 10).profile_height(2.9) == 0
    assert ig.BallCutter(6, 10).profile_height(3) == pytest.approx(3)
    bull = ig.BullCutter(6, 1, 10)
    assert bull.profile_height(2) == 0 and bull.profile_height(3) == pytest.approx(1)
    v = ig.VCutter(10, 60, 20)
    assert v.angle == pytest.approx(60) and v.profile_height(5) == pytest.approx(5 / np.tan(np.radians(30)))
    assert all(isinstance(c, ig.Cutter) for c in (bull, v))


def test_cancel_token_and_threads():
    t = ig.CancelToken()
    assert not t.cancelled
    t.cancel()
    assert t.cancelled
    t.reset()
    assert not t.cancelled
    assert ig.thread_count(3) == 3 and ig.thread_count(0) >= 1
