"""Exact sparse W2 (column generation + auction start + SSP + dual certificate) against POT:
random, clustered, tied and degenerate diagrams, non-local matchings, determinism."""

from __future__ import annotations

import numpy as np
import pytest
from w2_helpers import pot_w2, random_diagram

import packings.topology as T
from packings.topology.w2 import Tuning
from packings.topology.w2.auction import solve_auction
from packings.topology.w2.candidates import AuctionGraph as _AuctionGraph
from packings.topology.w2.candidates import build_tree as _btree
from packings.topology.w2.candidates import candidates as _candidates
from packings.topology.w2.candidates import csr as _csr
from packings.topology.w2.candidates import line_arcs as _line_arcs
from packings.topology.w2.candidates import nearest as _nearest
from packings.topology.w2.certificate import certify as _certify
from packings.topology.w2.points import diagonal_cost as _diag_cost
from packings.topology.w2.points import order_pair as _order_pair
from packings.topology.w2.strategy import solve_sparse
from packings.topology.w2.tuning import W2Info


def _clustered(rng, k, n_clusters=5):
    c = random_diagram(rng, n_clusters, 2.0)
    pts = c[rng.integers(0, n_clusters, k)] + 0.01 * rng.standard_normal((k, 2))
    pts[:, 1] = np.minimum(np.abs(pts[:, 1]), pts[:, 0])
    return pts


def _check(a, b, rel=1e-9, **kw):
    ref = pot_w2(a, b)
    val, info = T.wasserstein(a, b, method="sparse", return_info=True, **kw)
    assert info.method in ("sparse", "trivial"), info.notes
    assert abs(val - ref) <= rel * ref + 1e-14, (val, ref, info.notes)
    assert T.wasserstein(b, a, method="sparse", **kw) == val  # bit-for-bit symmetric
    return val, info


@pytest.mark.parametrize("seed", range(6))
@pytest.mark.parametrize("k", [1, 3, 32])
def test_random_and_clustered_vs_pot(seed, k):
    rng = np.random.default_rng(seed)
    n, m = rng.integers(20, 400, 2)
    _check(random_diagram(rng, n), random_diagram(rng, m), k=k)
    _check(_clustered(rng, n), _clustered(rng, m), k=k)
    _check(random_diagram(rng, n), _clustered(rng, m), k=k)  # nothing local at all


def test_ties_vs_pot():
    rng = np.random.default_rng(3)
    grid = np.array([[x, y] for x in range(1, 8) for y in range(0, 8) if y < x], float) / 8
    a = grid[rng.integers(0, len(grid), 500)]
    b = grid[rng.integers(0, len(grid), 450)]
    _check(a, b, k=2)
    _check(a, b)
    _check(np.tile([0.5, 0.25], (400, 1)), np.tile([0.75, 0.25], (350, 1)), k=1)


def test_degenerate():
    rng = np.random.default_rng(9)
    d = rng.random(300)
    on_diag = np.column_stack([d, d])
    on_diag2 = np.column_stack([d[:200] * 0.5, d[:200] * 0.5])
    assert T.wasserstein(on_diag, on_diag2, method="sparse") == pytest.approx(0.0, abs=1e-14)
    assert pot_w2(on_diag, on_diag2) == pytest.approx(0.0, abs=1e-14)
    a = random_diagram(rng, 200)
    _check(a, on_diag)
    one, other = np.array([[1.0, 0.2]]), np.array([[0.9, 0.1]])
    _check(one, other)
    _check(one, a)
    e = np.zeros((0, 2))
    ref = np.sqrt(np.sum(0.5 * (a[:, 0] - a[:, 1]) ** 2))
    assert T.wasserstein(a, e, method="sparse") == pytest.approx(ref, rel=1e-14)
    assert T.wasserstein(e, e, method="sparse") == 0.0


def _net(n, seed):
    from packings.topology.synthetic import random_contact_network

    return random_contact_network(n, seed=seed)


