"""Exact bottleneck distance (threshold search over the pairs within reach) against GUDHI's
exact algorithm (``e = 0``): hand calculations, ties, duplicates, values over ten decades,
dense non-local pairs (both our search and the hand-over to GUDHI) and packing-like pairs."""

from __future__ import annotations

import gudhi
import numpy as np
import pytest
from w2_helpers import random_diagram

import packings.topology.bottleneck_search as B
from packings.topology import bottleneck
from packings.topology.synthetic import perturb_network, random_contact_network


def _gudhi_exact(a, b):
    return float(gudhi.bottleneck_distance(np.ascontiguousarray(a[:, ::-1]),
                                           np.ascontiguousarray(b[:, ::-1]), 0))


def _both(a, b):
    """Ours by the search alone (never handed over) and by the default path."""
    return B.bottleneck_exact(a, b, max_pairs_per_point=np.inf), bottleneck(a, b)


def _grid_diagram(rng, k, step=0.25):
    """Points on a coarse grid: many equal pair distances and duplicate points."""
    x = rng.integers(0, 8, (k, 2)) * step
    return np.column_stack([x.max(axis=1), x.min(axis=1)])


def test_the_lower_bound_is_not_always_the_answer_a_hand_calculation():
    """A: (2, 0) and (2.1, 0), 1 and 1.05 from the diagonal; B: (2.05, 0), 0.05 from both.
    Every point has a partner 0.05 away (the lower bound), but only one of A's can have it:
    the other goes to the diagonal.  Best: (2.1, 0) to B's point, (2, 0) to the diagonal."""
    a = np.array([[2.0, 0.0], [2.1, 0.0]])
    b = np.array([[2.05, 0.0]])
    assert _both(a, b) == (1.0, 1.0)
    assert bottleneck(b, a) == 1.0


def test_a_pair_distance_is_the_answer_a_hand_calculation():
    """(1, 0) and (1.25, 0.25): L-infinity 0.25, both 0.5 from the diagonal."""
    a, b = np.array([[1.0, 0.0]]), np.array([[1.25, 0.25]])
    assert _both(a, b) == (0.25, 0.25)


def test_twenty_duplicates_each_side_all_need_the_shifted_cluster():
    """20 copies of (3, 0) against 20 copies of (3.1, 0.1): every copy must be matched
    across (1.5 from the diagonal), so the answer is the shift, 0.1 as a double."""
    a = np.tile([3.0, 0.0], (20, 1))
    b = np.tile([3.1, 0.1], (20, 1))
    shift = max(abs(3.1 - 3.0), abs(0.1 - 0.0))
    assert _both(a, b) == (shift, shift)
    # one copy fewer in B: one of A's copies goes to the diagonal at 1.5
    assert _both(a, b[:-1]) == (1.5, 1.5)


