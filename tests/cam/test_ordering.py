"""Cut ordering: the TSP heuristic against brute force on small cases, and invariants."""
from __future__ import annotations

import itertools

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from intaglio.cam import ordering


def brute_force(starts, ends, reversible, origin):
    n = len(starts)
    best = np.inf
    s = [tuple(map(float, p)) for p in starts]
    e = [tuple(map(float, p)) for p in ends]
    for perm in itertools.permutations(range(n)):
        flips = itertools.product([False, True], repeat=n) if reversible else [(False,) * n]
        for f in flips:
            pos, total = origin, 0.0
            for i, fl in zip(perm, f):
                a, b = (e[i], s[i]) if fl else (s[i], e[i])
                total += ((a[0] - pos[0]) ** 2 + (a[1] - pos[1]) ** 2) ** 0.5
                pos = b
            best = min(best, total)
    return best


def nn_only(starts, ends, reversible, origin):
    order, flipped = ordering._nearest_neighbour(np.asarray(starts), np.asarray(ends), reversible, origin)
    return ordering.rapid_length(starts, ends, order, flipped, origin)


points = st.lists(st.tuples(st.floats(-50, 50), st.floats(-50, 50)), min_size=10, max_size=10)


@settings(max_examples=25, deadline=None)
@given(points, st.booleans())
def test_close_to_optimal_and_never_worse_than_nearest_neighbour(pts, reversible):
    p = np.array(pts)
    starts, ends = p[:5], p[5:]
    origin = (0.0, 0.0)
    order, flipped = ordering.order_paths(starts, ends, reversible, origin)
    assert sorted(order) == list(range(5))
    if not reversible:
        assert not any(flipped)
    got = ordering.rapid_length(starts, ends, order, flipped, origin)
    assert got <= nn_only(starts, ends, reversible, origin) + 1e-9
    assert got >= brute_force(starts, ends, reversible, origin) - 1e-9


@pytest.mark.parametrize("reversible", [False, True])
def test_close_to_the_optimum_on_random_instances(reversible):
    # 6 paths, brute-forced: on average within 5% of the optimum, never worse than 1.5x
    rng = np.random.default_rng(11)
    ratios = []
    for _ in range(12 if reversible else 30):
        starts, ends = rng.uniform(0, 10, (6, 2)), rng.uniform(0, 10, (6, 2))
        order, flipped = ordering.order_paths(starts, ends, reversible, (0.0, 0.0))
        got = ordering.rapid_length(starts, ends, order, flipped, (0.0, 0.0))
        ratios.append(got / brute_force(starts, ends, reversible, (0.0, 0.0)))
    assert np.mean(ratios) <= 1.05
    assert max(ratios) <= 1.5


def test_reversal_is_used_for_chains_laid_end_to_end():
    # segments along a line, every other one pointing backwards
    starts, ends = [], []
    for i in range(20):
        a, b = (2.0 * i, 0.0), (2.0 * i + 1.0, 0.0)
        if i % 2:
            a, b = b, a
        starts.append(a)
        ends.append(b)
    order, flipped = ordering.order_paths(starts, ends, True, origin=(0.0, 0.0))
    assert ordering.rapid_length(starts, ends, order, flipped, (0.0, 0.0)) == pytest.approx(19.0)
    assert order == list(range(20))
    assert flipped == [bool(i % 2) for i in range(20)]


def test_two_opt_undoes_a_crossing_tour():
    rng = np.random.default_rng(3)
    pts = rng.uniform(0, 100, (300, 2))
    order, flipped = ordering.order_paths(pts, pts, True)
    tour = pts[order]
    length = np.hypot(*np.diff(tour, axis=0).T).sum()
    nn = nn_only(pts, pts, True, None)
    assert length < nn


def test_empty_and_mismatched():
    assert ordering.order_paths(np.zeros((0, 2)), np.zeros((0, 2))) == ([], [])
    with pytest.raises(ValueError, match="starts but"):
        ordering.order_paths(np.zeros((2, 2)), np.zeros((3, 2)))


@pytest.mark.parametrize("n", [1, 2, 3])
@pytest.mark.parametrize("reversible", [False, True])
def test_tiny_jobs_order_without_error(n, reversible):
    # A run as long as the whole tour has nowhere to move (a single profile loop hit this).
    rng = np.random.default_rng(n)
    order, flipped = ordering.order_paths(rng.random((n, 2)), rng.random((n, 2)), reversible=reversible)
    assert sorted(order) == list(range(n)) and len(flipped) == n
    assert reversible or not any(flipped)
