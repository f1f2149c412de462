"""Small builders shared by the DEM tests."""

from __future__ import annotations

import numpy as np

from packings.dem.engine import MemorySink, Simulation, State, run_protocol
from packings.dem.prepare import random_placement
from packings.dem.scene import load_scene

BASE = {
    "material": {"density": 1.0},
    "contact": {"kn": 1.0, "gamma_n": 0.025, "kt": 0.2, "gamma_t": 0.005, "mu": 0.0},
    "background": {"gamma_b": 0.0, "gamma_br": 0.0},
    "time_step": {"fraction_of_tc": 0.02},
    "protocol": [{"strain_rate": 0.0, "until": {"steps": 1}}],
}


def scene(contact=None, background=None, fraction=0.02, protocol=None, effects=None, **extra):
    raw = {k: (dict(v) if isinstance(v, dict) else v) for k, v in BASE.items()}
    raw["contact"].update(contact or {})
    raw["background"].update(background or {})
    raw["time_step"] = {"fraction_of_tc": fraction}
    raw["protocol"] = protocol or BASE["protocol"]
    raw.setdefault("box", {"length": 20.0})
    raw["initial"] = {"file": "unused.csv"}
    if effects:
        raw["effects"] = effects
    raw.update(extra)
    return load_scene(raw)


def two_spheres(d1, d2, gap, v_rel, box=20.0, tangential=(0.0, 0.0)):
    """Particle 0 left of particle 1 along x, approaching with relative speed v_rel."""
    c = box / 2
    half = 0.25 * (d1 + d2) + 0.5 * gap
    x = np.array([[c - half, c, c], [c + half, c, c]])
    m1, m2 = d1**3, d2**3
    v = np.zeros((2, 3))
    v[0, 0] = v_rel * m2 / (m1 + m2)
    v[1, 0] = -v_rel * m1 / (m1 + m2)
    v[0, 1] = tangential[0]
    v[1, 1] = tangential[1]
    return State(x=x, v=v, d=np.array([d1, d2], dtype=float), box=box, box0=box)


def packing(n=200, phi=0.55, seed=3, rate=2e-3, contact=None):
    """A small random frictionless packing compressed to phi (a gas-to-dense test state)."""
    st = random_placement(n, 0.5, 1.5, 0.3, seed)
    sc = scene(contact=contact or {}, background={"gamma_b": 0.0025})
    sim = Simulation(sc, st)
    run_protocol(sim, [{"strain_rate": rate, "until": {"phi": phi}}], {}, None)
    return State(x=st.x.copy(), v=st.v.copy(), d=st.d.copy(), box=st.box, box0=st.box0,
                 strain=st.strain, t=st.t, step=st.step)


def copy_state(st: State) -> State:
    return State(x=st.x.copy(), v=st.v.copy(), d=st.d.copy(), box=st.box, box0=st.box0,
                 w=None if st.w is None else st.w.copy(), strain=st.strain, t=st.t,
                 step=st.step)


def run(sc, st, protocol, output=None, threads=None):
    sim = Simulation(sc, st, threads=threads)
    sink = MemorySink()
    sink.start({}, st.d)
    run_protocol(sim, protocol, output or {}, sink)
    return sim, sink