def test_non_local_matchings_exact_and_deterministic():
    i, j, fn, _ = _net(4000, 5)
    rng = np.random.default_rng(6)
    a = T.diagrams(i, j, fn)[0]
    b = T.diagrams(i, j, fn * np.exp(0.1 * rng.standard_normal(fn.size)))[0]
    v1, info = _check(a, b)
    assert info.rounds >= 1 and info.gap_bound <= 1e-11 * v1**2
    assert T.wasserstein(a, b, method="sparse") == v1  # deterministic
    c = T.diagrams(*_net(1500, 7)[:3])[1]
    d = T.diagrams(*_net(1500, 8)[:3])[1]
    _check(c, d)


def test_solver_paths_agree():
    """Column-reduction start and auction start give the optimum (to round-off)."""
    c = T.diagrams(*_net(1200, 17)[:3])[1]
    d = T.diagrams(*_net(1200, 18)[:3])[1]
    a, b = _order_pair(c, d)
    ref = pot_w2(a, b)
    for init in ("auction", "column"):
        val, info = solve_sparse(a, b, init=init)
        assert val is not None and abs(val - ref) <= 1e-9 * ref, (init, info.notes)


@pytest.mark.parametrize("per_row", [1, 16, None])
def test_certificate_matches_brute_force(per_row):
    """The k-d tree certificate finds every row's exact violation over the complete graph
    and its most violating arcs (ties by column), as the dense reduced costs say."""
    c = T.diagrams(*_net(1500, 27)[:3])[1]
    d = T.diagrams(*_net(1500, 28)[:3])[1]
    a, b = _order_pair(c, d)
    from packings.topology.w2._ssp import solve_sparse_transport

    n, m = len(a), len(b)
    rows, cols = _candidates(a, b, 8)
    indptr, indices, cost, rows = _csr(n, m, rows, cols, a, b)
    state = (np.full(n, -1, np.int64), np.full(m, -1, np.int64), np.zeros(m),
             np.zeros(n + 1), np.zeros(m + 1), np.zeros(1, np.int64))
    solve_sparse_transport(n, m, indptr, indices, cost, _diag_cost(a), _diag_cost(b), state,
                           False, -1)
    piS, piT = state[3], state[4]
    row_viol, bi, bj = _certify(a, b, piS, piT, _btree(b), per_row=per_row)
    rc = ((a[:, None, :] - b[None, :, :]) ** 2).sum(-1) + piS[:n, None] - piT[None, :m]
    assert np.allclose(row_viol, np.maximum(-rc.min(axis=1), 0.0), rtol=0, atol=1e-14)
    assert (row_viol > 1e-9).sum() > 10  # k = 8 misses arcs of this non-local pair
    noise = 1e-12 * (1.0 + 2 * np.abs(piT).max() + np.abs(piS).max() + (a.max() + b.max()) ** 2)
    want_i, want_j = [], []
    for i in range(n):
        js = np.flatnonzero(rc[i] < -noise)
        js = js[np.lexsort((js, rc[i, js]))][:per_row]
        want_i += [i] * js.size
        want_j += js.tolist()
    assert bi.tolist() == want_i
    assert bj.tolist() == want_j


def _auction_only(a, b, k=32, rtol=1e-11, **kw):
    """The auction path alone (no SSP start, no SSP fallback)."""

    a, b = _order_pair(a, b)
    info = W2Info.empty()
    rows, cols = _candidates(a, b, k)
    t = Tuning(k=k, rtol=rtol, widen=kw.get("widen", 4),
               nonlocal_share=kw.get("nonlocal_share", 0.25))
    val = solve_auction(a, b, rows, cols, info, t)
    return val, info


@pytest.mark.parametrize("seed", range(4))
@pytest.mark.parametrize("k", [2, 32])
def test_auction_path_exact_vs_pot(seed, k):
    """Forward-reverse auction + certificate + column generation, forced, against POT."""
    rng = np.random.default_rng(100 + seed)
    n, m = rng.integers(50, 400, 2)
    for a, b in ((random_diagram(rng, n), random_diagram(rng, m)),
                 (_clustered(rng, n), _clustered(rng, m)),
                 (random_diagram(rng, n), _clustered(rng, m))):
        ref = pot_w2(a, b)
        val, info = _auction_only(a, b, k=k)
        assert val is not None, info.notes
        assert abs(val - ref) <= 1e-9 * ref, (val, ref, info.notes)
        assert info.lower_bound <= val and info.gap_bound <= 1e-10 * val**2


