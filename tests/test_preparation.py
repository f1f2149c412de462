"""The preparation of a random start: placement (compression from phi_start, or overlap-free
placement directly at phi) and the kinetic state the frictional loading starts from (as
compressed, quenched, relaxed), their checks and what the run file records of them."""

import json

import numpy as np
import pytest
import yaml

from packings.config import ConfigError
from packings.dem import prepare as pr
from packings.dem.engine import Interrupted, Simulation
from packings.dem.prepare import overlap_free_placement, random_diameters
from packings.dem.run import RELAX_CHECK_STEPS, initial_state, prepare_random, simulate
from packings.dem.scene import load_scene


def _scene(n=150, phi=0.5, mu=0.0, **init):
    return load_scene({"particles": {"count": n, "seed": 4},
                       "initial": {"phi": phi, "strain_rate": 1e-2, **init},
                       "contact": {"mu": mu},
                       "protocol": [{"strain_rate": 1e-3, "until": {"steps": 20}}]})


def _max_relative_overlap(st):
    """Largest (rs - r)/rs over all pairs, by brute force (minimum image)."""
    dx = st.x[:, None, :] - st.x[None, :, :]
    dx -= st.box * np.round(dx / st.box)
    r = np.sqrt((dx**2).sum(-1))
    np.fill_diagonal(r, np.inf)
    rs = 0.5 * (st.d[:, None] + st.d[None, :])
    return float(((rs - r) / rs).max())


@pytest.mark.parametrize("tolerance", [1e-6, 1e-3])
def test_overlap_free_placement_has_no_overlap_above_the_tolerance(tolerance):
    st, info = overlap_free_placement(200, 0.5, 1.5, 0.55, 7, tolerance=tolerance)
    assert _max_relative_overlap(st) <= tolerance
    assert info["max_overlap"] == pytest.approx(max(0.0, _max_relative_overlap(st)), abs=1e-15)
    assert st.phi() == pytest.approx(0.55, rel=1e-12)
    assert np.all(st.v == 0.0) and np.all(st.w == 0.0)
    assert np.all((st.x >= 0.0) & (st.x < st.box))
    # the diameters random_placement draws for the seed, numbered along the space-filling order
    assert np.array_equal(np.sort(st.d), np.sort(random_diameters(200, 0.5, 1.5, 7)))


def test_overlap_free_placement_repeats_from_its_seed_and_ignores_its_batches(monkeypatch):
    ref, _ = overlap_free_placement(180, 0.5, 1.5, 0.5, 3)
    other, _ = overlap_free_placement(180, 0.5, 1.5, 0.5, 4)
    assert not np.array_equal(ref.x, other.x)
    monkeypatch.setattr(pr, "FIRE_BATCH", 180 * 7)  # 7 iterations per compiled call
    again, _ = overlap_free_placement(180, 0.5, 1.5, 0.5, 3)
    assert np.array_equal(again.x, ref.x) and np.array_equal(again.d, ref.d)
    asked = []
    with pytest.raises(Interrupted, match="random placement"):
        overlap_free_placement(180, 0.5, 1.5, 0.5, 3,
                               should_stop=lambda: asked.append(1) or len(asked) > 2)


def test_overlap_free_placement_above_jamming_is_refused_with_the_way_out():
    with pytest.raises(ConfigError, match="initial.overlap_tolerance.*placement: compress"):
        overlap_free_placement(80, 0.5, 1.5, 0.7, 1)


def test_default_preparation_keys_reproduce_the_state_bit_for_bit():
    from packings.workflow.accuracy import prepared

    absent = prepare_random(_scene())
    explicit = prepare_random(_scene(placement="compress", kinetic="as_compressed"))
    # the compression spelled out: random placement at phi_start, frictionless run to phi
    by_hand = prepared(150, 4, phi=0.5, rate=1e-2)
    for st in (explicit, by_hand):
        for key in ("x", "v", "d"):
            assert np.array_equal(getattr(st, key), getattr(absent, key)), key
        assert st.box == absent.box and st.step == absent.step
    assert np.any(absent.v != 0.0)  # as compressed: the gas still moves