@pytest.mark.parametrize("kind", ["exponential", "grid", "duplicated"])
def test_equals_gudhis_exact_bottleneck_to_the_bit_on_random_diagrams(kind):
    rng = np.random.default_rng({"exponential": 1, "grid": 2, "duplicated": 3}[kind])
    for _ in range(150):
        n, m = rng.integers(1, 40, 2)
        if kind == "grid":
            a, b = _grid_diagram(rng, n), _grid_diagram(rng, m)
        else:
            a, b = random_diagram(rng, n), random_diagram(rng, m)
        if kind == "duplicated":
            b = np.vstack([a[rng.integers(0, n, n // 2)], b])
        ref = _gudhi_exact(a, b)
        assert _both(a, b) == (ref, ref), (a, b)


def test_values_over_ten_decades():
    """Forces from 1e-10 to 1 (an event's energy jump): no value is lost to rounding."""
    rng = np.random.default_rng(4)
    for _ in range(40):
        a = 10.0 ** rng.uniform(-10, 0, (30, 2))
        a = np.column_stack([a.max(axis=1), a.min(axis=1)])
        b = a * np.exp(0.01 * rng.standard_normal(a.shape))
        b = np.column_stack([b.max(axis=1), b.min(axis=1)])
        ref = _gudhi_exact(a, b)
        assert _both(a, b) == (ref, ref)


def _network_pairs(n):
    i, j, fn, _ = random_contact_network(n, seed=5)
    i2, j2, f2 = perturb_network(i, j, fn, rel=0.01, n_change=10, seed=6)
    from packings.topology import diagrams

    d1, d2 = diagrams(i, j, fn), diagrams(i2, j2, f2)
    rng = np.random.default_rng(7)
    d3 = diagrams(i, j, fn * np.exp(0.1 * rng.standard_normal(fn.size)))
    return {"consecutive": (d1[1], d2[1]), "perturbed": (d1[0], d3[0])}


@pytest.mark.parametrize("name", ["consecutive", "perturbed"])
def test_packing_like_pairs_equal_gudhi(name):
    a, b = _network_pairs(700)[name]
    ref = _gudhi_exact(a, b)
    assert _both(a, b) == (ref, ref)


def test_a_dense_pair_is_handed_to_gudhi_and_a_sparse_one_is_not(monkeypatch):
    calls = []
    real = B._gudhi
    monkeypatch.setattr(B, "_gudhi", lambda *x: calls.append(1) or real(*x))
    rng = np.random.default_rng(8)
    a = random_diagram(rng, 1000, 1e-3) + [1.0, 0.0]  # a tight cluster far from the diagonal
    a[:, 0] = np.maximum(a[:, 0], a[:, 1])
    b = a[rng.permutation(1000)][:800] * (1 + 1e-3 * rng.standard_normal((800, 2)))
    b[:, 0] = np.maximum(b[:, 0], b[:, 1])
    assert 1000 * 800 > B.MAX_PAIRS_PER_POINT * 1800  # every pair within reach: dense
    assert bottleneck(a, b) == _gudhi_exact(a, b) and calls == [1]
    calls.clear()
    c, d = _network_pairs(300)["consecutive"]
    assert bottleneck(c, d) == _gudhi_exact(c, d) and calls == []


def test_symmetric_and_zero_on_equal_diagrams():
    rng = np.random.default_rng(9)
    a, b = random_diagram(rng, 50), random_diagram(rng, 60)
    assert bottleneck(a, b) == bottleneck(b, a)
    assert B.bottleneck_exact(a, a.copy()) == 0.0


def test_one_empty_diagram_matches_gudhi():
    rng = np.random.default_rng(10)
    a = random_diagram(rng, 25)
    ref = float(gudhi.bottleneck_distance(np.ascontiguousarray(a[:, ::-1]),
                                          np.empty((0, 2)), 0))
    assert bottleneck(a, np.empty((0, 2))) == ref


def test_gudhis_value_is_snapped_to_the_candidate_or_recomputed_exactly(monkeypatch):
    """Within a band holding one candidate the fast value is snapped to it; a band holding
    several sends the pair to GUDHI's exact algorithm: both give the exact value."""
    a, b = _network_pairs(300)["perturbed"]
    pa, pb = B.to_diagonal(a), B.to_diagonal(b)
    ref = _gudhi_exact(a, b)
    assert B._gudhi(a, b, pa, pb) == ref
    monkeypatch.setattr(B, "BAND", 0.5)  # many candidates in the band
    assert B._gudhi(a, b, pa, pb) == ref
    lo, hi = ref * 0.5, ref * 1.5
    d = np.maximum(np.abs(a[:, None, 0] - b[None, :, 0]), np.abs(a[:, None, 1] - b[None, :, 1]))
    assert np.array_equal(np.unique(B._pairs_in_band(a, b, lo, hi)),
                          np.unique(d[(d >= lo) & (d <= hi)]))


@pytest.mark.slow
@pytest.mark.parametrize("limit", [4, B.MAX_PAIRS_PER_POINT, np.inf])
def test_random_pairs_of_every_kind_equal_gudhi_exact(limit):
    """200 random pairs per path (spread over 1e-6 .. 1e3, ties on a grid, near-copies of
    one diagram with a few points more), with the hand-over to GUDHI at 4 pairs per point
    (nearly always), at the default limit and never: every value equal to GUDHI's e = 0."""
    rng = np.random.default_rng(123)
    for case in range(200):
        n, m = (int(x) for x in rng.integers(1, 300, 2))
        scale = float(rng.choice([1e-6, 1.0, 1e3]))
        kind = case % 3
        if kind == 1:
            a, b = _grid_diagram(rng, n, 0.125 * scale), _grid_diagram(rng, m, 0.125 * scale)
        else:
            a, b = random_diagram(rng, n, scale), random_diagram(rng, m, scale)
        if kind == 2:
            b = np.vstack([a * (1 + 1e-4 * rng.standard_normal(a.shape)), b[:3]])
            b[:, 0] = np.maximum(b[:, 0], b[:, 1])
        assert B.bottleneck_exact(a, b, max_pairs_per_point=limit) == _gudhi_exact(a, b), case
