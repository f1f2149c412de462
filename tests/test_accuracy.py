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
