"""Engine mechanics: contact detection, determinism, restarts, effect specialisation."""

import numpy as np
import pytest
from dem_helpers import copy_state, packing, run, scene

from packings.dem import neighbors as nbr
from packings.dem.engine import MemorySink, NumericalError, Simulation, State, run_protocol
from packings.dem.prepare import random_placement


@pytest.fixture(scope="module")
def dense():
    return packing(n=300, phi=0.66, seed=21)


def _list_contacts(sim):
    fr = sim.frame(0, "test")
    return {tuple(p) for p in fr["pairs"].tolist()}


@pytest.mark.parametrize("n, box, skin, ncell", [(60, 6.0, 0.3, 3), (400, 8.0, 0.2, 4),
                                                 (1500, 12.0, 0.4, 6)])
def test_cell_list_equals_the_brute_force_list(n, box, skin, ncell):
    """The whole half list (skin pairs included, rows sorted), not only the contacts: the
    cell pass shifts periodic images by cell instead of rounding each separation, and must
    still decide every pair exactly as the minimal-image distance does."""
    rng = np.random.default_rng(n)
    x = rng.uniform(0.0, box, (n, 3))
    rad = 0.5 * rng.uniform(0.5, 1.5, n)
    assert int(box / (2.0 * rad.max() + skin)) == ncell  # the cell path, with this grid
    nstart, nj = nbr.build_list(x, rad, box, skin)
    d = x[:, None, :] - x[None, :, :]
    d -= box * np.floor(d / box + 0.5)
    r2 = d[..., 0] * d[..., 0] + d[..., 1] * d[..., 1] + d[..., 2] * d[..., 2]
    cut = (rad[:, None] + rad[None, :]) + skin
    near = np.triu(r2 < cut * cut, k=1)
    assert np.array_equal(nstart, np.concatenate(([0], np.cumsum(near.sum(axis=1)))))
    assert np.array_equal(nj, np.nonzero(near)[1])


@pytest.mark.parametrize("n, box", [(40, 3.2), (12, 3.1), (300, None), (2, 3.05)])
def test_cell_list_finds_exactly_the_brute_force_contacts(n, box):
    rng = np.random.default_rng(n)
    if box is None:
        st = packing(n=n, phi=0.64, seed=1)
    else:
        d = rng.uniform(0.5, 1.5, n)
        st = State(x=rng.uniform(0, box, (n, 3)), v=np.zeros((n, 3)), d=d, box=box, box0=box)
    sim = Simulation(scene(), st)
    assert _list_contacts(sim) == nbr.brute_force_contacts(st.x, 0.5 * st.d, st.box)
    # also after motion across the periodic boundary and list rebuilds
    st.v[:] = rng.normal(scale=0.5, size=st.v.shape)
    for _ in range(40):
        sim.step(0.0)
    assert _list_contacts(sim) == nbr.brute_force_contacts(st.x, 0.5 * st.d, st.box)


def test_box_too_small_is_refused():
    st = State(x=np.zeros((2, 3)) + [[0.1, 0, 0], [1.0, 0, 0]], v=np.zeros((2, 3)),
               d=np.array([1.5, 1.5]), box=2.9, box0=2.9)
    with pytest.raises(NumericalError, match="twice the largest diameter"):
        Simulation(scene(), st)


def _compress(st, threads, mu=0.3, steps=3000, batch=1, fused=True):
    """`steps` steps at a compressing rate, `batch` steps per compiled call. With `fused` (the
    default only for large N) a call of batch > 1 steps does the next step's kick and drift
    inside the force sweep."""
    sc = scene(contact={"mu": mu}, background={"gamma_b": 0.0025, "gamma_br": 0.0005})
    sim = Simulation(sc, st, threads=threads)
    sim.fused = fused
    done = 0
    while done < steps:
        done += sim.advance(min(batch, steps - done), 1e-4)[0]
    return sim


def _same_bits(a, b):
    for name in ("x", "v"):
        assert np.array_equal(getattr(a.state, name), getattr(b.state, name))
    assert np.array_equal(a.w, b.w)
    assert np.array_equal(a.force, b.force)
    assert np.array_equal(a.fpair, b.fpair)
    assert np.array_equal(a.export_state().springs, b.export_state().springs)