def test_random_placement_start_is_at_phi_without_overlap_and_at_rest():
    record = {}
    st = initial_state(_scene(placement="random", overlap_tolerance=1e-5), record=record)
    assert st.phi() == pytest.approx(0.5, rel=1e-12) and st.step == 0
    assert _max_relative_overlap(st) <= 1e-5
    assert np.all(st.v == 0.0)
    assert record["placement"] == "random" and record["kinetic"] == "as_compressed"
    assert record["placement_max_overlap"] <= 1e-5 and record["ek"] == 0.0
    assert record["overlap_tolerance"] == 1e-5 and record["placement_iterations"] > 0


@pytest.mark.parametrize("placement", ["compress", "random"])
def test_a_quenched_start_has_exactly_zero_kinetic_energy(placement):
    scene = _scene(mu=0.3, placement=placement, kinetic="quenched")
    sink = simulate(scene, progress=False)
    assert sink.meta["preparation"]["kinetic"] == "quenched"
    assert sink.meta["preparation"]["ek"] == 0.0
    first = sink.rows[0]  # the frictional run's first row, before its first step
    assert first["ek"] == 0.0 and first["er"] == 0.0
    assert np.all(sink.frames[0]["v"] == 0.0) and np.all(sink.frames[0]["omega"] == 0.0)
    st = prepare_random(scene)
    assert np.all(st.v == 0.0) and (st.w is None or np.all(st.w == 0.0))


def test_a_relaxed_start_stops_at_its_kinetic_energy_threshold():
    record = {}
    st = prepare_random(_scene(n=100, kinetic="relaxed", relax_until={"ek": 1e-7}),
                        record=record)
    relax = record["relax"]
    assert relax["reached"] and relax["until"] == {"ek": 1e-7}
    assert relax["value"] <= 1e-7 < relax["previous_value"]
    assert relax["steps"] % RELAX_CHECK_STEPS == 0 and relax["steps"] > 0
    sim = Simulation(_scene(n=100), st)
    assert sim.observe(0.0, 0)["ek"] / 100 == pytest.approx(relax["value"], rel=1e-12)


def test_a_relaxed_start_above_jamming_stops_at_its_energy_ratio():
    record = {}
    prepare_random(_scene(n=120, phi=0.68, kinetic="relaxed", relax_until={"ek_ep": 1e-2}),
                   record=record)
    relax = record["relax"]
    assert relax["reached"]
    assert relax["value"] <= 1e-2 < relax["previous_value"]
    assert record["ek_ep"] == pytest.approx(relax["value"], rel=1e-12)


def test_a_relaxed_start_that_cannot_reach_its_ratio_stops_at_the_longest_time():
    # below jamming the cooling gas loses E_p faster than E_k: E_k/E_p grows
    record = {}
    prepare_random(_scene(n=100, kinetic="relaxed", relax_until={"ek_ep": 1e-3},
                          relax_max_duration=15.0), record=record)
    relax = record["relax"]
    assert not relax["reached"] and relax["value"] > 1e-3
    dt = Simulation(_scene(n=100), prepare_random(_scene(n=100))).dt
    assert relax["steps"] == round(15.0 / dt) and relax["time"] == pytest.approx(15.0, abs=dt)


def test_a_relaxed_start_for_a_duration_is_the_hold_time():
    relaxed = prepare_random(_scene(kinetic="relaxed", relax_until={"duration": 4.0}))
    held = prepare_random(_scene(relax=4.0))
    assert np.array_equal(relaxed.x, held.x) and np.array_equal(relaxed.v, held.v)


