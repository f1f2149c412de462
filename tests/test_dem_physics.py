"""Analytic checks of the contact model and the integrator."""

import math

import numpy as np
import pytest
from dem_helpers import copy_state, packing, scene, two_spheres

from packings.dem.engine import Simulation
from packings.dem.scene import contact_duration, restitution, sphere_mass


def _collide(sc, st, max_steps=200000):
    """Step until the pair has touched and separated; returns (sim, t_start, t_end, history)."""
    sim = Simulation(sc, st)
    rs = 0.5 * (st.d[0] + st.d[1])

    def gap():
        dx = st.x[1] - st.x[0]
        dx -= st.box * np.round(dx / st.box)
        return np.linalg.norm(dx) - rs

    g_prev, t_prev = gap(), st.t
    t_start = t_end = None
    slides = []
    for _ in range(max_steps):
        sim.step(0.0)
        g = gap()
        if t_start is None and g < 0 <= g_prev:
            t_start = t_prev + (st.t - t_prev) * g_prev / (g_prev - g)
        if t_start is not None and sim.slide.size:
            slides.append(bool(sim.slide[0]) if g < 0 else None)
        if t_start is not None and g >= 0 > g_prev:
            t_end = t_prev + (st.t - t_prev) * (-g_prev) / (g - g_prev)
            break
        g_prev, t_prev = g, st.t
    assert t_end is not None, "the spheres never separated"
    return sim, t_start, t_end, slides


def test_head_on_smallest_largest_matches_analytic_r_and_tc():
    sc = scene(contact={"mu": 0.0}, fraction=0.002)
    st = two_spheres(0.5, 1.5, gap=0.01, v_rel=0.01)
    v_before = st.v[0, 0] - st.v[1, 0]
    sim, t0, t1, _ = _collide(sc, st)
    v_after = st.v[0, 0] - st.v[1, 0]
    m1, m2 = sphere_mass(0.5, 1.0), sphere_mass(1.5, 1.0)
    m12 = m1 * m2 / (m1 + m2)
    assert m12 == pytest.approx(0.063, abs=5e-4)
    tc = contact_duration(m12, 1.0, 0.025)
    r = restitution(m12, 1.0, 0.025)
    assert tc == pytest.approx(0.79, abs=0.005) and r == pytest.approx(0.855, abs=0.001)
    assert (t1 - t0) == pytest.approx(tc, rel=5e-3)
    assert -v_after / v_before == pytest.approx(r, rel=5e-3)


def _contact_point_tangential_velocity(sim):
    st = sim.state
    r = 0.5 * st.d
    n = np.array([-1.0, 0.0, 0.0])  # from particle 1 to particle 0
    w = sim.w
    v_rel = st.v[0] - st.v[1] - np.cross(r[0] * w[0] + r[1] * w[1], n)
    return v_rel[1]


def test_oblique_impact_sticking_regime():
    """mu large, no damping: the contact-point tangential velocity oscillates at
    omega_t = sqrt(k_t 7/m) during t_c = pi/omega_n: v_t'/v_t = cos(pi sqrt(k_t/k_n * 7/2))."""
    sc = scene(contact={"mu": 100.0, "gamma_n": 0.0, "gamma_t": 0.0}, fraction=0.002)
    st = two_spheres(1.0, 1.0, gap=0.001, v_rel=1e-3, tangential=(5e-5, -5e-5))
    sim = Simulation(sc, copy_state(st))
    vt0 = _contact_point_tangential_velocity(sim)
    sim, t0, t1, slides = _collide(sc, sim.state)
    vt1 = _contact_point_tangential_velocity(sim)
    expected = math.cos(math.pi * math.sqrt(0.2 * 7.0 / 2.0))
    assert not any(s for s in slides if s is not None)
    assert vt1 / vt0 == pytest.approx(expected, rel=5e-3)


def test_oblique_impact_sliding_regime():
    """Gross sliding (v_t > 7/2 mu (1+e) v_n): tangential impulse = mu * normal impulse, so each
    sphere spins up to omega = mu J_n R / I and its tangential velocity changes by mu J_n / m."""
    # small speeds: the sliding displacement (v_t t_c)^2 / d must stay far below the overlap
    mu, vn, vt = 0.1, 1e-5, 5e-5
    sc = scene(contact={"mu": mu, "gamma_n": 0.0, "gamma_t": 0.0}, fraction=0.002)
    st = two_spheres(1.0, 1.0, gap=1e-7, v_rel=vn, tangential=(vt / 2, -vt / 2))
    m = sphere_mass(1.0, 1.0)
    sim, _, _, slides = _collide(sc, st)
    jn = m * vn  # 2 m12 v_n, elastic
    inertia = m / 10.0
    omega_expected = mu * jn * 0.5 / inertia
    in_contact = [s for s in slides if s is not None]
    assert len(in_contact) > 100 and all(in_contact[1:-1])
    assert abs(sim.w[0, 2]) == pytest.approx(omega_expected, rel=5e-3)
    assert abs(sim.w[1, 2]) == pytest.approx(omega_expected, rel=5e-3)
    assert vt / 2 - st.v[0, 1] == pytest.approx(mu * jn / m, rel=5e-3)