@pytest.mark.parametrize("batch, fused", [(1, False), (500, False), (500, True)])
def test_one_and_two_threads_give_identical_bits(dense, batch, fused):
    import numba

    a = _compress(copy_state(dense), threads=1, batch=batch, fused=fused)
    b = _compress(copy_state(dense), threads=2, batch=batch, fused=fused)
    # two chunks: particles with a reverse partner in the other chunk take the late path
    assert b.late.shape[0] > 0 or numba.config.NUMBA_NUM_THREADS < 2
    numba.set_num_threads(numba.config.NUMBA_NUM_THREADS)
    assert a.rebuilds > 0
    _same_bits(a, b)


def test_particle_blocks_split_the_finishing_cost_evenly():
    from packings.dem.engine import LATE_FINISH_WEIGHT, particle_blocks

    rng = np.random.default_rng(3)
    ready = rng.random(5000) < 0.7
    ready[2500:] &= rng.random(2500) < 0.5  # late particles crowd the second half
    cost = np.where(ready, 1.0, LATE_FINISH_WEIGHT)
    for nblocks in (1, 2, 3, 7):
        b = particle_blocks(ready, nblocks)
        assert b[0] == 0 and b[-1] == ready.shape[0] and np.all(np.diff(b) > 0)
        assert b.shape[0] == nblocks + 1
        per_block = np.array([cost[lo:hi].sum() for lo, hi in zip(b[:-1], b[1:], strict=True)])
        assert np.all(np.abs(per_block - cost.sum() / nblocks) <= 2 * LATE_FINISH_WEIGHT)
    # the late-heavy second half gets fewer particles
    assert particle_blocks(ready, 2)[1] > 2500
    assert np.array_equal(particle_blocks(ready[:0], 2), [0, 0])


def test_any_particle_split_gives_the_same_bits(dense, monkeypatch):
    """The per-particle passes run over cost-balanced particle blocks (one per thread); the
    split is a matter of speed only."""
    import numba

    from packings.dem import simulation

    a = _compress(copy_state(dense), threads=2, steps=1500, batch=500, fused=False)
    monkeypatch.setattr(simulation, "particle_blocks",
                        lambda ready, nblocks: np.array([0, 37, ready.shape[0]]))
    b = _compress(copy_state(dense), threads=2, steps=1500, batch=500, fused=False)
    numba.set_num_threads(numba.config.NUMBA_NUM_THREADS)
    assert list(b.pblocks) == [0, 37, dense.n] and list(a.pblocks) != list(b.pblocks)
    assert a.rebuilds == b.rebuilds > 0
    _same_bits(a, b)


def test_the_sweep_is_chosen_by_size_and_threads():
    import numba

    from packings.dem.engine import SWEEP_MIN_PARTICLES, SWEEP_MIN_PARTICLES_ONE_THREAD, use_sweep

    assert not use_sweep(1000, 1) and use_sweep(SWEEP_MIN_PARTICLES_ONE_THREAD, 1)
    assert not use_sweep(SWEEP_MIN_PARTICLES - 1, 2) and use_sweep(SWEEP_MIN_PARTICLES, 2)
    sim = Simulation(scene(), packing(n=300, phi=0.6, seed=5))
    assert sim.fused == use_sweep(300, numba.get_num_threads())
    sim.fused = True  # a forced choice holds
    assert sim.fused and sim.sweep is True


@pytest.mark.parametrize("mu", [0.0, 0.3])
def test_fused_sweep_equals_separate_passes(dense, mu):
    """The fused sweep (forces, finish and the next kick/drift in one pass over the rows)
    gives the bits of separate passes, also across list rebuilds."""
    import numba

    # one step per call: kick/drift, pairs, finish as three passes
    stepwise = _compress(copy_state(dense), threads=2, mu=mu, steps=1500, batch=1, fused=False)
    # many steps per call: the finish pass also does the next step's kick/drift
    batched = _compress(copy_state(dense), threads=2, mu=mu, steps=1500, batch=1500, fused=False)
    fused = _compress(copy_state(dense), threads=2, mu=mu, steps=1500, batch=1500, fused=True)
    numba.set_num_threads(numba.config.NUMBA_NUM_THREADS)
    assert fused.rebuilds == batched.rebuilds == stepwise.rebuilds > 0
    assert fused.state.step == stepwise.state.step == dense.step + 1500
    _same_bits(stepwise, batched)
    _same_bits(stepwise, fused)