def test_a_relaxation_stopped_at_a_checkpoint_resumes_bit_for_bit(tmp_path):
    from packings.dem.run import Checkpointer
    from packings.dem.state import state_from_checkpoint
    from packings.io import read_checkpoint

    scene = _scene(n=100, kinetic="relaxed", relax_until={"ek": 1e-6})
    ref_record = {}
    ref = prepare_random(scene, record=ref_record)

    class StopAt:
        def __init__(self, step):
            self.step, self.saver = step, None

        @property
        def requested(self):
            return self.saver.sim.state.step >= self.step

    stop = StopAt(ref.step - 2 * ref_record["relax"]["steps"] // 3)
    stop.saver = Checkpointer(None, None, tmp_path / "c.ckpt", 1e9, "d", stop)
    with pytest.raises(Interrupted, match="relaxing"):
        prepare_random(scene, checkpoint=stop.saver)
    saved, position, _, _ = read_checkpoint(tmp_path / "c.ckpt")
    assert position["stage"] == 1 and position["done"] > 0  # inside the relaxation
    record = {}
    got = prepare_random(scene, resume=(state_from_checkpoint(saved), position), record=record)
    assert np.array_equal(got.x, ref.x) and np.array_equal(got.v, ref.v)
    assert got.step == ref.step and record["resumed"]
    assert record["relax"]["steps"] == ref_record["relax"]["steps"]


def test_the_run_file_records_the_preparation(tmp_path):
    from packings.io import read_meta

    (tmp_path / "s.yaml").write_text(yaml.safe_dump({
        "particles": {"count": 100, "seed": 2},
        "initial": {"phi": 0.5, "placement": "random", "kinetic": "quenched"},
        "protocol": [{"strain_rate": 1e-3, "until": {"steps": 10}}]}))
    simulate(tmp_path / "s.yaml", tmp_path / "run.h5", progress=False)
    prep = json.loads(read_meta(tmp_path / "run.h5")["preparation"])
    assert prep["placement"] == "random" and prep["kinetic"] == "quenched"
    assert prep["placement_max_overlap"] <= 1e-6 and prep["ek"] == 0.0


@pytest.mark.parametrize("init, where, match", [
    ({"placement": "rsa"}, "load", r"initial.placement.*'rsa'.*compress, random"),
    ({"kinetic": "rest"}, "load", r"initial.kinetic.*'rest'.*as_compressed, quenched, relaxed"),
    ({"kinetic": "relaxed", "relax_until": {"ek": 1.0, "duration": 2.0}}, "load",
     r"initial.relax_until.*exactly one of duration, ek, ek_ep"),
    ({"kinetic": "relaxed", "relax_until": {"ek": -1.0}}, "load", r"relax_until.ek.*> 0"),
    ({"placement": "random", "overlap_tolerance": 0.1}, "load",
     r"initial.overlap_tolerance.*0.1.*<= 0.01"),
    ({"kinetic": "relaxed"}, "run", r"initial.kinetic.*relaxed.*needs 'initial.relax_until'"),
    ({"relax_until": {"ek": 1e-9}}, "run",
     r"initial.relax_until.*kinetic: relaxed.*'as_compressed'"),
    ({"kinetic": "quenched", "relax_max_duration": 5.0}, "run",
     r"initial.relax_max_duration.*kinetic: relaxed.*'quenched'"),
    ({"overlap_tolerance": 1e-4}, "run", r"initial.overlap_tolerance.*placement: random.*compress"),
    ({"kinetic": "relaxed", "relax_until": {"duration": 3.0}, "relax_max_duration": 5.0}, "run",
     r"initial.relax_max_duration.*relax_until.duration leave it out"),
])
def test_bad_preparation_keys_are_refused_by_name(init, where, match):
    if where == "load":
        with pytest.raises(ConfigError, match=match):
            _scene(**init)
        return
    scene = _scene(**init)
    with pytest.raises(ConfigError, match=match):
        initial_state(scene)


def test_preparation_keys_are_refused_for_a_file_start(tmp_path):
    (tmp_path / "p.csv").write_text("x,y,z,d\n1.0,1.0,1.0,1.0\n3.0,3.0,3.0,1.0\n")
    scene = load_scene({"box": {"length": 6.0},
                        "initial": {"file": str(tmp_path / "p.csv"), "kinetic": "quenched"},
                        "protocol": [{"strain_rate": 0.0, "until": {"steps": 1}}]})
    with pytest.raises(ConfigError, match=r"initial.kinetic.*random start.*initial.file"):
        initial_state(scene)


def test_the_initial_rule_passes_the_presets_preparation():
    import packings.workflow as wf
    from packings.config import validate

    cfg = validate({}, "workflow/schemas/config.schema.yaml")
    init = wf.initial_scene(cfg)["initial"]
    assert init == {"phi": 0.5, "phi_start": 0.3, "strain_rate": 1e-3, "placement": "random",
                    "kinetic": "quenched", "overlap_tolerance": 1e-6}
    cfg["preparation"].update(placement="compress", kinetic="as_compressed")
    assert "overlap_tolerance" not in wf.initial_scene(cfg)["initial"]
    cfg["preparation"].update(placement="random", kinetic="relaxed")
    init = wf.initial_scene(cfg)["initial"]
    assert init["overlap_tolerance"] == 1e-6 and init["relax_until"] == {"ek": 1e-10}
    assert init["relax_max_duration"] == 1e4
    load_scene(wf.initial_scene(cfg))  # a valid scene