def _energy_error(fraction, state, duration=10.0):
    sc = scene(contact={"mu": 0.0, "gamma_n": 0.0}, fraction=fraction)
    st = copy_state(state)
    sim = Simulation(sc, st)
    e0 = None
    worst = 0.0
    nsteps = int(round(duration / sim.dt))
    for k in range(nsteps + 1):
        if k:
            sim.step(0.0)
        if k % 4 == 0 or k == nsteps:
            row = sim.observe(0.0, 0)
            e = row["ek"] + row["ep"]
            e0 = e if e0 is None else e0
            worst = max(worst, abs(e - e0) / e0)
    return worst


@pytest.fixture(scope="module")
def hot_packing():
    st = packing(n=120, phi=0.68, seed=11)
    rng = np.random.default_rng(5)
    st.v = rng.normal(scale=1e-3, size=st.v.shape)
    st.v -= st.v.mean(axis=0)
    return st


def test_energy_conserved_with_second_order_error(hot_packing):
    # The worst energy drift over a run is set by whichever collision happens to be resolved
    # worst, so the ratio between two neighbouring time steps scatters (1.4 ... 2.7 measured);
    # the order is the log-log slope fitted over a factor 8 in dt.
    fractions = (0.04, 0.02, 0.01, 0.005)
    errors = [_energy_error(f, hot_packing) for f in fractions]
    assert errors[-1] < 1e-5
    assert all(a > b for a, b in zip(errors, errors[1:], strict=False)), errors
    order = np.polyfit(np.log(fractions), np.log(errors), 1)[0]
    assert 1.8 < order < 2.2, (errors, order)


@pytest.mark.parametrize("mu", [0.0, 0.5])
def test_momentum_conserved_to_round_off(hot_packing, mu):
    sc = scene(contact={"mu": mu}, background={"gamma_b": 0.0, "gamma_br": 0.003})
    st = copy_state(hot_packing)
    sim = Simulation(sc, st)
    mass = sim.mass
    p0 = (mass[:, None] * st.v).sum(axis=0)
    scale = float((mass[:, None] * np.abs(st.v)).sum())
    for _ in range(1500):
        sim.step(1e-4)
    p1 = (mass[:, None] * st.v).sum(axis=0)
    assert np.abs(p1 - p0).max() < 1e-13 * scale


def test_time_step_above_stability_limit_is_refused():
    from packings.config import ConfigError

    with pytest.raises(ConfigError, match="fraction_of_tc.*stability limit"):
        scene(fraction=0.5)


def test_the_series_energy_comes_from_what_the_effects_declare(monkeypatch):
    """E_p sums the elastic energies the chosen normal and tangential effects declare; a model
    with a force but no known energy is refused instead of reported with a wrong E_p."""
    import dataclasses

    from packings.dem import effects as fx

    chosen = fx.choose_effects({"mu": 0.3, "kn": 2.0, "kt": 0.4, "gamma_n": 0.1}, {})
    assert fx.elastic_energy_coefficients(chosen, {"kn": 2.0, "kt": 0.4}) == (2.0, 0.4)
    frictionless = fx.choose_effects({"mu": 0.0, "kn": 2.0, "kt": 0.4}, {})
    assert fx.elastic_energy_coefficients(frictionless, {"kn": 2.0, "kt": 0.4}) == (2.0, 0.0)
    hertz = dataclasses.replace(fx.REGISTRY["normal"]["hooke"], name="hertz", energy=None)
    monkeypatch.setitem(fx.REGISTRY["normal"], "hertz", hertz)
    with pytest.raises(ValueError, match="'normal: hertz' declares no elastic energy"):
        fx.elastic_energy_coefficients({**chosen, "normal": "hertz"}, {"kn": 2.0})
    # the tangential spring's transport is the effect's own call, not the template's
    spring = fx.REGISTRY["tangential"]["coulomb_spring"]
    assert any(line.startswith("nsx, nsy, nsz = transport_spring(") for line in spring.spring_code)
    assert "transport_spring" in spring.functions