def _same_state_and_contacts(a, b):
    """Bit equality of the state and of every contact, whatever the list layout."""
    for name in ("x", "v"):
        assert np.array_equal(getattr(a.state, name), getattr(b.state, name))
    for name in ("w", "force", "torque", "virp"):
        assert np.array_equal(getattr(a, name), getattr(b, name))
    fa, fb = a.frame(0, "test"), b.frame(0, "test")
    for key in ("pairs", "fn", "ft", "spring", "sliding"):
        assert np.array_equal(fa[key], fb[key]), key


def _fresh_rows(sim):
    """Rows with a pair in the first part (apart at the list build) that touches now."""
    st = sim.state
    fresh = 0
    for i in range(st.n):
        js = sim.nj[sim.nstart[i]:sim.csplit[i]].astype(np.int64)
        d = st.x[i] - st.x[js]
        d -= st.box * np.round(d / st.box)
        fresh += bool(np.any((d**2).sum(axis=1) < (sim.rad[i] + sim.rad[js]) ** 2))
    return fresh


def test_row_layout_is_chosen_by_size_with_its_own_kernel(dense, monkeypatch):
    """Small systems keep plain sorted rows and a kernel with no canonical path (the predictor
    learns their pattern); the two-part rows and their kernel come from SPLIT_ROWS_MIN_PARTICLES
    on. Asking for a layout overrides the size rule."""
    from packings.dem import engine as eng
    from packings.dem.kernels import generate_source

    sc = scene(contact={"mu": 0.3})
    plain, _ = generate_source(sc.effects, split_rows=False)
    split, _ = generate_source(sc.effects, split_rows=True)
    assert "canon[kk]" in split and "k0 < cs" in split
    assert "canon[kk]" not in plain and "k0 < cs" not in plain
    assert eng.use_split_rows(eng.SPLIT_ROWS_MIN_PARTICLES)
    assert not eng.use_split_rows(eng.SPLIT_ROWS_MIN_PARTICLES - 1)
    small = Simulation(sc, copy_state(dense))
    assert dense.n < eng.SPLIT_ROWS_MIN_PARTICLES
    assert not small.split_rows and not small.kernels.split_rows
    assert np.array_equal(small.csplit, small.nstart[:-1])
    from packings.dem import plan

    monkeypatch.setattr(plan, "SPLIT_ROWS_MIN_PARTICLES", dense.n)
    big = Simulation(sc, copy_state(dense))
    assert big.split_rows and big.kernels.split_rows
    assert np.any(big.csplit > big.nstart[:-1])


def test_rows_hold_the_apart_pairs_then_the_contacts(dense):
    """Each list row holds its build_list row as two j-sorted parts, the pairs apart at the
    build first, the contacts after; `canon` lists the row's slots in increasing j."""
    st = copy_state(dense)
    sim = Simulation(scene(contact={"mu": 0.3}), st, split_rows=True)  # list built at st.x
    nstart, nj = nbr.build_list(st.x, sim.rad, st.box, sim.skin_eff)
    assert np.array_equal(sim.nstart, nstart)
    touching = 0
    for i in range(st.n):
        lo, cs, hi = sim.nstart[i], sim.csplit[i], sim.nstart[i + 1]
        assert lo <= cs <= hi
        assert np.array_equal(sim.nj[sim.canon[lo:hi]], nj[lo:hi])  # canonical order
        for part, want in ((slice(lo, cs), False), (slice(cs, hi), True)):
            js = sim.nj[part].astype(np.int64)
            assert np.all(np.diff(js) > 0)
            d = st.x[i] - st.x[js]
            d -= st.box * np.round(d / st.box)
            assert np.all(((d**2).sum(axis=1) < (sim.rad[i] + sim.rad[js]) ** 2) == want)
        touching += hi - cs
    assert 0 < touching < nj.shape[0]  # both parts are used
    assert touching == len(_list_contacts(sim))


