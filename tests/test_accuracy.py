"""The accuracy-cost study: tidy rows with errors against the finest setting, and costs."""

import numpy as np
import pandas as pd
import pytest

from packings.workflow import accuracy as acc
from packings.workflow import study


def test_time_step_knob_rows_and_second_order_energy_error():
    df, info = acc.time_step_knob(n=60, seed=2, fractions=(0.04, 0.02, 0.01), duration=10.0,
                                  strain=5e-4)
    assert list(df.columns) == acc.COLUMNS
    energy = df[df["observable"] == "energy_error"]
    assert energy["setting"].tolist() == ["1/25", "1/50", "1/100"]
    assert np.all(np.diff(energy["value"].to_numpy()) < 0)  # finer is better
    assert all(1.5 < o < 2.6 for o in info["energy_error_orders"])
    finest = df[(df["setting"] == "1/100") & (df["observable"] == "p")]
    assert finest["error"].iloc[0] == 0.0
    assert (df["wall_s"] > 0).all() and (df["particle_steps"] > 0).all()


def test_distance_tolerance_knob_exact_and_approximate():
    from packings.topology import diagrams
    from packings.topology.synthetic import perturb_network, random_contact_network

    i, j, w, _ = random_contact_network(600, seed=1)
    i2, j2, w2 = perturb_network(i, j, w, seed=2)
    pairs = [(diagrams(i, j, w)[1], diagrams(i2, j2, w2)[1])]
    df, _ = acc.distance_tolerance_knob(pairs, rtols=(0.0, 1e-2))
    exact = df[df["setting"] == "exact"]["error"].iloc[0]
    approx = df[df["setting"] == "rtol=0.01"]["error"].iloc[0]
    assert exact < 1e-9 and approx <= 0.5e-2 + 1e-12


def test_cost_model_table_reads_benchmark_files(tmp_path):
    from test_cost import _preset

    cfg = _preset("smoke")
    (tmp_path / "load_mu0.1.tsv").write_text("s\th:m:s\tcpu_time\n12.0\t0:00:12\t10.0\n")
    table = study.cost_model_table(cfg, tmp_path)
    assert table["rule"].tolist() == ["load_mu0.1"]
    row = table.iloc[0]
    assert row["measured_cpu_s"] == 10.0 and row["predicted_over_cpu"] == pytest.approx(
        row["predicted_s"] / 10.0)
    assert isinstance(table, pd.DataFrame)


def test_preparation_knob_rows_against_table1_with_seed_spread_and_cost():
    df, info = acc.preparation_knob(n=60, seeds=(1, 2), mus=(0.1,), rate=1e-3,
                                    preparations=("compress+as_compressed", "random+quenched"))
    assert list(df.columns) == acc.COLUMNS and set(df["knob"]) == {"preparation"}
    case = df[df["setting"] == "random+quenched mu=0.1"].set_index("observable")
    # the reference is the paper: Table 1 at mu = 0.1 (E_k/E_p scaled from 1e-7 to the rate)
    assert case.loc["phi_pz", "reference"] == 0.672 and case.loc["c_pz", "reference"] == 6.78
    assert case.loc["ek_ep_pz", "reference"] == pytest.approx(1.6e-10 * (1e-3 / 1e-7) ** 2)
    assert case.loc["phi_pz", "error"] == pytest.approx(
        abs(case.loc["phi_pz", "value"] - 0.672))
    assert case.loc["phi_j_seed_std", "value"] >= 0.0
    start = df[df["setting"] == "random+quenched"].set_index("observable")
    assert start.loc["start_ek", "value"] == 0.0  # placed at rest and quenched
    assert (case["wall_s"] > start.loc["start_ek", "wall_s"]).all()  # preparation + loading
    assert (start["particle_steps"] == 0).all()  # no MD step: placed directly at phi0
    assert (case["particle_steps"] > 0).all()
    table = info["table"]
    assert len(table) == 2 and {"phi_pz", "phi_pz_seed_std", "ref_phi_pz"} <= set(table.columns)


def test_combine_draws_the_preparation_panel(tmp_path):
    import matplotlib

    matplotlib.use("Agg")
    from test_cost import _preset

    df, _ = acc.preparation_knob(n=60, seeds=(1,), mus=(0.0, 1.0), rate=1e-3,
                                 preparations=("compress+quenched", "random+quenched"))
    df.to_csv(tmp_path / "preparation.csv", index=False)
    (tmp_path / "cost.csv").write_text("rule,predicted_s,measured_wall_s,measured_cpu_s,"
                                       "predicted_over_cpu,predicted_over_wall\n")
    out = study.combine([str(tmp_path / "preparation.csv")], str(tmp_path / "cost.csv"),
                        str(tmp_path / "a.csv"), str(tmp_path / "a.pdf"),
                        str(tmp_path / "a.png"), _preset("default"))
    assert (tmp_path / "a.png").stat().st_size > 0
    assert set(out["setting"]) >= {"compress+quenched mu=0", "random+quenched mu=1"}


def test_run_knob_preparation_uses_the_presets_preparation_and_loading_rate(tmp_path):
    from test_cost import _preset

    cfg = _preset("smoke")
    cfg["accuracy"].update(preparation_n=40, preparation_seeds=[1], preparation_mu=[0.1],
                           preparations=["random+quenched"])
    cfg["loading"]["strain_rate"] = 1e-3  # preparation_rate null: the loading rate
    from packings.dem.runtime import limit_threads

    try:
        df = study.run_knob("preparation", cfg, [], str(tmp_path / "p.csv"))
    finally:
        limit_threads(None)  # the rule's cap is for its own process, not for pytest's
    assert (tmp_path / "p.csv").exists()
    assert set(df["setting"]) == {"random+quenched", "random+quenched mu=0.1"}
