"""Tests of packings.topology (fast: well under a minute)."""

from __future__ import annotations

import math

import h5py
import numpy as np
import pandas as pd
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from w2_helpers import pot_w2, random_diagram

import packings.topology as T
from packings.topology.synthetic import perturb_network, random_contact_network
from packings.topology.w2 import Tuning
from packings.topology.w2.points import order_pair as _order_pair
from packings.topology.w2.strategy import solve_sparse

PATH_I = [0, 1, 2, 3, 4]
PATH_J = [1, 2, 3, 4, 5]
WA = [1.0, 0.3, 0.5, 0.1, 0.2]
WB = [1.0, 0.3, 0.6, 0.5, 0.4]


def union_find_beta0(i, j, w):
    """Independent beta0 (elder rule) for the filtration from above."""
    i = np.asarray(i)
    j = np.asarray(j)
    w = np.asarray(w, float)
    keep = i != j
    i, j, w = i[keep], j[keep], w[keep]
    parent, birth = {}, {}

    def find(x):
        while parent[x] != x:
            parent[x] = parent[parent[x]]
            x = parent[x]
        return x

    pairs = []
    for e in np.argsort(-w, kind="stable"):
        u, v, f = i[e], j[e], w[e]
        for x in (u, v):
            if x not in parent:
                parent[x] = x
                birth[x] = f  # born at its largest contact force
        ru, rv = find(u), find(v)
        if ru == rv:
            continue
        if birth[ru] < birth[rv]:
            ru, rv = rv, ru
        pairs.append((birth[rv], f))  # younger dies
        parent[rv] = ru
    for x in parent:
        if find(x) == x:
            pairs.append((birth[x], 0.0))
    p = np.array([q for q in pairs if q[0] > q[1]], float).reshape(-1, 2)
    return p[np.lexsort((-p[:, 1], -p[:, 0]))] if len(p) else p


# ----------------------------------------------------------------------------- diagrams
def test_toy_example_fig1():
    da = T.diagrams(PATH_I, PATH_J, WA)
    db = T.diagrams(PATH_I, PATH_J, WB)
    np.testing.assert_array_equal(da[0], [[1.0, 0.0], [0.5, 0.3], [0.2, 0.1]])
    np.testing.assert_array_equal(db[0], [[1.0, 0.0], [0.6, 0.3]])
    assert da[1].shape == (0, 2) and db[1].shape == (0, 2)
    ma, mb = T.measures(da[0]), T.measures(db[0])
    assert ma.n_generators == 3 and mb.n_generators == 2
    assert ma.total_persistence == pytest.approx(1.3, abs=1e-15)
    assert mb.total_persistence == pytest.approx(1.3, abs=1e-15)
    w2 = T.wasserstein(da[0], db[0])
    assert w2 == pytest.approx(math.sqrt(0.1**2 + (0.1 / math.sqrt(2)) ** 2), rel=1e-12)
    assert w2 == pytest.approx(0.12247, abs=5e-6)
    assert T.bottleneck(da[0], db[0]) == pytest.approx(0.1, abs=1e-12)
    assert T.wasserstein(da[0], db[0], method="sparse") == pytest.approx(w2, rel=1e-14)


def test_triangle_filled_square_not():
    tri = T.diagrams([0, 1, 2], [1, 2, 0], [1.0, 0.5, 0.3])
    assert tri[1].shape == (0, 2)
    np.testing.assert_array_equal(tri[0], [[1.0, 0.0]])
    sq = T.diagrams([0, 1, 2, 3], [1, 2, 3, 0], [1.0, 0.5, 0.3, 0.7])
    np.testing.assert_array_equal(sq[1], [[0.3, 0.0]])
    tri_g = T.diagrams([0, 1, 2], [1, 2, 0], [1.0, 0.5, 0.3], flag=False)
    np.testing.assert_array_equal(tri_g[1], [[0.3, 0.0]])
    # square with a diagonal: two triangles fill it; the loop dies at the diagonal force
    sqd = T.diagrams([0, 1, 2, 3, 0], [1, 2, 3, 0, 2], [1.0, 0.5, 0.3, 0.7, 0.1])
    np.testing.assert_array_equal(sqd[1], [[0.3, 0.1]])


def test_empty_and_single_contact_and_ids():
    e = T.diagrams([], [], [])
    assert e[0].shape == (0, 2) and e[1].shape == (0, 2) and e[0].dtype == np.float64
    s = T.diagrams([7], [100], [0.4])
    np.testing.assert_array_equal(s[0], [[0.4, 0.0]])
    # non-contiguous ids give the same result as contiguous ones
    d1 = T.diagrams([7, 100, 3], [100, 3, 7], [0.2, 0.9, 0.5], flag=False)
    d2 = T.diagrams([0, 1, 2], [1, 2, 0], [0.2, 0.9, 0.5], flag=False)
    for d in (0, 1):
        np.testing.assert_array_equal(d1[d], d2[d])