@pytest.mark.parametrize("mu, fused", [(0.0, False), (0.3, False), (0.3, True)])
def test_contacts_made_since_the_list_build_keep_the_canonical_sums(dense, mu, fused):
    """A pair that was apart at the build and touches now sends its row through the canonical
    order: the bits are those of rows kept in one sorted part, and those of another skin
    (other lists, rebuilt at other steps)."""
    import numba

    sc = scene(contact={"mu": mu}, background={"gamma_b": 0.0025, "gamma_br": 0.0005})
    sims = [Simulation(sc, copy_state(dense), threads=2, split_rows=True),
            Simulation(sc, copy_state(dense), threads=2, split_rows=False),
            Simulation(scene(contact={"mu": mu}, background={"gamma_b": 0.0025,
                                                             "gamma_br": 0.0005},
                             neighbor={"skin": 0.35}), copy_state(dense), threads=2,
                       split_rows=True)]
    assert [s.kernels.split_rows for s in sims] == [True, False, True]
    assert np.array_equal(sims[1].csplit, sims[1].nstart[:-1])  # one part per row
    fresh = 0
    for _ in range(6):
        for s in sims:
            s.fused = fused
            s.advance(250, 3e-4)
        fresh = max(fresh, _fresh_rows(sims[0]))
    numba.set_num_threads(numba.config.NUMBA_NUM_THREADS)
    assert fresh > 0  # the canonical path ran
    assert sims[0].rebuilds > 0 and sims[2].rebuilds != sims[0].rebuilds
    for other in sims[1:]:
        _same_state_and_contacts(sims[0], other)


@pytest.mark.parametrize("threads", [1, 2])
def test_fused_sweep_stops_at_the_same_pressure_step(dense, threads):
    """A run to a pressure reads the velocities from the sweep's records after every step;
    it stops at the same step, in the same state, as the separate passes."""
    import numba

    sc = scene(contact={"mu": 0.3}, background={"gamma_b": 0.0025, "gamma_br": 0.0005})
    out = []
    for fused in (False, True):
        sim = Simulation(sc, copy_state(dense), threads=threads)
        sim.fused = fused
        p0 = sum(sim.pressure())
        done, status = sim.advance(20000, 1e-3, p_target=1.5 * p0)
        out.append((sim, done, status))
    numba.set_num_threads(numba.config.NUMBA_NUM_THREADS)
    (a, done_a, status_a), (b, done_b, status_b) = out
    assert status_a == status_b == 2 and 0 < done_a == done_b < 20000
    assert a.pressure() == b.pressure()
    _same_bits(a, b)


def test_sweep_records_are_aligned_and_hold_the_state(dense):
    from packings.dem.kernels import RECORD, RECORD_FIELDS

    sim = Simulation(scene(contact={"mu": 0.3}), copy_state(dense))
    sim.fused = True
    sim.advance(3, 1e-4)
    rec = sim.records.reshape(-1, RECORD)
    assert rec.shape[0] == dense.n and sim.records.ctypes.data % 128 == 0
    # after a call the records hold what the arrays hold (unpacked at the end)
    for name, arr in (("x", sim.state.x), ("v", sim.state.v), ("w", sim.w), ("force", sim.force),
                      ("torque", sim.torque)):
        o = RECORD_FIELDS[name]
        assert np.array_equal(rec[:, o:o + 3], arr), name
    assert np.array_equal(rec[:, RECORD_FIELDS["rad"]], sim.rad)
    sim.fused = False
    sim.advance(1, 1e-4)
    assert sim._records().shape[0] == 0  # no records held when not fused


def test_index_arrays_are_int32_below_two_to_the_31():
    assert nbr.index_dtype(2**31 - 1) == np.int32
    assert nbr.index_dtype(2**31) == np.int64
    st = packing(n=300, phi=0.6, seed=5)
    sim = Simulation(scene(), st)
    assert sim.nj.dtype == np.int32 and sim.rk.dtype == np.int32


