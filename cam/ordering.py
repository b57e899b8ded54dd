"""Ordering of cuts to shorten the rapids between them (bpy-free).

A job is a set of paths that each start at one point and end at another; the
tool rapids from the end of one to the start of the next. Choosing the order
(and, for paths that may be cut either way, the direction) is an asymmetric
travelling-salesman path problem: the cost of going from path i to path j
is |end_i - start_j|, which differs from |end_j - start_i|.

`order_paths()` builds a tour by nearest neighbour from the origin, then
improves it with 2-opt moves (only when every path is reversible: reversing
a run of the tour also reverses each path in it, so only the two links at
the run's ends change) and Or-opt moves (a run of 1 to 3 consecutive paths
moved elsewhere, direction kept, so valid for one-way paths too), each move
taken only when it shortens the total rapid length. Costs are evaluated for
all candidate positions at once with numpy, so one improvement pass is
O(n^2) arithmetic in vectorised form.
"""
from __future__ import annotations

import numpy as np

_EPS = 1e-9


def _nearest_neighbour(starts: np.ndarray, ends: np.ndarray, reversible: bool, origin) -> tuple[list, list]:
    n = len(starts)
    visited = np.zeros(n, dtype=bool)
    order: list[int] = []
    flipped: list[bool] = []
    if origin is None:
        # Start from the path whose start is lowest-left: any choice is fine, this one is stable.
        first = int(np.lexsort((starts[:, 1], starts[:, 0]))[0])
        order.append(first)
        flipped.append(False)
        visited[first] = True
        pos = ends[first]
    else:
        pos = np.asarray(origin, dtype=np.float64)[:2]
    while len(order) < n:
        d_start = np.hypot(starts[:, 0] - pos[0], starts[:, 1] - pos[1])
        d_start[visited] = np.inf
        i = int(np.argmin(d_start))
        best, flip = d_start[i], False
        if reversible:
            d_end = np.hypot(ends[:, 0] - pos[0], ends[:, 1] - pos[1])
            d_end[visited] = np.inf
            j = int(np.argmin(d_end))
            if d_end[j] < best:
                i, flip = j, True
        order.append(i)
        flipped.append(flip)
        visited[i] = True
        pos = starts[i] if flip else ends[i]
    return order, flipped


def _entry_exit(starts, ends, order, flipped):
    o = np.asarray(order, dtype=np.int64)
    f = np.asarray(flipped, dtype=bool)
    a = np.where(f[:, None], ends[o], starts[o])  # where each path is entered
    b = np.where(f[:, None], starts[o], ends[o])  # where it is left
    return a, b


def rapid_length(starts, ends, order, flipped, origin=None) -> float:
    """Total rapid distance of a tour (from origin if given)."""
    starts = np.asarray(starts, dtype=np.float64)[:, :2]
    ends = np.asarray(ends, dtype=np.float64)[:, :2]
    if len(order) == 0:
        return 0.0
    a, b = _entry_exit(starts, ends, order, flipped)
    total = float(np.hypot(*(a[1:] - b[:-1]).T).sum())
    if origin is not None:
        total += float(np.hypot(*(a[0] - np.asarray(origin, dtype=np.float64)[:2])))
    return total


def _two_opt(starts, ends, order, flipped, origin, max_passes):
    n = len(order)
    a, b = _entry_exit(starts, ends, order, flipped)
    order = np.asarray(order, dtype=np.int64)
    flipped = np.asarray(flipped, dtype=bool)
    org = None if origin is None else np.asarray(origin, dtype=np.float64)[:2]
    for _ in range(max_passes):
        improved = False
        for i in range(n):
            prev = org if i == 0 else b[i - 1]
            bj = b[i:]  # j from i (flip one path) to n - 1
            # the path after j (none for the last one)
            an = a[i + 1:]
            old_next = np.zeros(len(bj))
            new_next = np.zeros(len(bj))
            if len(an):
                old_next[:-1] = np.hypot(bj[:-1, 0] - an[:, 0], bj[:-1, 1] - an[:, 1])
                new_next[:-1] = np.hypot(a[i, 0] - an[:, 0], a[i, 1] - an[:, 1])
            if prev is None:
                delta = new_next - old_next
            else:
                delta = (np.hypot(bj[:, 0] - prev[0], bj[:, 1] - prev[1]) + new_next
                         - np.hypot(prev[0] - a[i, 0], prev[1] - a[i, 1]) - old_next)
            k = int(np.argmin(delta))
            if delta[k] < -_EPS:
                j = i + k
                a[i:j + 1], b[i:j + 1] = b[i:j + 1][::-1].copy(), a[i:j + 1][::-1].copy()
                order[i:j + 1] = order[i:j + 1][::-1].copy()
                flipped[i:j + 1] = ~flipped[i:j + 1][::-1]
                improved = True
        if not improved:
            break
    return list(order), list(flipped)