def test_all_forces_equal_ties():
    i, j, _, _ = random_contact_network(300, seed=3)
    w = np.ones(i.size)
    r1 = T.diagrams(i, j, w)
    perm = np.random.default_rng(0).permutation(i.size)
    r2 = T.diagrams(i[perm], j[perm], w[perm])
    # only essential classes survive (zero-length pairs dropped), all at (1, 0)
    n_comp = union_find_beta0(i, j, w).shape[0]
    np.testing.assert_array_equal(r1[0], np.tile([1.0, 0.0], (n_comp, 1)))
    for d in (0, 1):
        np.testing.assert_array_equal(r1[d], r2[d])
        assert np.all(r1[d][:, 0] > r1[d][:, 1])


def test_forces_spanning_many_decades():
    w = np.array([1.0, 1e-3, 1e-6, 1e-9, 1e-12])
    d = T.diagrams(PATH_I, PATH_J, w)
    np.testing.assert_array_equal(d[0], union_find_beta0(PATH_I, PATH_J, w))
    w2 = np.array([1e-12, 1.0, 1e-6, 1e-3, 1e-9])
    d2 = T.diagrams(PATH_I, PATH_J, w2)
    np.testing.assert_array_equal(d2[0], union_find_beta0(PATH_I, PATH_J, w2))
    np.testing.assert_array_equal(d2[0], [[1.0, 0.0], [1e-3, 1e-6]])
    d3 = T.diagrams([0, 1, 2], [1, 2, 3], [1e-9, 1e-12, 1.0])
    np.testing.assert_array_equal(d3[0], [[1.0, 0.0], [1e-9, 1e-12]])


@settings(max_examples=40, deadline=None)
@given(st.integers(2, 40), st.integers(1, 120), st.integers(0, 2**32 - 1), st.booleans())
def test_beta0_matches_union_find(n, e, seed, quantised):
    rng = np.random.default_rng(seed)
    i = rng.integers(0, n, e) * 3 + 5
    j = rng.integers(0, n, e) * 3 + 5
    w = rng.integers(1, 5, e) / 4.0 if quantised else rng.exponential(1.0, e)
    np.testing.assert_array_equal(T.diagrams(i, j, w)[0], union_find_beta0(i, j, w))
    np.testing.assert_array_equal(T.diagrams(i, j, w, flag=False)[0], union_find_beta0(i, j, w))


def test_graph_only_beta1_counts_cycles():
    i, j, w, _ = random_contact_network(400, seed=4)
    d = T.diagrams(i, j, w, flag=False)
    n_nodes = np.unique(np.concatenate([i, j])).size
    n_comp = d[0][d[0][:, 1] == 0].shape[0]
    # cycle rank = E - V + C, all essential, none of zero length (distinct forces)
    assert d[1].shape[0] == i.size - n_nodes + n_comp
    assert np.all(d[1][:, 1] == 0.0)
    assert T.diagrams(i, j, w)[1].shape[0] < d[1].shape[0]


# ------------------------------------------------------------------------- distances
def test_distance_trivial_cases():
    e = np.zeros((0, 2))
    b = np.array([[1.0, 0.0], [0.5, 0.3], [0.2, 0.2]])
    assert T.wasserstein(e, e) == 0.0 and T.bottleneck(e, e) == 0.0
    ref = math.sqrt(np.sum(((b[:, 0] - b[:, 1]) / math.sqrt(2)) ** 2))
    assert T.wasserstein(e, b) == pytest.approx(ref, rel=1e-15)
    assert T.wasserstein(b, e) == T.wasserstein(e, b)
    assert T.bottleneck(e, b) == pytest.approx(0.5, rel=1e-15)
    assert T.wasserstein(b, b) == 0.0 and T.bottleneck(b, b) == 0.0
    assert T.wasserstein(b, b[::-1]) == 0.0


def test_distances_metric_properties_and_pot():
    rng = np.random.default_rng(11)
    for _ in range(15):
        ds = [random_diagram(rng, rng.integers(0, 60)) for _ in range(3)]
        a, b, c = ds
        assert T.wasserstein(a, b) == T.wasserstein(b, a)
        assert T.bottleneck(a, b) == T.bottleneck(b, a)
        assert T.wasserstein(a, c) <= T.wasserstein(a, b) + T.wasserstein(b, c) + 1e-12
        assert T.bottleneck(a, c) <= T.bottleneck(a, b) + T.bottleneck(b, c) + 1e-12
        ref = pot_w2(a, b)
        assert T.wasserstein(a, b) == pytest.approx(ref, rel=1e-12, abs=1e-15)
        if len(a) and len(b):
            assert T.wasserstein(a, b, method="sparse") == pytest.approx(ref, rel=1e-12)