def test_prefetch_is_a_hint_only():
    import numba

    from packings.dem.prefetch import prefetch

    @numba.njit
    def summed(a, idx):
        s = 0.0
        for k in range(idx.shape[0]):
            prefetch(a, idx[min(k + 4, idx.shape[0] - 1)])
            s += a[idx[k]]
        return s

    a = np.arange(100.0)
    idx = np.array([3, 99, 0, 50, 7], dtype=np.int64)
    assert summed(a, idx) == a[idx].sum()

    @numba.njit
    def on_2d(b):
        prefetch(b, 0)

    with pytest.raises(numba.core.errors.TypingError):
        on_2d(np.zeros((2, 2)))


def test_sweep_plan_covers_every_particle_once():
    from packings.dem.engine import sweep_plan

    st = packing(n=300, phi=0.6, seed=5)
    sim = Simulation(scene(), st)
    first = nbr.first_reverse_partner(sim.nstart, sim.nj, st.n)
    for chunks in (1, 2, 3):
        c, blocks, ready, late = sweep_plan(sim.nstart, first, chunks, block=64)
        assert blocks[0] == 0 and blocks[-1] == st.n and np.all(np.diff(blocks) > 0)
        assert c[0] == 0 and c[-1] == blocks.shape[0] - 1 and c.shape[0] == chunks + 1
        assert np.all(np.diff(blocks) <= 64)
        assert np.array_equal(np.sort(np.concatenate([np.flatnonzero(ready), late])),
                              np.arange(st.n))
        # a ready particle's partners of lower index all lie in its own chunk
        lo = np.zeros(st.n, dtype=np.int64)
        for q in range(chunks):
            lo[blocks[c[q]]:blocks[c[q + 1]]] = blocks[c[q]]
        owner = np.repeat(np.arange(st.n), np.diff(sim.nstart))
        assert np.all(owner[ready[sim.nj]] >= lo[sim.nj[ready[sim.nj]]])
        assert (late.shape[0] == 0) == (chunks == 1)


def test_restart_from_frame_is_bit_exact(dense, tmp_path):
    from packings.dem.engine import SERIES_COLUMNS
    from packings.dem.run import restart_state
    from packings.io import HDF5Sink

    sc = scene(contact={"mu": 0.1}, background={"gamma_b": 0.0025, "gamma_br": 0.0005})
    proto = [{"strain_rate": 1e-4, "until": {"steps": 800}}]
    # uninterrupted 2T
    st_full = copy_state(dense)
    sim_full, _ = run(sc, st_full, [{"strain_rate": 1e-4, "until": {"steps": 1600}}])
    # T, written to a file, restarted, T
    path = tmp_path / "half.h5"
    sim_a = Simulation(sc, copy_state(dense))
    sink = HDF5Sink(path, SERIES_COLUMNS)
    sink.start({"effects": dict(sim_a.effects)}, dense.d)
    run_protocol(sim_a, proto, {}, sink)
    sink.close()
    restored, effects = restart_state(path, -1)
    assert dict(effects) == dict(sim_a.effects)
    assert Simulation(sc, restored).pressure() == \
        sim_a.pressure()
    restored, _ = restart_state(path, -1)
    sim_b, _ = run(sc, restored, proto)
    assert sim_b.state.step == sim_full.state.step == dense.step + 1600
    assert np.array_equal(sim_b.state.x, sim_full.state.x)
    assert np.array_equal(sim_b.state.v, sim_full.state.v)
    assert np.array_equal(sim_b.w, sim_full.w)
    assert sim_b.state.box == sim_full.state.box
    fa, fb = sim_b.export_state(), sim_full.export_state()
    assert np.array_equal(fa.pairs, fb.pairs) and np.array_equal(fa.springs, fb.springs)


