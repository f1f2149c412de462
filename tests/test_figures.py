"""Figures and Table 1 from small synthetic analysis tables (fast)."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")

import matplotlib.image as mpimg  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402
import pytest  # noqa: E402

from packings import figures  # noqa: E402
from packings.figures import style  # noqa: E402

MUS = [0.0, 1e-4, 0.1]
RATE = 1e-6
EXTRA = 1e-5
CONFIG = {
    "preset": "synthetic",
    "mu": MUS,
    "loading": {"p_z": 0.022, "strain_rate": 1e-5},
    "zoom": {"dp": 0.004, "strain_rate": RATE, "extra_rates": [EXTRA, 1e-4]},
}


def _series(rng, n, phi0, phi1, p0, p1, mu):
    phi = np.linspace(phi0, phi1, n)
    p = np.linspace(p0, p1, n) + 1e-4 * rng.standard_normal(n)
    ep = np.maximum(p, 0) * 10
    ek = ep * 10 ** (-9 + rng.standard_normal(n))
    ek[n // 2] *= 1e3  # one event
    ep[0] = 0.0
    ek_ep = np.where(ep > 0, ek / np.where(ep > 0, ep, 1), 0.0)
    return pd.DataFrame({
        "t": np.arange(n, dtype=float), "strain": np.linspace(0, 0.01, n), "phi": phi, "p": p,
        "p_contact": p, "p_kinetic": 0 * p, "ek": ek, "er": ek / 10, "ep_n": ep, "ep_t": 0 * ep,
        "ep": ep, "ea": ep * 3e-8, "c": 6 + 10 * (phi - 0.6), "c_star": 6 + 10 * (phi - 0.6),
        "rattler_fraction": 0.02, "p_slide": (0.1 + 0.05 * rng.random(n)) if mu > 0 else 0.0,
        "stage": "load", "n_contacts": 600, "ek_ep": ek_ep,
    })


def _measures(rng, n, mu, phi, p):
    rows = []
    nets = ["normal"] + (["tangential"] if mu > 0 else [])
    for k in range(n):
        for net in nets:
            for dim in (0, 1):
                ng = int(rng.integers(20, 80))
                tp = float(rng.random() * 10)
                rows.append({"frame": k, "network": net, "dim": dim, "n_generators": ng,
                             "total_persistence": tp, "mean_lifespan": tp / ng,
                             "n_generators_per_particle": ng / 250,
                             "total_persistence_per_particle": tp / 250, "mu": mu,
                             "p": p[k], "phi": phi[k], "step": 100 * k})
    return pd.DataFrame(rows)


def fabricate(root, *, empty: bool = False) -> dict[str, list[str]]:
    """Plausible analysis tables for MUS (and the extra rates of mu = 0.1). With `empty`, all
    files exist but hold no rows (header only, or zero bytes)."""
    rng = np.random.default_rng(1)
    root.mkdir(parents=True, exist_ok=True)
    inputs: dict[str, list[str]] = {k: [] for k in figures.INPUT_KEYS}

    def write(key, name, df):
        path = root / name
        if empty:
            path.write_text("" if key in ("zoom_events", "load_series") else
                            ",".join(df.columns) + "\n")
        else:
            df.to_csv(path, index=False)
        inputs.setdefault(key, []).append(str(path))

    for mu in MUS:
        lab = f"{mu:g}"
        load = _series(rng, 120, 0.55, 0.75, -0.002, 0.06, mu)
        write("load_series", f"load_mu{lab}_series.csv", load)
        nf = 12
        write("load_measures", f"load_mu{lab}_measures.csv",
              _measures(rng, nf, mu, np.linspace(0.6, 0.75, nf), np.linspace(0, 0.06, nf)))
        rates = [RATE] + ([EXTRA] if mu == 0.1 else [])
        for rate in rates:
            tag = f"zoom_mu{lab}_rate{rate:g}"
            zs = _series(rng, 200, 0.70, 0.705, 0.022, 0.026, mu)
            write("zoom_series", f"{tag}_series.csv", zs)
            nfr = 20
            idx = np.linspace(0, 199, nfr).astype(int)
            fr = zs.iloc[idx][["t", "strain", "phi", "p", "ek_ep", "c", "p_slide"]].copy()
            fr.insert(0, "frame", np.arange(nfr))
            fr["step"] = 10 * idx
            fr["ea_ep"] = 3e-8
            fr["fn_mean"] = 0.01
            fr["ft_mean"] = 0.001 * mu
            fr["gained"] = rng.integers(0, 10, nfr)
            fr["lost"] = rng.integers(0, 10, nfr)
            fr.loc[fr.index[10], "lost"] = 150
            fr["n_contacts"] = 800
            write("zoom_frames", f"{tag}_frames.csv", fr)
            drows = []
            for k in range(1, nfr):
                for net in ["normal"] + (["tangential"] if mu > 0 else []):
                    for dim in (0, 1):
                        drows.append({"frame_a": k - 1, "frame_b": k, "network": net,
                                      "dim": dim, "w2": 10 ** rng.normal(-2, 0.5),
                                      "bottleneck": 1e-3, "mu": mu, "p": fr["p"].iloc[k],
                                      "phi": fr["phi"].iloc[k], "step": fr["step"].iloc[k]})
            write("zoom_distances", f"{tag}_distances.csv", pd.DataFrame(drows))
            write("zoom_measures", f"{tag}_measures.csv",
                  _measures(rng, nfr, mu, fr["phi"].to_numpy(), fr["p"].to_numpy()))
            write("zoom_events", f"{tag}_events.csv", pd.DataFrame(
                {"start": [95], "peak": [100], "end": [104], "p_peak": [zs["p"].iloc[100]],
                 "ratio_peak": [zs["ek_ep"].iloc[100]], "jump": [1e3], "undershoot": [True]}))

    wrows = []
    for mu in MUS:
        qs = ["F_n", "W2b0_n", "W2b1_n", "TP0_n", "TP1_n", "NG0_n", "NG1_n", "L0_n", "L1_n"]
        if mu > 0:
            qs += ["F_t/mu", "W2b0_t", "W2b1_t", "TP0_t", "TP1_t", "NG0_t", "NG1_t", "L0_t",
                   "L1_t"]
        for q in qs:
            m = float(rng.random() + 0.5)
            wrows.append({"mu": mu, "quantity": q, "mean": m, "std": 0.1 * m, "n": 20,
                          "scaled_mean": m * 1.2, "scaled_std": 0.12 * m})
    write("window", "window_averages.csv", pd.DataFrame(wrows))

    ref = {0.0: (0.652, 0.707, 77e-10, 7.72), 1e-4: (0.650, 0.706, 20e-10, 7.71),
           0.1: (0.614, 0.672, 1.6e-10, 6.78)}
    trows = []
    for mu in MUS:
        rj, rz, re_, rc = ref[mu]
        pj, pz, c = rj + 0.01, rz + 0.012, rc - 0.1
        trows.append({"mu": mu, "phi_j": pj, "phi_pz": pz, "ek_ep_pz": 3e-9, "c_pz": c,
                      "ref_phi_j": rj, "ref_phi_pz": rz, "ref_ek_ep_pz": re_, "ref_c_pz": rc,
                      "d_phi_j": pj - rj, "d_phi_pz": pz - rz, "d_c_pz": c - rc,
                      "phi_pz_minus_phi_j": pz - pj, "ref_phi_pz_minus_phi_j": rz - rj,
                      "ek_ep_pz_rate_scaled": 3e-13})
    write("table1", "table1.csv", pd.DataFrame(trows))

    n = 250
    pts = pd.DataFrame({"x": rng.random(n), "y": rng.random(n), "z": rng.random(n),
                        "d": 1.0, "gained": rng.random(n) < 0.05, "lost": rng.random(n) < 0.2})
    path = root / "event_particles.csv"
    with open(path, "w") as fh:
        fh.write("# frames 9 10\n")
        (pts.iloc[0:0] if empty else pts).to_csv(fh, index=False)
    inputs["event_particles"].append(str(path))
    return inputs


def _inputs_for(name, inputs):
    spec = figures.FIGURES[name]
    return {k: inputs[k] for k in spec["needs"] + spec["optional"]}


def _check_outputs(name, outs):
    for o in outs:
        assert o.exists() and o.stat().st_size > 0, o
    if figures.FIGURES[name]["formats"] == ("pdf", "png"):
        assert outs[0].read_bytes()[:4] == b"%PDF"
        img = mpimg.imread(outs[1])
        assert img.ndim == 3 and img.shape[2] in (3, 4)
        assert img.shape[0] >= 300 and img.shape[1] >= 450  # >= ~3x2 in at 150 dpi
        assert img.shape[1] >= img.shape[0]  # landscape layout


@pytest.fixture(scope="module")
def tables(tmp_path_factory):
    root = tmp_path_factory.mktemp("analysis")
    return fabricate(root / "full"), fabricate(root / "empty", empty=True), root


@pytest.mark.parametrize("case", ["full", "empty"])
def test_every_artefact(tables, case):
    full, empty, root = tables
    inputs = full if case == "full" else empty
    out = root / f"out_{case}"
    for name, spec in figures.FIGURES.items():
        outs = [out / f"{name}.{ext}" for ext in spec["formats"]]
        figures.make(name, _inputs_for(name, inputs), [str(o) for o in outs], CONFIG)
        _check_outputs(name, outs)
    # one panel: 6 x 4 in at 150 dpi (no bbox_inches="tight")
    assert mpimg.imread(out / "fig04.png").shape[:2] == (4 * style.PNG_DPI, 6 * style.PNG_DPI)
    if case == "full":
        md = (out / "table1.md").read_text()
        for mu in ("| 0 |", "| 1e-4 |", "| 0.1 |"):
            assert mu in md
        csv = pd.read_csv(out / "table1.csv")
        assert sorted(csv["mu"]) == sorted(MUS)
    else:
        assert "No Table 1 data" in (out / "table1.md").read_text()


def test_missing_mu_and_no_files(tmp_path):
    """Only mu = 0 present, or no files at all: notes instead of crashes."""
    only0 = fabricate(tmp_path / "a")
    keep = {k: [p for p in v if "mu0_" in p or "mu" not in p.rsplit("/", 1)[-1]]
            for k, v in only0.items()}
    nothing = {k: [] for k in figures.INPUT_KEYS}
    cases = [(keep, ("fig03", "fig07", "fig08", "fig12")), (nothing, ("fig05", "fig06",
                                                                    "fig09", "table1"))]
    for inputs, names in cases:
        for name in names:
            outs = [tmp_path / f"{name}.{e}" for e in figures.FIGURES[name]["formats"]]
            figures.make(name, _inputs_for(name, inputs), [str(o) for o in outs], CONFIG)
            _check_outputs(name, outs)


def test_unknown_and_missing_keys(tmp_path):
    with pytest.raises(KeyError):
        figures.make("fig99", {}, [str(tmp_path / "x.png")], CONFIG)
    with pytest.warns(UserWarning, match="load_series"):
        figures.make("fig02", {"unused": ["x.csv"]}, [str(tmp_path / "x.png")], CONFIG)
    assert (tmp_path / "x.png").stat().st_size > 0


def test_toy_example_w2():
    toy = figures.toy_example()
    assert f"{toy['w2']:.4f}" == "0.1225"
    assert toy["w2_matching"] == pytest.approx(toy["w2"], abs=1e-12)
    assert toy["bottleneck"] == pytest.approx(0.1, abs=1e-9)
    assert "0.1225" in figures.toy_annotation(toy)
    np.testing.assert_allclose(toy["a"], [[1.0, 0.0], [0.5, 0.3], [0.2, 0.1]])
    np.testing.assert_allclose(toy["b"], [[1.0, 0.0], [0.6, 0.3]])


def test_toy_matching_pairs_every_point_once():
    toy = figures.toy_example()
    # two off-diagonal pairs and one point of (a) sent to the diagonal
    assert len(toy["pairs"]) == 3
    cost = sum(float(np.sum((pa - pb) ** 2)) for pa, pb in toy["pairs"])
    assert np.sqrt(cost) == pytest.approx(toy["w2"], abs=1e-12)
    diagonal = [pb for _, pb in toy["pairs"] if pb[0] == pb[1]]
    np.testing.assert_allclose(diagonal, [[0.15, 0.15]])


def test_name_parsing_and_colours():
    from packings.figures import data

    assert data.parse_mu("a/zoom_mu0.0001_rate1e-06_series.csv") == 1e-4
    assert data.parse_rate("a/zoom_mu0.0001_rate1e-06_series.csv") == 1e-6
    assert data.parse_mu("load_mu1_series.csv") == 1.0
    assert style.mu_colour(0.0)[:3] == matplotlib.colors.to_rgb(style.MU0_COLOUR)
    assert style.mu_colour(0.1) != style.mu_colour(1.0)