@settings(max_examples=30, deadline=None)
@given(st.integers(0, 25), st.integers(0, 25), st.integers(0, 2**32 - 1))
def test_sparse_w2_equals_pot_small(n, m, seed):
    rng = np.random.default_rng(seed)
    a, b = random_diagram(rng, n), random_diagram(rng, m)
    ref = pot_w2(a, b)
    got = T.wasserstein(a, b, method="sparse", k=2)
    assert got == pytest.approx(ref, rel=1e-9, abs=1e-14)


def _frame_pair(n_particles, seed, dim):
    i, j, fn, _ = random_contact_network(n_particles, seed=seed)
    i2, j2, w2 = perturb_network(i, j, fn, rel=0.01, n_change=10, seed=seed + 1)
    return T.diagrams(i, j, fn)[dim], T.diagrams(i2, j2, w2)[dim]


@pytest.mark.parametrize("dim", [0, 1])
def test_fast_w2_consecutive_frames_exact(dim):
    a, b = _frame_pair(2000, 21, dim)
    ref = pot_w2(a, b)
    val, info = T.wasserstein(a, b, method="sparse", return_info=True)
    assert info.method == "sparse"  # certified, no fallback
    assert abs(val - ref) <= 1e-9 * ref
    assert info.lower_bound <= val and info.gap_bound <= 1e-11 * val**2


def test_fast_w2_independent_exact():
    a = T.diagrams(*random_contact_network(1200, seed=31)[:3])[1]
    b = T.diagrams(*random_contact_network(1200, seed=32)[:3])[1]
    ref = pot_w2(a, b)
    assert abs(T.wasserstein(a, b, method="sparse") - ref) <= 1e-9 * ref


def test_fast_w2_approximate_mode_bound():
    a, b = _frame_pair(1500, 41, 1)
    exact = pot_w2(a, b)
    val, info = solve_sparse(*_order_pair(a, b), Tuning(k=16, rtol=0.5, max_rounds=1))
    assert val is not None  # accepted with the proven bound
    assert info.lower_bound <= exact * (1 + 1e-12)
    assert val >= exact * (1 - 1e-12)
    assert (val - exact) <= 0.5 * 0.5 * exact * (1 + 1e-9)
    assert val**2 - info.lower_bound**2 <= 0.5 * val**2 * (1 + 1e-12)


def test_many_identical_points():
    rng = np.random.default_rng(5)
    a = np.vstack([np.tile([0.5, 0.25], (300, 1)), random_diagram(rng, 50)])
    b = np.vstack([np.tile([0.5, 0.25], (280, 1)), np.tile([0.52, 0.25], (30, 1)), a[300:]])
    ref = pot_w2(a, b)
    assert T.wasserstein(a, b) == pytest.approx(ref, rel=1e-9)
    assert T.wasserstein(a, b, method="sparse") == pytest.approx(ref, rel=1e-9)
    assert T.bottleneck(a, b) == pytest.approx(0.125, rel=1e-12)  # 20 points to diagonal
    assert T.wasserstein(a, a.copy()) == 0.0


# ---------------------------------------------------------------- networks / analysis
def _contacts(n=300, seed=0):
    i, j, fn, ft = random_contact_network(n, seed=seed)
    return pd.DataFrame({"i": i, "j": j, "fn": 3.0 * fn, "ft": -0.5 * ft})


def test_force_networks_normalisation_and_mu0():
    c = _contacts()
    nets = T.force_networks(c, mu=0.2)
    assert nets["normal"].w.mean() == pytest.approx(1.0, rel=1e-14)
    np.testing.assert_allclose(nets["tangential"].w, np.abs(c.ft) / (0.2 * c.fn.mean()))
    n0 = T.force_networks(c, mu=0.0)
    assert not n0["tangential"].exists and "mu == 0" in n0["tangential"].skipped
    assert n0["tangential"].w.size == 0
    ft = T.FrameTopology(c, mu=0.0, n_particles=300).compute()
    assert set(ft.diagrams) == {"normal"} and "tangential" in ft.skipped
    tab = T.measures_table({0: ft}, mu=0.0)
    assert set(tab.network) == {"normal"} and not tab.isna().any().any()
    empty = T.force_networks(c.iloc[:0], mu=0.1)
    assert not empty["normal"].exists and not empty["tangential"].exists