@pytest.mark.parametrize("mu", [0.0, 0.1])
def test_restart_start_frame_reports_the_stored_contact_forces(dense, tmp_path, mu):
    """The frame a continued run writes before its first step carries the forces of the frame
    it restarts from (not zeros): frame 0 of a zoom window is analysed like every frame."""
    from packings.dem.engine import SERIES_COLUMNS
    from packings.dem.run import restart_state
    from packings.io import HDF5Sink, read_frame

    sc = scene(contact={"mu": mu}, background={"gamma_b": 0.0025})
    path = tmp_path / "a.h5"
    sim = Simulation(sc, copy_state(dense))
    sink = HDF5Sink(path, SERIES_COLUMNS)
    sink.start({"effects": dict(sim.effects)}, dense.d)
    run_protocol(sim, [{"strain_rate": 1e-4, "until": {"steps": 300}}], {}, sink)
    sink.close()
    stored = read_frame(path, -1)["contacts"]
    restored, _ = restart_state(path, -1)
    _, mem = run(sc, restored, [{"strain_rate": 1e-4, "until": {"steps": 5}}])
    start = mem.frames[0]
    assert start["reason"] == "start" and len(stored) > 50
    assert np.array_equal(start["pairs"], stored[["i", "j"]].to_numpy())
    assert np.allclose(start["fn"], stored["fn"].to_numpy(), rtol=1e-12, atol=1e-15)
    assert np.allclose(np.linalg.norm(start["ft"], axis=1), stored["ft"].to_numpy(),
                       rtol=1e-9, atol=1e-15)
    assert start["fn"].mean() > 0


def test_end_on_frame_makes_the_last_interval_a_full_one(dense):
    """A pressure stop with `end_on_frame` goes on to the next frame of the grid: every frame
    interval is the same number of steps, the last one included, and p is past the target."""
    sc = scene(contact={"mu": 0.1}, background={"gamma_b": 0.0025})
    sim0 = Simulation(sc, copy_state(dense))
    target = 1.05 * sum(sim0.pressure())
    stage = {"strain_rate": 1e-3, "until": {"pressure": target}}
    out = {"frames_every": {"steps": 37}}
    sim_a, plain = run(sc, copy_state(dense), [stage], out)
    sim_b, grid = run(sc, copy_state(dense), [{**stage, "end_on_frame": True}], out)
    steps_a = [f["step"] for f in plain.frames]
    steps_b = [f["step"] for f in grid.frames]
    assert (steps_a[-1] - steps_a[0]) % 37 != 0, "choose a target that stops off the grid"
    assert set(np.diff(steps_b)) == {37}
    assert steps_b[:-1] == steps_a[:-1] and steps_b[-1] > steps_a[-1]
    assert sum(sim_b.pressure()) >= target


def test_frames_round_trip_every_bit(dense, tmp_path):
    from packings.dem.engine import SERIES_COLUMNS
    from packings.io import HDF5Sink, read_frame, read_series

    sc = scene(contact={"mu": 0.5}, background={"gamma_b": 0.0025})
    sim = Simulation(sc, copy_state(dense))
    mem = MemorySink()
    path = tmp_path / "run.h5"
    sink = HDF5Sink(path, SERIES_COLUMNS)

    class Tee:
        def start(self, m, d):
            mem.start(m, d)
            sink.start(m, d)

        def series(self, r):
            mem.series(r)
            sink.series(r)

        def frame(self, f):
            mem.frame(f)
            sink.frame(f)

    tee = Tee()
    tee.start({"effects": dict(sim.effects)}, dense.d)
    run_protocol(sim, [{"strain_rate": 1e-4, "until": {"steps": 300}}],
                 {"series_every": {"steps": 50}, "frames_every": {"steps": 100}}, tee)
    sink.close()
    series = read_series(path)
    for col in ("t", "L", "phi", "p", "ek", "er", "ep_n", "ep_t", "ea", "c", "p_slide"):
        assert np.array_equal(series[col].to_numpy(), [r[col] for r in mem.rows])
    assert len(mem.frames) == 4
    for k in (0, -1, 2):
        fr, ref = read_frame(path, k), mem.frames[k]
        for name in ("x", "v", "omega", "force", "torque"):
            assert np.array_equal(fr[name], ref[name])
        assert fr["L"] == ref["L"] and fr["t"] == ref["t"]
        con = fr["contacts"]
        assert np.array_equal(con[["i", "j"]].to_numpy(), ref["pairs"])
        assert np.array_equal(con["fn"].to_numpy(), ref["fn"])
        assert np.array_equal(con[["ftx", "fty", "ftz"]].to_numpy(), ref["ft"])
    with pytest.raises(IndexError, match="out of range.*4 frame"):
        read_frame(path, 4)


