"""Hard cases: quiet compressions, mu -> 0, degenerate geometry, blow-ups, invariants."""

import math

import numpy as np
import pytest
from dem_helpers import copy_state, packing, scene
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from packings.dem.engine import NumericalError, Simulation, State


def _lattice(k=4, spacing=0.999, d=1.0):
    """Simple cubic crystal of equal spheres, each slightly overlapping its 6 neighbours."""
    g = (np.arange(k) + 0.5) * spacing
    x = np.array(np.meshgrid(g, g, g, indexing="ij")).reshape(3, -1).T.copy()
    box = k * spacing
    return State(x=x, v=np.zeros_like(x), d=np.full(len(x), d), box=box, box0=box)


def test_affine_compression_of_a_gas_has_exactly_zero_kinetic_energy():
    rng = np.random.default_rng(0)
    n, box = 20, 30.0
    x = np.stack([np.linspace(1, 28, n), rng.uniform(0, box, n), rng.uniform(0, box, n)], 1)
    st0 = State(x=x, v=np.zeros((n, 3)), d=np.full(n, 0.8), box=box, box0=box)
    sim = Simulation(scene(contact={"mu": 0.3}, background={"gamma_b": 0.0025}), st0)
    sim.advance(5000, 1e-4)
    row = sim.observe(1e-4, 0)
    assert row["ek"] == 0.0 and row["er"] == 0.0 and row["n_contacts"] == 0
    assert row["ea"] > 0.0


@pytest.mark.parametrize("mu", [0.0, 0.5])
def test_affine_compression_of_a_crystal_stays_at_round_off_of_the_non_affine_part(mu):
    st0 = _lattice()
    sim = Simulation(scene(contact={"mu": mu}, background={"gamma_b": 0.0025,
                                                            "gamma_br": 0.0005}), st0)
    sim.advance(3000, 1e-4)
    row = sim.observe(1e-4, 0)
    assert row["n_contacts"] == 3 * st0.n  # every lattice bond is a contact
    assert row["ep"] > 0
    # E_k obtained by subtracting the affine part from the total kinetic energy would carry an
    # error of ~eps * E_a; the non-affine velocities here are far below even that
    assert row["ek"] < 1e-3 * np.finfo(float).eps * row["ea"]


@pytest.fixture(scope="module")
def start():
    return packing(n=150, phi=0.64, seed=8)


def test_mu_to_zero_converges_to_the_frictionless_run(start):
    def run(mu):
        sc = scene(contact={"mu": mu}, background={"gamma_b": 0.0025, "gamma_br": 0.0005})
        sim = Simulation(sc, copy_state(start))
        # short enough that the packing's chaotic amplification of differences stays small
        sim.advance(1000, 1e-4)
        return sim

    ref = run(0.0)
    dist = {}
    for mu in (1e-4, 1e-6, 1e-9):
        sim = run(mu)
        dist[mu] = float(np.abs(sim.state.x - ref.state.x).max())
        fr = sim.frame(0, "")
        fn_mean = fr["fn"].mean()
        ft_star = np.linalg.norm(fr["ft"], axis=1) / (mu * fn_mean)
        assert np.isfinite(ft_star).all() and ft_star.max() < 50
    # differences shrink (at least) linearly with mu
    assert dist[1e-6] < 3e-2 * dist[1e-4]
    assert dist[1e-9] < 3e-3 * dist[1e-6]
    assert dist[1e-9] < 1e-7


def test_coincident_centres_give_finite_forces():
    x = np.array([[2.0, 2.0, 2.0], [2.0, 2.0, 2.0], [3.2, 2.0, 2.0]])
    st0 = State(x=x, v=np.zeros((3, 3)), d=np.array([1.0, 1.0, 1.0]), box=6.0, box0=6.0)
    sim = Simulation(scene(contact={"mu": 0.5}), st0)
    assert np.isfinite(sim.force).all() and np.abs(sim.force[0]).max() > 0
    sim.advance(3, 0.0)
    assert np.isfinite(sim.state.x).all()