def test_auction_path_non_local_widens_and_is_exact():
    c = T.diagrams(*_net(1500, 7)[:3])[1]
    d = T.diagrams(*_net(1500, 8)[:3])[1]
    ref = pot_w2(c, d)
    val, info = _auction_only(c, d, k=8, nonlocal_share=0.05)
    assert val is not None and abs(val - ref) <= 1e-9 * ref, info.notes
    assert any("not local at eps" in s for s in info.notes)  # seen part-way through round 1
    val2, info2 = _auction_only(c, d, k=8, widen=1)  # column generation alone: same value
    assert val2 is not None and abs(val2 - ref) <= 1e-9 * ref
    assert info2.n_augmentations > info.n_augmentations  # widening saves bids


def test_auction_ties_hand_over_to_ssp():
    """Many exactly tied points start price wars; the bid budget hands over to exact SSP and
    the value stays exact."""
    a = np.vstack([np.tile([0.5, 0.25], (300, 1)), np.tile([0.7, 0.1], (200, 1))])
    b = np.vstack([np.tile([0.75, 0.25], (350, 1)), np.tile([0.6, 0.2], (100, 1))])
    ref = pot_w2(a, b)
    val, info = T.wasserstein(a, b, method="sparse", return_info=True)
    assert info.method == "sparse"
    assert any("bid budget exceeded" in s for s in info.notes)
    assert abs(val - ref) <= 1e-9 * ref, info.notes


def test_auction_kernel_keeps_complementary_slackness():
    """After a cold auction every A point pays within 2 eps of its cheapest option, and
    every B point left to the diagonal is at price 0 (potential dB)."""
    from packings.topology.w2._auction import auction

    rng = np.random.default_rng(4)
    a, b = random_diagram(rng, 300), random_diagram(rng, 260)
    n, m = len(a), len(b)
    dA, dB = _diag_cost(a), _diag_cost(b)
    rows, cols = _candidates(a, b, 12)
    graph = _AuctionGraph(a, b, rows, cols)
    q, asg, own, pay = state = (dB.copy(), np.full(n, -1, np.int64), np.full(m, -1, np.int64),
                                np.zeros(n))
    bids, eps, phases, _ = auction(n, m, *graph.arrays, a, b, dA, dB, state, 0.25 * dA.max(), 8.0,
                                   1e-12, False, np.zeros(0, np.int64), 10**8)
    assert bids > 0 and phases > 1
    indptr, indices, cost, rows = _csr(n, m, rows, cols, a, b)
    best = dA.copy()
    np.minimum.at(best, rows, cost - q[indices])
    assert np.all(pay - best <= 2 * eps + 1e-12)
    assert np.all(q <= dB)
    free = own < 0
    assert np.allclose(q[free], dB[free], rtol=0, atol=1e-12)
    matched = asg < m
    assert np.all(own[asg[matched]] == np.flatnonzero(matched))  # one person per B point


def test_nearest_neighbours_match_brute_force():
    """k nearest B points of every A point from the k-d tree, nearest first, ties by index."""

    rng = np.random.default_rng(11)
    a = rng.random((200, 2))
    b = np.round(rng.random((300, 2)), 1)  # many tied distances
    near = _nearest(a, b, _btree(b), 7)
    d2 = ((a[:, None, :] - b[None, :, :]) ** 2).sum(-1)
    for i in range(len(a)):
        want = np.lexsort((np.arange(len(b)), d2[i]))[:7]
        assert near[i].tolist() == want.tolist()
    order = np.random.default_rng(12).permutation(len(a))
    assert np.array_equal(_nearest(a, b, _btree(b), 7, order), near)  # any query order