def test_specialised_kernels_equal_general_kernel_with_zero_coefficients(dense):
    general = {"tangential": "coulomb_spring", "tangential_damping": "viscous",
               "friction": "coulomb", "rotational_drag": "linear", "background_drag": "linear",
               "normal_damping": "viscous"}
    cases = [
        # mu = 0: the frictionless kernel has no spring, no rotation
        ({"mu": 0.0}, {"gamma_b": 0.0025, "gamma_br": 0.0005}),
        # gamma_n = 0: no normal dashpot; gamma_b = 0: no drag
        ({"mu": 0.2, "gamma_n": 0.0}, {"gamma_b": 0.0, "gamma_br": 0.0005}),
    ]
    for contact, background in cases:
        special = scene(contact=contact, background=background)
        full = scene(contact=contact, background=background, effects=general)
        assert special.effects != full.effects
        a = Simulation(special, copy_state(dense))
        b = Simulation(full, copy_state(dense))
        for _ in range(1500):
            a.step(1e-4)
            b.step(1e-4)
        assert np.allclose(a.state.x, b.state.x, rtol=0, atol=1e-12)
        assert np.allclose(a.state.v, b.state.v, rtol=0, atol=1e-14)
    frictionless = Simulation(scene(contact={"mu": 0.0}), copy_state(dense))
    assert not frictionless.history and not frictionless.rotation
    assert frictionless.hist.size == 0 and frictionless.w.size == 0


def test_coulomb_limit_never_exceeded(dense):
    for mu in (1e-4, 0.1, 1.0):
        sc = scene(contact={"mu": mu}, background={"gamma_b": 0.0025, "gamma_br": 0.0005})
        sim, sink = run(sc, copy_state(dense), [{"strain_rate": 3e-4, "until": {"steps": 1500}}],
                        {"frames_every": {"steps": 100}})
        for fr in sink.frames:
            ft = np.linalg.norm(fr["ft"], axis=1)
            limit = mu * np.maximum(fr["fn"], 0.0)
            # f_t is recovered from the stored pair force as f - (f.n) n: that split costs a few
            # ulps of |f_n|, the only slack allowed here
            roundoff = 8 * np.finfo(float).eps * np.abs(fr["fn"])
            assert np.all(ft <= limit + roundoff)
            at_limit = np.abs(ft - limit) <= 1e-9 * limit + roundoff
            assert np.all(fr["sliding"][~at_limit] == False)  # noqa: E712


def test_jamming_fraction_falls_as_friction_grows():
    st0 = random_placement(400, 0.5, 1.5, 0.3, 5)
    phis = {}
    for mu in (0.0, 1.0):
        sc = scene(contact={"mu": mu}, background={"gamma_b": 0.0025, "gamma_br": 0.0005})
        st = copy_state(st0)
        sim = Simulation(sc, st)
        run_protocol(sim, [{"strain_rate": 3e-3, "until": {"phi": 0.5}},
                           {"strain_rate": 3e-4, "until": {"pressure": 2e-3}}], {}, None)
        phis[mu] = st.phi()
    assert phis[1.0] < phis[0.0] - 0.03, phis


def test_nan_in_state_is_reported_with_particle_and_step(dense):
    st = copy_state(dense)
    st.v[17, 1] = np.nan
    # refused at the start, naming the particle, before it spreads to its contacts
    with pytest.raises(NumericalError, match="non-finite velocity of particle 17 at step"):
        Simulation(scene(), st)
    # and during a run: the first particle to go non-finite, with the step
    st = copy_state(dense)
    sim = Simulation(scene(), st)
    sim.step(0.0)
    st.x[23, 2] = np.inf
    with pytest.raises(NumericalError, match=f"position of particle 23 at step {st.step}"):
        sim.check_finite()


def test_random_placement_numbers_particles_along_a_space_filling_curve():
    from packings.dem.prepare import spatial_order

    st = random_placement(3000, 0.5, 1.5, 0.3, 11)
    assert np.array_equal(spatial_order(st.x, st.box), np.arange(st.n))
    # consecutive ids are neighbours in space: far closer than two random particles
    step = np.diff(st.x, axis=0)
    step -= st.box * np.round(step / st.box)
    assert np.median(np.linalg.norm(step, axis=1)) < 0.15 * st.box
    # still a valid placement: no overlaps
    sim = Simulation(scene(), st)
    assert sim.observe(0.0, 0)["n_contacts"] == 0