def test_huge_overlap_is_reported_with_pair_and_step():
    x = np.array([[2.0, 2.0, 2.0], [2.3, 2.0, 2.0]])
    st0 = State(x=x, v=np.zeros((2, 3)), d=np.array([1.0, 1.0]), box=6.0, box0=6.0)
    sim = Simulation(scene(), st0)
    with pytest.raises(NumericalError, match=r"overlap of particles 0 and 1 .* at step 0"):
        sim.observe(0.0, 0)


def test_touching_spheres_exert_no_force():
    x = np.array([[2.0, 2.0, 2.0], [3.0, 2.0, 2.0]])
    st0 = State(x=x, v=np.zeros((2, 3)), d=np.array([1.0, 1.0]), box=6.0, box0=6.0)
    sim = Simulation(scene(contact={"mu": 0.5}), st0)
    assert np.all(sim.force == 0.0)
    assert sim.observe(0.0, 0)["n_contacts"] == 0


def test_particles_crossing_the_boundary_every_step():
    n, box = 6, 3.2
    rng = np.random.default_rng(2)
    x = rng.uniform(0, box, (n, 3))
    v = np.zeros((n, 3))
    v[:, 0] = 0.9 * box / 0.0115 / 10  # ~a tenth of the box per step
    st0 = State(x=x, v=v, d=np.full(n, 0.5), box=box, box0=box)
    sim = Simulation(scene(), st0)
    for _ in range(200):
        sim.advance(1, 0.0)
        assert np.all((sim.state.x >= 0) & (sim.state.x < sim.state.box))


def test_blow_up_is_detected_within_an_output_interval(start):
    st0 = copy_state(start)
    st0.v[42] = [1e3, 0.0, 0.0]
    sim = Simulation(scene(), st0)
    sim.advance(5, 0.0)
    with pytest.raises(NumericalError, match="particle"):
        sim.check_finite()


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(seed=st.integers(0, 2**31 - 1), mu=st.sampled_from([1e-3, 0.1, 1.0]),
       n=st.integers(2, 20), rate=st.sampled_from([0.0, 1e-3, -1e-3]))
def test_invariants_under_random_states(seed, mu, n, rate):
    rng = np.random.default_rng(seed)
    box = 3.5
    st0 = State(x=rng.uniform(0, box, (n, 3)), v=rng.normal(scale=0.05, size=(n, 3)),
                w=rng.normal(scale=0.1, size=(n, 3)), d=rng.uniform(0.5, 1.0, n), box=box,
                box0=box)
    sc = scene(contact={"mu": mu}, background={"gamma_b": 0.0, "gamma_br": 0.001})
    sim = Simulation(sc, st0)
    mass = sim.mass[:, None]
    p0 = (mass * st0.v).sum(axis=0)
    scale = float((mass * np.abs(st0.v)).sum()) + 1e-300
    for _ in range(30):
        sim.advance(1, rate)
        fr = sim.frame(0, "")
        if len(fr["fn"]):
            ft = np.linalg.norm(fr["ft"], axis=1)
            eps = 8 * np.finfo(float).eps * np.abs(fr["fn"])
            assert np.all(ft <= mu * np.maximum(fr["fn"], 0) + eps)
            nrm = fr["branch"] / np.linalg.norm(fr["branch"], axis=1)[:, None]
            s = fr["spring"]
            along = np.abs((s * nrm).sum(axis=1))
            assert np.all(along <= 1e-12 * (np.linalg.norm(s, axis=1) + 1e-300) + 1e-300)
    p1 = (mass * sim.state.v).sum(axis=0)
    assert np.abs(p1 - p0).max() <= 1e-13 * scale + 1e-18


@pytest.mark.slow
def test_ten_million_steps_keep_box_strain_and_positions_consistent():
    st0 = _lattice(k=3, spacing=1.2, d=0.5)
    rng = np.random.default_rng(1)
    st0.v = rng.normal(scale=1e-3, size=st0.v.shape)
    sim = Simulation(scene(contact={"mu": 0.1}), st0)
    steps, rate = 10_000_000, 1e-9
    done, _ = sim.advance(steps, rate)
    s = sim.state
    assert done == steps and s.step == steps
    assert s.strain == pytest.approx(rate * sim.dt * steps, rel=1e-9)
    assert s.box == pytest.approx(s.box0 * math.exp(-s.strain), rel=1e-15)
    assert s.phi() == pytest.approx(s.n * math.pi / 6 * 0.125 / s.box**3, rel=1e-14)
    assert np.all((s.x >= 0) & (s.x < s.box))