def test_scaled_line_of_never_dying_points_is_exact():
    """Most points on the line death = 0, every birth x 1.15 in the second frame (the
    change of scale of an event): optimal partners are many ranks away, W2 is still POT's,
    and the line arcs join the points of equal quantile."""

    rng = np.random.default_rng(12)
    a = random_diagram(rng, 900)
    a[rng.random(len(a)) < 0.6, 1] = 0.0
    b = a * np.array([1.15, 1.0]) * np.exp(0.01 * rng.standard_normal(a.shape))
    b[a[:, 1] == 0.0, 1] = 0.0
    val, info = T.wasserstein(a, b, return_info=True)
    ref = pot_w2(a, b)
    assert info.method == "sparse" and abs(val - ref) <= 1e-9 * ref, info.notes
    rows, cols = _line_arcs(a, b, 2)
    la, lb = np.flatnonzero(a[:, 1] == 0), np.flatnonzero(b[:, 1] == 0)
    ra = la[np.argsort(a[la, 0], kind="stable")]
    rb = lb[np.argsort(b[lb, 0], kind="stable")]
    arcs = set(zip(rows.tolist(), cols.tolist(), strict=True))
    assert all((i, j) in arcs for i, j in zip(ra, rb, strict=True))  # same size: same rank
    assert rows.size <= 2 * 5 * la.size


def _threads(n):
    import numba

    if numba.config.NUMBA_NUM_THREADS < n:
        pytest.skip(f"needs {n} Numba threads")
    numba.set_num_threads(n)


@pytest.fixture
def restore_threads():
    import numba

    before = numba.get_num_threads()
    yield
    numba.set_num_threads(before)


def test_certificate_same_for_any_thread_count(restore_threads):
    rng = np.random.default_rng(3)
    a, b = random_diagram(rng, 3000), random_diagram(rng, 2900)
    piS = np.zeros(a.shape[0] + 1)
    piT = np.concatenate([0.5 * (b[:, 0] - b[:, 1]) ** 2 - 0.1 * rng.random(b.shape[0]), [0.0]])

    tree, out = _btree(b), []
    for n_threads in (1, 2):
        _threads(n_threads)
        out.append(_certify(a, b, piS, piT, tree, per_row=16))
    for x, y in zip(*out, strict=True):
        assert np.array_equal(x, y)
    assert out[0][1].size > 0  # the test sees violations


def test_solver_race_gives_the_sequential_result(monkeypatch, restore_threads):
    """With two threads the auction starts beside SSP (here from any size): the same value
    and the same record as one thread, for a local pair (SSP's result), a non-local one
    (the auction's: SSP is stopped, its part left out) and a local one whose SSP budget
    runs out (SSP's attempt, then the auction)."""
    from packings.topology.synthetic import perturb_network
    from packings.topology.w2 import TUNING

    i, j, fn, _ = _net(4000, 21)
    base = T.diagrams(i, j, fn)[1]
    near = T.diagrams(*perturb_network(i, j, fn, rel=0.001, n_change=2, seed=22)[:3])[1]
    far = (T.diagrams(*_net(2778, 2010)[:3])[1], T.diagrams(*_net(2778, 2030)[:3])[1])
    paths = []
    local = TUNING.ssp_budget
    for (a, b), budget in (((base, near), local), (far, local), ((base, near), 0)):
        tuning = Tuning(race_nodes=0, ssp_budget=budget)
        runs = []
        for n_threads in (1, 2):
            _threads(n_threads)
            runs.append(T.wasserstein(a, b, method="sparse", return_info=True, tuning=tuning))
        (v1, i1), (v2, i2) = runs
        assert v1 == v2 and i1.notes == i2.notes and i1.rounds == i2.rounds
        assert i1.n_augmentations == i2.n_augmentations and i1.checks == i2.checks
        assert i1.lower_bound <= v1
        ref, _ = solve_sparse(*_order_pair(a, b), init="column")  # exact SSP, no budget
        assert abs(v1 - ref) <= 1e-11 * ref
        paths.append((any("work budget" in s for s in i1.notes),
                      any("not local" in s for s in i1.notes), i1.checks > 0 or i1.rounds > 1))
    assert paths[0][:2] == (False, False)  # SSP alone
    assert paths[1] == (False, True, True)  # the auction alone, on the widened graph
    assert paths[2][:2] == (True, False)  # SSP gave up, the auction went on