def test_numbering_curve_is_chosen_by_size_and_keeps_cells_contiguous(monkeypatch):
    from packings.dem import prepare
    from packings.dem.prepare import numbering_curve, spatial_order

    limit = prepare.LEXICOGRAPHIC_MIN_PARTICLES
    assert numbering_curve(limit - 1) == "morton"
    assert numbering_curve(limit) == "lexicographic"
    rng = np.random.default_rng(3)
    box = 7.0
    x = rng.random((2000, 3)) * box
    cells = np.minimum((x / 1.0).astype(np.int64), 6)
    lex = spatial_order(x, box, curve="lexicographic")
    key = (cells[lex, 0] * 7 + cells[lex, 1]) * 7 + cells[lex, 2]
    # cells in x, then y, then z order; each cell's particles contiguous, in input order
    assert np.all(np.diff(key) >= 0)
    ties = np.diff(key) == 0
    assert ties.any() and np.all(np.diff(lex)[ties] > 0)
    morton = spatial_order(x, box, curve="morton")
    assert np.array_equal(spatial_order(x, box), morton)  # 2000 < limit: by size, Morton
    assert np.array_equal(np.sort(morton), np.arange(2000)) and not np.array_equal(morton, lex)
    with pytest.raises(ValueError, match="curve = 'hilbert'"):
        spatial_order(x, box, curve="hilbert")
    # a fresh packing above the limit is numbered lexicographically
    monkeypatch.setattr(prepare, "LEXICOGRAPHIC_MIN_PARTICLES", 500)
    st = random_placement(800, 0.5, 1.5, 0.3, 5)
    assert np.array_equal(spatial_order(st.x, st.box, curve="lexicographic"), np.arange(st.n))
    sim = Simulation(scene(), st)
    assert sim.observe(0.0, 0)["n_contacts"] == 0


def test_an_unrecorded_stage_writes_nothing_and_changes_no_bit(dense):
    """`record: false` (a zoom's run-in): the stage writes no series row and no frame; the next
    stage starts with a row and a frame of its start state; the trajectory is the recorded
    run's to the last bit."""
    sc = scene(contact={"mu": 0.1}, background={"gamma_b": 0.0025})
    sim0 = Simulation(sc, copy_state(dense))
    target = 1.03 * sum(sim0.pressure())
    run_in = {"strain_rate": 1e-3, "until": {"pressure": target}}
    window = {"strain_rate": 1e-3, "until": {"steps": 120}}
    out = {"frames_every": {"steps": 37}, "series_every": {"steps": 10}}
    sim_a, recorded = run(sc, copy_state(dense), [run_in, window], out)
    sim_b, quiet = run(sc, copy_state(dense),
                       [{"strain_rate": 2e-3, "until": {"steps": 50}, "record": False},
                        {**run_in, "record": False}, window], out)
    sim_c, loud = run(sc, copy_state(dense), [{"strain_rate": 2e-3, "until": {"steps": 50}},
                                              run_in, window], out)
    assert np.array_equal(sim_b.state.x, sim_c.state.x)
    assert np.array_equal(sim_b.state.v, sim_c.state.v)
    assert {f["stage"] for f in quiet.frames} == {2} and {r["stage"] for r in quiet.rows} == {2}
    assert quiet.frames[0]["reason"] == "start"
    steps = [f["step"] for f in quiet.frames]
    assert set(np.diff(steps[:-1])) == {37}  # one grid from the window's start
    assert quiet.rows[0]["step"] == steps[0] and len(quiet.rows) == 1 + 120 // 10
    # the unrecorded run-in ends where the recorded one does (the same stop, p >= target);
    # from there on the frames are the recorded run's
    assert steps == [f["step"] for f in loud.frames if f["stage"] == 2 or
                     f["reason"] == "end of stage (pressure)"]
    assert len([f for f in recorded.frames if f["stage"] == 0]) > 2