def _relaxation(start, fraction, t_end, sample_dt):
    sc = scene(contact={"mu": 0.1}, background={"gamma_b": 0.08, "gamma_br": 0.016},
               fraction=fraction)
    st0 = copy_state(start)
    rng = np.random.default_rng(4)
    st0.v = rng.normal(scale=3e-3, size=st0.v.shape)  # a synthetic event: a sudden kick
    sim = Simulation(sc, st0)
    every = int(round(sample_dt / sim.dt))
    ratios = []
    for _ in range(int(round(t_end / sample_dt))):
        sim.advance(every, 1e-9)
        row = sim.observe(1e-9, 0)
        ratios.append(row["ek"] / row["ep"])
    return np.array(ratios)


@pytest.fixture(scope="module")
def jammed():
    return packing(n=80, phi=0.70, seed=4)


def test_energy_ratio_resolved_over_12_decades_and_independent_of_the_time_step(jammed):
    coarse = _relaxation(jammed, 0.02, 300.0, 4.0)
    fine = _relaxation(jammed, 0.002, 300.0, 4.0)
    decades = np.log10(coarse[0] / coarse.min())
    assert decades > 12, decades
    assert np.all(np.isfinite(coarse)) and np.all(coarse > 0)
    # No noise floor: the decay goes on at the same rate as with a 10x smaller time step, all the
    # way down (fit over the last 8 decades). Pointwise, contacts that open or close a little
    # earlier or later make single samples differ by up to 0.03-0.16 decades (packings of seeds
    # 4-7), so the curve as a whole is compared through its median deviation.
    t = 4.0 * np.arange(1, coarse.size + 1)
    late = t > 100.0
    rate_coarse = np.polyfit(t[late], np.log10(coarse[late]), 1)[0]
    rate_fine = np.polyfit(t[late], np.log10(fine[late]), 1)[0]
    assert rate_coarse < -0.02
    assert abs(rate_coarse / rate_fine - 1.0) < 0.01, (rate_coarse, rate_fine)
    assert np.median(np.abs(np.log10(coarse / fine))) < 0.02


def test_topology_edge_cases_for_large_and_degenerate_networks():
    from packings.topology import bottleneck, diagrams, wasserstein

    rng = np.random.default_rng(0)
    n, m = 30000, 100000
    i = rng.integers(0, n, m)
    j = (i + rng.integers(1, 50, m)) % n
    w = rng.exponential(size=m)
    dg = diagrams(i, j, w)
    assert np.all(dg[0][:, 0] >= dg[0][:, 1]) and np.all(dg[1][:, 0] >= dg[1][:, 1])
    assert np.all(np.isfinite(dg[0])) and np.all(np.isfinite(dg[1]))
    # diagrams that differ only in their essential point: the distance is that point's shift
    a = np.array([[1.0, 0.0], [0.5, 0.3]])
    b = np.array([[0.8, 0.0], [0.5, 0.3]])
    assert wasserstein(a, b) == pytest.approx(0.2, abs=1e-15)
    assert bottleneck(a, b) == pytest.approx(0.2, abs=1e-15)
    empty = np.zeros((0, 2))
    assert wasserstein(empty, empty) == 0.0 and bottleneck(empty, empty) == 0.0
    assert wasserstein(dg[1], dg[1]) == 0.0


@pytest.mark.slow
def test_million_edge_network():
    from packings.topology import diagrams

    rng = np.random.default_rng(1)
    n, m = 300000, 1000000
    i = rng.integers(0, n, m)
    j = (i + rng.integers(1, 50, m)) % n
    dg = diagrams(i, j, rng.exponential(size=m))
    assert len(dg[0]) > 0 and np.all(dg[0][:, 0] >= dg[0][:, 1])