def test_solver_race_reraises_auction_errors(monkeypatch, restore_threads):
    from packings.topology.w2 import strategy

    def broken(*args, **kw):
        raise RuntimeError("auction failed")

    monkeypatch.setattr(strategy.AuctionRun, "to_check", broken)
    _threads(2)
    a = T.diagrams(*_net(2500, 23)[:3])[1]
    b = T.diagrams(*_net(2500, 24)[:3])[1]
    with pytest.raises(RuntimeError, match="auction failed"):
        T.wasserstein(a, b, method="sparse", tuning=Tuning(race_nodes=0))


def test_auction_kernel_stops_on_request():
    from packings.topology.w2._auction import auction

    rng = np.random.default_rng(5)
    a, b = random_diagram(rng, 200), random_diagram(rng, 180)
    n, m = len(a), len(b)
    dA, dB = _diag_cost(a), _diag_cost(b)
    graph = _AuctionGraph(a, b, *_candidates(a, b, 8))
    state = (dB.copy(), np.full(n, -1, np.int64), np.full(m, -1, np.int64), np.zeros(n))
    bids, _, phases, _ = auction(n, m, *graph.arrays, a, b, dA, dB, state, 0.25 * dA.max(), 8.0,
                                 1e-12, False, np.zeros(0, np.int64), 10**7,
                                 np.ones(1, np.int8))
    assert bids == -2 and phases == 0


def test_auction_kernel_pause_and_resume_is_bit_identical():
    """A cold auction paused part-way (the locality check) and resumed ends in exactly the
    state of an uninterrupted one."""
    from packings.topology.w2._auction import auction

    rng = np.random.default_rng(8)
    a, b = random_diagram(rng, 400), random_diagram(rng, 380)
    n, m = len(a), len(b)
    dA, dB = _diag_cost(a), _diag_cost(b)
    graph = _AuctionGraph(a, b, *_candidates(a, b, 8)).arrays
    none = np.zeros(0, np.int64)
    states = []
    for pause in (0.0, 1e-6 * dA.max()):
        state = (dB.copy(), np.full(n, -1, np.int64), np.full(m, -1, np.int64), np.zeros(n))
        bids, eps, _, paused = auction(n, m, *graph, a, b, dA, dB, state, 0.25 * dA.max(), 8.0,
                                       1e-12, False, none, 10**8, None, pause)
        assert paused == (pause > 0)
        if paused:
            more, eps, _, paused = auction(n, m, *graph, a, b, dA, dB, state, eps, 8.0, 1e-12, False,
                                           none, 10**8, None, 0.0, True)
            bids += more
            assert not paused
        states.append((bids, eps) + state)
    for x, y in zip(*states, strict=True):
        assert np.array_equal(x, y)


def test_auction_kernel_warm_pause_and_resume_is_bit_identical():
    """A warm auction paused every 64 x lower eps and resumed with no new arcs ends in
    exactly the state of an uninterrupted warm one."""
    from packings.topology.w2._auction import auction

    rng = np.random.default_rng(9)
    a, b = random_diagram(rng, 400), random_diagram(rng, 380)
    n, m = len(a), len(b)
    dA, dB = _diag_cost(a), _diag_cost(b)
    graph = _AuctionGraph(a, b, *_candidates(a, b, 8)).arrays
    none = np.zeros(0, np.int64)
    cold = (dB.copy(), np.full(n, -1, np.int64), np.full(m, -1, np.int64), np.zeros(n))
    auction(n, m, *graph, a, b, dA, dB, cold, 0.25 * dA.max(), 8.0, 1e-6, False, none, 10**8)
    redo = np.arange(0, n, 7)
    states = []
    for pause in (False, True):
        state = tuple(x.copy() for x in cold)
        eps, rows, bids, stops = 1e-2 * dA.max(), redo, 0, 0
        while True:
            more, eps, _, paused = auction(n, m, *graph, a, b, dA, dB, state, eps, 8.0, 1e-12, True,
                                           rows, 10**8, None, eps / 64 if pause else 0.0,
                                           True)
            bids, rows = bids + more, none
            stops += paused
            if not paused:
                break
        assert (stops > 2) == pause
        states.append((bids, eps) + state)
    for x, y in zip(*states, strict=True):
        assert np.array_equal(x, y)