def _or_opt(starts, ends, order, flipped, origin, max_passes):
    n = len(order)
    org = None if origin is None else np.asarray(origin, dtype=np.float64)[:2]

    def link(p, q):
        return float(np.hypot(*(p - q)))

    for _ in range(max_passes):
        improved = False
        for seg_len in (1, 2, 3):
            i = 0
            while i + seg_len <= n:
                a, b = _entry_exit(starts, ends, order, flipped)
                j = i + seg_len - 1  # run [i, j]
                prev = b[i - 1] if i > 0 else org
                nxt = a[j + 1] if j + 1 < n else None
                gain = (link(prev, a[i]) if prev is not None else 0.0) + (link(b[j], nxt) if nxt is not None else 0.0)
                if prev is not None and nxt is not None:
                    gain -= link(prev, nxt)
                # The tour without the run, then insert the run after position k of that tour
                # (k = -1: at the front).
                rest = [x for x in range(n) if x < i or x > j]
                m = len(rest)
                if m == 0:  # the run is the whole tour: nowhere else to put it
                    break
                ra, rb = a[rest], b[rest]
                ks = np.arange(-1, m)
                # link into the run
                if org is not None:
                    before = np.vstack([org[None, :], rb])
                    into = np.hypot(before[:, 0] - a[i, 0], before[:, 1] - a[i, 1])
                else:
                    before = np.vstack([np.zeros((1, 2)), rb])
                    into = np.hypot(before[:, 0] - a[i, 0], before[:, 1] - a[i, 1])
                    into[0] = 0.0
                after_exists = ks + 1 < m
                after = ra[np.minimum(ks + 1, m - 1)]
                out_of = np.where(after_exists, np.hypot(b[j, 0] - after[:, 0], b[j, 1] - after[:, 1]), 0.0)
                broken = np.where(after_exists, np.hypot(before[:, 0] - after[:, 0], before[:, 1] - after[:, 1]), 0.0)
                if org is None:
                    broken[0] = 0.0
                cost = into + out_of - broken
                # Inserting where it was changes nothing; skip that position.
                cost[i] = np.inf  # rest[i - 1] is the element before the run
                k = int(np.argmin(cost))
                if cost[k] < gain - _EPS:
                    run_o, run_f = order[i:j + 1], flipped[i:j + 1]
                    rest_o = [order[x] for x in rest]
                    rest_f = [flipped[x] for x in rest]
                    # cost index k = insert after rest[k - 1] (k = 0: at the front)
                    order = rest_o[:k] + run_o + rest_o[k:]
                    flipped = rest_f[:k] + run_f + rest_f[k:]
                    improved = True
                i += 1
        if not improved:
            break
    return order, flipped


def order_paths(starts, ends, reversible=True, origin=None, max_passes: int = 4,
                or_opt_limit: int = 400) -> tuple[list[int], list[bool]]:
    """Order paths to shorten the rapids between them.

    starts, ends: (n, 2) or (n, 3) start and end points of each path (z ignored).
    reversible: a path may be cut from its end to its start (one bool for all, or one per path).
    origin: where the tool is before the first path (None: free start).
    Returns (order, flipped): the path indices in cutting order and whether each is cut reversed.
    Or-opt runs on tours up to `or_opt_limit` paths (it is O(n^2) per pass in Python loops).
    """
    starts = np.asarray(starts, dtype=np.float64).reshape(-1, np.shape(starts)[-1] if len(starts) else 2)[:, :2]
    ends = np.asarray(ends, dtype=np.float64).reshape(-1, np.shape(ends)[-1] if len(ends) else 2)[:, :2]
    n = len(starts)
    if len(ends) != n:
        raise ValueError(f"order_paths: {n} starts but {len(ends)} ends")
    if n == 0:
        return [], []
    rev = np.broadcast_to(np.asarray(reversible, dtype=bool), (n,))
    if rev.all():
        order, flipped = _nearest_neighbour(starts, ends, True, origin)
    elif not rev.any():
        order, flipped = _nearest_neighbour(starts, ends, False, origin)
    else:
        # Mixed: treat one-way paths as having only their start as an entry.
        s2 = starts.copy()
        e2 = ends.copy()
        order, flipped = _nearest_neighbour(s2, e2, True, origin)
        for k, (i, f) in enumerate(zip(order, flipped)):
            if f and not rev[i]:
                flipped[k] = False
    if n >= 3 and rev.all():
        order, flipped = _two_opt(starts, ends, order, flipped, origin, max_passes)
    if 3 <= n <= or_opt_limit:
        order, flipped = _or_opt(starts, ends, order, flipped, origin, max_passes)
    return list(map(int, order)), list(map(bool, flipped))