def test_measures_carry_tp_of_the_forces_themselves():
    """Scaling every force by 3 leaves the normalised TP alone and triples TP of the forces;
    the force scale is <f_n> (normal) and mu <f_n> (tangential), over loaded contacts."""
    c = _contacts()
    c.loc[c.index[:5], "fn"] = -0.1  # unloaded contacts are not edges and not in <f_n>
    big = c.copy()
    big[["fn", "ft"]] *= 3.0
    tabs = [T.measures_table({0: T.FrameTopology(x, mu=0.2, n_particles=300).compute()})
            for x in (c, big)]
    mean_fn = c.fn[c.fn > 0].mean()
    a, b = tabs
    assert np.allclose(a.loc[a.network == "normal", "force_scale"], mean_fn, rtol=1e-14)
    assert np.allclose(a.loc[a.network == "tangential", "force_scale"], 0.2 * mean_fn,
                       rtol=1e-14)
    np.testing.assert_allclose(a.total_persistence_force, a.total_persistence * a.force_scale)
    np.testing.assert_allclose(b.total_persistence, a.total_persistence, rtol=1e-12)
    np.testing.assert_allclose(b.total_persistence_force, 3.0 * a.total_persistence_force,
                               rtol=1e-12)


def test_frame_topology_and_tables(tmp_path):
    frames = {}
    for f in range(3):
        c = _contacts(seed=0)
        c["fn"] *= 1 + 0.01 * np.random.default_rng(f).standard_normal(len(c))
        frames[f] = T.FrameTopology(c, mu=0.3, n_particles=320).compute()
    d = frames[0].diagrams["normal"][0]
    with pytest.raises(ValueError):
        d[0, 0] = 5.0
    m = frames[0].measures["normal"][1]
    dg = frames[0].diagrams["normal"][1]
    assert m.n_generators == len(dg)
    assert m.total_persistence_per_particle == pytest.approx(np.sum(dg[:, 0] - dg[:, 1]) / 320)
    mt = T.measures_table(frames, mu=0.3, p={0: 1.0, 1: 2.0, 2: 3.0})
    assert len(mt) == 3 * 2 * 2 and list(mt.columns[:3]) == ["frame", "network", "dim"]
    assert mt.loc[mt.frame == 2, "p"].eq(3.0).all()
    clock = {}
    dt = T.distances_table(frames, mu=0.3, timings=clock)
    assert len(dt) == 2 * 2 * 2 and "timings" not in dt.columns
    assert set(clock) == {"w2", "bottleneck"} and min(clock.values()) > 0
    assert (dt.w2 > 0).all() and (dt.bottleneck <= dt.w2 + 1e-15).all()
    row = dt[(dt.frame_a == 0) & (dt.network == "normal") & (dt.dim == 1)].iloc[0]
    assert row.w2 == pytest.approx(
        pot_w2(frames[0].diagrams["normal"][1], frames[1].diagrams["normal"][1]), rel=1e-9
    )
    # the workflow's `topology.distance`: POT throughout gives the same table
    dense = T.distances_table(frames, distance="pot", mu=0.3)
    assert dense[["frame_a", "frame_b", "network", "dim"]].equals(
        dt[["frame_a", "frame_b", "network", "dim"]])
    np.testing.assert_allclose(dense.w2, dt.w2, rtol=1e-9)
    assert dense.bottleneck.equals(dt.bottleneck)
    with pytest.raises(ValueError, match="topology.distance = 'fast'"):
        T.distances_table(frames, distance="fast")


def test_hdf5_round_trip_bitwise(tmp_path):
    c = _contacts(seed=2)
    topo = T.FrameTopology(c, mu=0.0, n_particles=300).compute()
    with h5py.File(tmp_path / "t.h5", "w") as h:
        T.write_diagrams(h.create_group("frame_0"), topo, p=1e-3)
    with h5py.File(tmp_path / "t.h5", "r") as h:
        dg, skipped = T.read_diagrams(h["frame_0"])
        assert h["frame_0"].attrs["p"] == 1e-3
    assert "tangential" in skipped
    for d in (0, 1):
        x, y = topo.diagrams["normal"][d], dg["normal"][d]
        assert x.dtype == y.dtype and x.shape == y.shape
        assert x.tobytes() == y.tobytes()


def test_tensile_contacts_are_not_edges():
    import pandas as pd

    from packings.topology import force_networks

    con = pd.DataFrame({"i": [0, 1, 2], "j": [1, 2, 3], "fn": [1.0, -1e-4, 2.0],
                        "ft": [0.1, 0.0, 0.2]})
    nets = force_networks(con, mu=0.5)
    assert nets["normal"].i.tolist() == [0, 2]
    assert np.allclose(nets["normal"].w, [2 / 3, 4 / 3])
    assert np.allclose(nets["tangential"].w, [0.1 / (0.5 * 1.5), 0.2 / (0.5 * 1.5)])