def test_csr_sorts_and_deduplicates_short_and_long_rows():
    """CSR rows are the sorted distinct columns of the row's arcs, whichever sort a row takes
    (in place for short rows, np.sort above SORT_IN_PLACE arcs), with the arcs' costs."""
    from packings.topology.w2._graph import SORT_IN_PLACE

    rng = np.random.default_rng(21)
    n, m = 5, 400
    a, b = random_diagram(rng, n), random_diagram(rng, m)
    sizes = [0, 1, SORT_IN_PLACE, SORT_IN_PLACE + 1, 3 * SORT_IN_PLACE]  # with duplicates
    rows = np.repeat(np.arange(n), sizes).astype(np.int64)
    cols = rng.integers(0, m // 2, rows.size).astype(np.int64)
    order = rng.permutation(rows.size)
    indptr, indices, cost, arc_row = _csr(n, m, rows[order], cols[order], a, b)
    for i in range(n):
        want = np.unique(cols[rows == i])
        got = indices[indptr[i]:indptr[i + 1]]
        assert np.array_equal(got, want)
        assert np.array_equal(arc_row[indptr[i]:indptr[i + 1]], np.full(want.size, i))
        assert np.array_equal(cost[indptr[i]:indptr[i + 1]],
                              ((a[i] - b[want]) ** 2).sum(axis=1))
    assert np.unique(cols[rows == 3]).size < SORT_IN_PLACE + 1  # duplicates were dropped


def test_auction_costs_from_points_equal_the_stored_costs():
    """The auction's graph holds no costs: the kernels' cost of an arc is bit for bit the
    cost SSP stores for it, so both solvers and the certificate see one problem."""
    from packings.topology.w2._auction import cheapest
    from packings.topology.w2._graph import arc_cost

    rng = np.random.default_rng(13)
    a, b = random_diagram(rng, 120), random_diagram(rng, 110)
    rows, cols = _candidates(a, b, 6)
    _, indices, cost, arc_row = _csr(len(a), len(b), rows, cols, a, b)
    got = np.array([arc_cost(a, b, int(i), int(j)) for i, j in zip(arc_row, indices,
                                                                     strict=True)])
    assert np.array_equal(got, cost)
    q = rng.uniform(0, 1, len(b))
    dA = np.full(len(a), np.inf)
    best = np.full(len(a), np.inf)
    np.minimum.at(best, arc_row, cost - q[indices])
    graph = _AuctionGraph(a, b, rows, cols)
    assert np.array_equal(cheapest(len(a), *graph.arrays[:3], a, b, q, dA), best)


def test_padded_graph_adds_arcs_in_place_and_rebuilds_when_full():
    """Arcs written into the free slots, the column view rebuilt when only a column is
    full, the graph rebuilt when a row is: the same arc set (no duplicates) either way,
    rows and columns agreeing."""
    from packings.topology.w2 import TUNING
    from packings.topology.w2.candidates import near_lists

    rng = np.random.default_rng(12)
    a, b = random_diagram(rng, 60), random_diagram(rng, 50)
    n, m = len(a), len(b)

    def arcs(g):
        rs, re, idx, cs, ce, crow = g.arrays
        by_row = [(i, int(idx[e])) for i in range(n) for e in range(rs[i], re[i])]
        by_col = {(int(crow[e]), j) for j in range(m) for e in range(cs[j], ce[j])}
        assert set(by_row) == by_col
        assert len(by_row) == len(by_col)  # no duplicates
        return by_col

    rows, cols = _candidates(a, b, 3)
    g = _AuctionGraph(a, b, rows, cols)
    want = set(zip(rows.tolist(), cols.tolist(), strict=True))
    assert arcs(g) == want
    size = g.arrays[2].size
    bi, bj = np.array([0, 0, 5, 5]), np.array([7, 8, 7, int(cols[rows == 5][0])])
    g.add(bi, bj)
    want |= set(zip(bi.tolist(), bj.tolist(), strict=True))
    assert arcs(g) == want and g.arrays[2].size == size  # in place
    bi = np.arange(20, 20 + TUNING.graph_pad + 5)
    bj = np.full(bi.size, m - 1)
    crow_size = g.arrays[5].size
    g.add(bi, bj)  # more than the free slots of column m - 1: its view rebuilt, rows in place
    want |= set(zip(bi.tolist(), bj.tolist(), strict=True))
    assert arcs(g) == want and g.arrays[2].size == size and g.arrays[5].size > crow_size
    bi = np.full(TUNING.graph_pad + 3, 9)
    bj = np.arange(TUNING.graph_pad + 3) % m
    g.add(bi, bj)  # more than the free slots of row 9: rebuilt
    want |= set(zip(bi.tolist(), bj.tolist(), strict=True))
    assert arcs(g) == want and g.arrays[2].size > size
    ib, ia = near_lists(a, b, 6, (_btree(a), _btree(b)))
    g.add(bi[:0], bj[:0], near=(ib, ia))
    want |= {(i, int(j)) for i in range(n) for j in ib[i]}
    want |= {(int(i), j) for j in range(m) for i in ia[j]}
    assert arcs(g) == want


def _dense_exact_w2(a, b):
    """W2 of the (n+1) x (m+1) transport problem by POT's network simplex called directly,
    with an iteration limit it does not reach (checked): independent of our solvers and of
    GUDHI's wrapper (whose limit of 2e6 iterations large pairs can exceed)."""
    import ot

    n, m = len(a), len(b)
    cost = np.zeros((n + 1, m + 1))
    cost[:n, :m] = ((a[:, None, :] - b[None, :, :]) ** 2).sum(-1)
    cost[:n, m] = 0.5 * (a[:, 0] - a[:, 1]) ** 2
    cost[n, :m] = 0.5 * (b[:, 0] - b[:, 1]) ** 2
    supply = np.r_[np.ones(n), float(m)]
    demand = np.r_[np.ones(m), float(n)]
    value, log = ot.emd2(supply, demand, cost, numItermax=10**9, log=True)
    assert log["warning"] is None, log["warning"]
    return float(np.sqrt(value))


@pytest.mark.slow
@pytest.mark.parametrize("kind", ["consecutive", "perturbed"])
def test_w2_of_20000_points_equals_a_dense_exact_solve(kind):
    """20 000 points in all (10 000 per diagram, as the benchmark's pairs): a local pair
    (every force 1 % off, 10 contacts changed: SSP) and a non-local one (every force
    x exp(0.1 N(0, 1)): the auction), against the dense network simplex."""
    from packings.topology.synthetic import perturb_network

    rng = np.random.default_rng(20000)
    if kind == "consecutive":
        i, j, fn, _ = _net(int(10000 / 0.72), 20001)
        a = T.diagrams(i, j, fn)[1]
        b = T.diagrams(*perturb_network(i, j, fn, rel=0.01, n_change=10, seed=20002)[:3])[1]
    else:
        i, j, fn, _ = _net(int(10000 / 0.256), 20003)
        a = T.diagrams(i, j, fn)[0]
        b = T.diagrams(i, j, fn * np.exp(0.1 * rng.standard_normal(fn.size)))[0]
    assert 9000 < len(a) < 11000 and 9000 < len(b) < 11000
    val, info = T.wasserstein(a, b, return_info=True)
    assert info.method == "sparse", info.notes
    ref = _dense_exact_w2(*_order_pair(a, b))
    assert abs(val - ref) <= 1e-9 * ref, (val, ref, info.notes)
    assert info.lower_bound <= val
