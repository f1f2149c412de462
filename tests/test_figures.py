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


def _measures(rng, n, mu, phi, p, *, forces: bool = True, n_particles: int = 250):
    """A measures table; with `forces`, the force-scale columns of the loading branch
    (fn_mean, force_scale = fn_mean or mu * fn_mean, total_persistence_force)."""
    rows = []
    nets = ["normal"] + (["tangential"] if mu > 0 else [])
    for k in range(n):
        fn = 1e-3 * (1.0 + k)
        for net in nets:
            for dim in (0, 1):
                ng = int(rng.integers(20, 80))
                tp = float(rng.random() * 10)
                row = {"frame": k, "network": net, "dim": dim, "n_generators": ng,
                       "total_persistence": tp, "mean_lifespan": tp / ng,
                       "n_generators_per_particle": ng / n_particles,
                       "total_persistence_per_particle": tp / n_particles, "mu": mu,
                       "p": p[k], "phi": phi[k], "step": 100 * k}
                if forces:
                    scale = fn * (mu if net == "tangential" else 1.0)
                    row.update(fn_mean=fn, force_scale=scale,
                               total_persistence_force=tp * scale)
                rows.append(row)
    return pd.DataFrame(rows)


def _events(zs: pd.DataFrame) -> pd.DataFrame:
    """An events table: a start transient (rows 0-6) and one event peaking at row 100."""
    p, r = zs["p"].to_numpy(), zs["ek_ep"].to_numpy()
    rows = [("transient", 0, 2, 6), ("event", 95, 100, 104)]
    return pd.DataFrame([{
        "kind": kind, "start": a, "peak": k, "end": b, "p_start": p[a], "p_peak": p[k],
        "p_end": p[b], "strain_start": 0.0, "strain_peak": 0.0, "strain_end": 0.0,
        "ratio_peak": r[k], "base": 1e-9, "jump": r[k] / 1e-9, "undershoot": kind == "event",
        "undershoot_depth": 0.3 if kind == "event" else np.nan, "p_min": p[b],
        "strain_recovery": 1e-4} for kind, a, k, b in rows])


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
            write("zoom_events", f"{tag}_events.csv", _events(zs))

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
                        "d": 1.0, "gained": rng.random(n) < 0.05, "lost": rng.random(n) < 0.2,
                        "frame_a": 8, "frame_b": 12, "contacts_gained": 25,
                        "contacts_lost": 150})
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


# ------------------------------------------------------------------ colours, fits, layouts
PRESET_MUS = (0.0, 1e-4, 1e-3, 0.01, 0.1, 0.3, 0.5, 1.0)


def _lab(rgb) -> np.ndarray:
    """CIELAB (D65) of an sRGB colour."""
    c = np.asarray(matplotlib.colors.to_rgb(rgb), dtype=float)
    lin = np.where(c <= 0.04045, c / 12.92, ((c + 0.055) / 1.055) ** 2.4)
    m = np.array([[0.4124564, 0.3575761, 0.1804375], [0.2126729, 0.7151522, 0.0721750],
                  [0.0193339, 0.1191920, 0.9503041]])
    xyz = m @ lin / np.array([0.95047, 1.0, 1.08883])
    f = np.where(xyz > (6 / 29) ** 3, np.cbrt(xyz), xyz / (3 * (6 / 29) ** 2) + 4 / 29)
    return np.array([116 * f[1] - 16, 500 * (f[0] - f[1]), 200 * (f[1] - f[2])])


def _min_distances(colours) -> tuple[float, float]:
    """Smallest pairwise distance in RGB (0-1 cube) and in CIELAB (Delta E 1976)."""
    rgb = [np.asarray(matplotlib.colors.to_rgb(c)) for c in colours]
    lab = [_lab(c) for c in colours]
    pairs = [(i, j) for i in range(len(rgb)) for j in range(i + 1, len(rgb))]
    return (min(float(np.linalg.norm(rgb[i] - rgb[j])) for i, j in pairs),
            min(float(np.linalg.norm(lab[i] - lab[j])) for i, j in pairs))


def test_the_eight_preset_mu_have_clearly_different_colours():
    d_rgb, d_lab = _min_distances([style.mu_colour(m) for m in PRESET_MUS])
    # one viridis ramp over log10(mu) would leave 0.3 and 0.5 at 0.145 (RGB), 14 (Lab) apart
    assert d_rgb >= 0.2
    assert d_lab >= 25.0
    # the colour of a mu does not depend on which other mu are drawn
    assert style.mu_colour(0.3) == style.mu_colour(0.30000001)
    assert style.mu_colour(2.0) == style.mu_colour(1.0)  # beyond the ladder: end colour


def test_rate_colours_are_ordered_and_distinct():
    rates = [1e-4, 1e-5, 1e-6, 1e-7]
    cols = style.rate_colours(rates)
    assert sorted(cols) == sorted(rates)
    assert _min_distances(list(cols.values()))[0] >= 0.15
    lightness = [_lab(cols[r])[0] for r in sorted(rates)]
    assert lightness == sorted(lightness)  # slowest darkest
    assert len(style.rate_colours([1e-6])) == 1


@pytest.mark.parametrize("slope", [2.0, 1.5])
def test_baseline_fit_recovers_a_known_power_law(slope):
    from packings.figures import classical, data

    rng = np.random.default_rng(3)
    rates = np.array([1e-4, 1e-5, 1e-6, 1e-7])
    runs, truth = {}, {}
    for r in rates:
        truth[r] = 5e3 * r**slope
        quiet = truth[r] * 10 ** (0.05 * rng.standard_normal(600))
        quiet[rng.random(600) < 0.15] *= 10 ** rng.uniform(1, 4)  # events and their decay
        runs[r] = pd.DataFrame({"p": np.linspace(0.022, 0.026, 600), "ek_ep": quiet})
    base, fitted = classical.baseline_scaling(runs)
    assert fitted == pytest.approx(slope, abs=0.05)
    for r in rates:  # the spikes are events, left out of the base-line
        assert 0.9 * truth[r] < base[r] < 1.1 * truth[r]
    s, pref = data.loglog_fit(rates, [truth[r] for r in rates])
    assert s == pytest.approx(slope, rel=1e-9) and pref == pytest.approx(5e3, rel=1e-9)
    assert np.isnan(data.loglog_fit([1e-6], [1e-9])[0])


@pytest.fixture
def captured(monkeypatch):
    """Figures handed to style.save (written as usual, kept for inspection)."""
    figs = []
    real = style.save

    def keep(fig, outputs):
        real(fig, outputs)
        figs.append(fig)

    monkeypatch.setattr(style, "save", keep)
    return figs


def _legend_outside(fig, legend_ax) -> None:
    """The legend of `legend_ax` overlaps no axes of the figure and lies on the canvas."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    canvas = FigureCanvasAgg(fig)  # style.save closed the figure's pyplot canvas
    canvas.draw()
    r = canvas.get_renderer()
    leg = legend_ax.get_legend()
    assert leg is not None
    lb = leg.get_window_extent(r)
    for ax in fig.axes:
        assert not lb.overlaps(ax.get_window_extent(r)), ax
    fb = fig.bbox
    assert fb.x0 - 1 <= lb.x0 and lb.x1 <= fb.x1 + 1 and fb.y0 - 1 <= lb.y0 and lb.y1 <= fb.y1 + 1


def _legend_texts(ax) -> list[str]:
    leg = ax.get_legend()
    return [t.get_text() for t in leg.get_texts()] if leg is not None else []


def _line_of(ax, mu):
    rgba = matplotlib.colors.to_rgba(style.mu_colour(mu))
    hits = [ln for ln in ax.lines if matplotlib.colors.to_rgba(ln.get_color()) == rgba
            and ln.get_linestyle() == "-"]
    assert len(hits) == 1, (mu, len(hits))
    return hits[0]


def _load_measures(tmp_path, *, forces: bool):
    rng = np.random.default_rng(5)
    paths, tables = [], {}
    for mu in (0.0, 1e-3, 0.1):
        df = _measures(rng, 10, mu, np.linspace(0.6, 0.75, 10), np.linspace(0, 0.06, 10),
                       forces=forces, n_particles=400)
        if forces:
            df.loc[(df["frame"] == 0), "total_persistence_force"] = 0.0  # empty frame
        path = tmp_path / f"load_mu{mu:g}_measures.csv"
        df.to_csv(path, index=False)
        paths.append(str(path))
        tables[mu] = df
    return paths, tables


@pytest.mark.parametrize("name,dim", [("fig03", 0), ("fig13", 1)])
def test_tp_figures_plot_tp_of_the_forces_on_log_axes(tmp_path, captured, name, dim):
    paths, tables = _load_measures(tmp_path, forces=True)
    figures.make(name, {"load_measures": paths}, [str(tmp_path / f"{name}.png")], CONFIG)
    fig = captured[-1]
    ax_n, ax_t = fig.axes[:2]
    for ax, net, tag in ((ax_n, "normal", "n"), (ax_t, "tangential", "t")):
        assert ax.get_yscale() == "log"
        assert f"TP{dim}_{tag}/N" in ax.get_ylabel() and "(forces)" in ax.get_ylabel()
        g = tables[0.1]
        g = g[(g["network"] == net) & (g["dim"] == dim)].sort_values("frame")
        want = np.array(g["total_persistence_force"] / 400, dtype=float)
        want[want <= 0] = np.nan
        np.testing.assert_allclose(_line_of(ax, 0.1).get_ydata(), want, rtol=1e-9)
    # tangential TP of the forces carries the factor mu of its force scale
    g = tables[0.1]
    g = g[(g["network"] == "tangential") & (g["dim"] == dim) & (g["frame"] == 3)]
    scale = float(g["fn_mean"].iloc[0]) * 0.1
    assert _line_of(ax_t, 0.1).get_ydata()[3] == pytest.approx(
        float(g["total_persistence"].iloc[0]) * scale / 400)
    assert not any("force scale missing" in t for t in _legend_texts(ax_t))
    _legend_outside(fig, ax_t)


def test_tp_figure_without_force_scale_says_so(tmp_path, captured):
    paths, tables = _load_measures(tmp_path, forces=False)
    figures.make("fig03", {"load_measures": paths}, [str(tmp_path / "fig03.png")], CONFIG)
    fig = captured[-1]
    ax_n, ax_t = fig.axes[:2]
    assert "normalised" in ax_n.get_ylabel()
    assert any("force scale missing" in t for t in _legend_texts(ax_t))
    g = tables[1e-3]
    g = g[(g["network"] == "normal") & (g["dim"] == 0)].sort_values("frame")
    np.testing.assert_allclose(_line_of(ax_n, 1e-3).get_ydata(),
                               g["total_persistence_per_particle"].to_numpy())


def _zoom_inputs(tmp_path, *, kind: bool = True, rates=(RATE,), mus=(1e-4, 0.1)):
    rng = np.random.default_rng(7)
    out = {"zoom_series": [], "zoom_events": []}
    for mu in mus:
        for rate in rates:
            tag = f"zoom_mu{mu:g}_rate{rate:g}"
            zs = _series(rng, 200, 0.70, 0.705, 0.022, 0.026, mu)
            zs["ek_ep"] *= (rate / RATE) ** 2
            zs["ek"] = zs["ek_ep"] * zs["ep"]
            if mu == 1.0:
                zs["p_slide"] = np.where(np.arange(200) % 7 == 0, 0.0, 0.002)
            zs.to_csv(tmp_path / f"{tag}_series.csv", index=False)
            ev = _events(zs)
            if not kind:
                ev = ev.drop(columns="kind")
            ev.to_csv(tmp_path / f"{tag}_events.csv", index=False)
            out["zoom_series"].append(str(tmp_path / f"{tag}_series.csv"))
            out["zoom_events"].append(str(tmp_path / f"{tag}_events.csv"))
    return out


def test_fig04_marks_events_not_the_start_transient(tmp_path, captured):
    inputs = _zoom_inputs(tmp_path)
    figures.make("fig04", inputs, [str(tmp_path / "fig04.png")], CONFIG)
    fig = captured[-1]
    ax = fig.axes[0]
    marks = [ln for ln in ax.lines if ln.get_marker() == "v"]
    assert len(marks) == 2  # one per mu
    for mu, path in zip((1e-4, 0.1), inputs["zoom_events"], strict=True):
        ev = pd.read_csv(path)
        rgba = matplotlib.colors.to_rgba(style.mu_colour(mu))
        (ln,) = [m for m in marks if matplotlib.colors.to_rgba(m.get_color()) == rgba]
        np.testing.assert_allclose(ln.get_xdata(), ev.loc[ev["kind"] == "event", "p_peak"])
    ev = pd.read_csv(inputs["zoom_events"][1])
    tr = ev[ev["kind"] == "transient"].iloc[0]
    zs = pd.read_csv(inputs["zoom_series"][1])
    spans = [pa.get_bbox() for pa in ax.patches]
    assert any(b.x0 == pytest.approx(zs["p"].min()) and b.x1 == pytest.approx(tr["p_end"])
               for b in spans)
    texts = _legend_texts(ax)
    assert "start transient (excluded)" in texts and "event peak" in texts
    _legend_outside(fig, ax)


def test_fig04_without_kind_marks_every_row(tmp_path, captured):
    inputs = _zoom_inputs(tmp_path, kind=False, mus=(0.1,))
    figures.make("fig04", inputs, [str(tmp_path / "fig04.png")], CONFIG)
    ax = captured[-1].axes[0]
    (marks,) = [ln for ln in ax.lines if ln.get_marker() == "v"]
    assert len(marks.get_xdata()) == 2
    assert not ax.patches and "start transient (excluded)" not in _legend_texts(ax)


def test_fig05_states_contact_counts(tmp_path, captured):
    full = fabricate(tmp_path / "a")
    inputs = _inputs_for("fig05", full)
    figures.make("fig05", inputs, [str(tmp_path / "fig05.png")], CONFIG)
    fig = captured[-1]
    ax3 = next(a for a in fig.axes if a.name == "3d")
    title = ax3.get_legend().get_title().get_text()
    assert "25 contacts gained, 150 lost" in title and "A = frame 8, B = frame 12" in title
    ax = fig.axes[0]
    assert {"A", "B"} <= {t.get_text().strip() for t in ax.texts}
    # without the contact columns: particles counted, and the figure says so
    path = inputs["event_particles"][0]
    bare = pd.read_csv(path, comment="#").drop(columns=["contacts_gained", "contacts_lost"])
    bare.to_csv(path, index=False)
    figures.make("fig05", inputs, [str(tmp_path / "fig05b.png")], CONFIG)
    ax3 = next(a for a in captured[-1].axes if a.name == "3d")
    title = ax3.get_legend().get_title().get_text()
    n_gain = int(bare["gained"].sum())
    assert f"{n_gain} particles gain" in title and "contact counts not in the table" in title


def test_fig06_four_rates_and_the_base_line_slope(tmp_path, captured):
    rates = (1e-4, 1e-5, 1e-6, 1e-7)
    inputs = _zoom_inputs(tmp_path, rates=rates, mus=(0.1,))
    config = {**CONFIG, "zoom": {**CONFIG["zoom"], "extra_rates": [1e-4, 1e-5, 1e-7]}}
    figures.make("fig06", {"zoom_series": inputs["zoom_series"]},
                 [str(tmp_path / "fig06.png")], config)
    fig = captured[-1]
    ax, axb = fig.axes[:2]
    colours = [matplotlib.colors.to_rgba(ln.get_color()) for ln in ax.lines]
    assert len(colours) == 4 and len(set(colours)) == 4
    assert axb.get_xscale() == "log" and axb.get_yscale() == "log"
    texts = _legend_texts(axb)
    fit = [t for t in texts if "slope" in t]
    assert len(fit) == 1
    slope = float(fit[0].split("slope $")[1].split("$")[0])
    assert slope == pytest.approx(2.0, abs=0.1)  # the series scale as rate**2
    assert not any("not run" in t for t in texts)
    _legend_outside(fig, axb)


def test_fig07_log_axis_and_legend_outside(tmp_path, captured):
    inputs = _zoom_inputs(tmp_path, mus=(1e-4, 0.1, 1.0))
    figures.make("fig07", {"zoom_series": inputs["zoom_series"]},
                 [str(tmp_path / "fig07.png")], CONFIG)
    fig = captured[-1]
    ax = fig.axes[0]
    assert ax.get_yscale() == "log"
    y1 = _line_of(ax, 1.0).get_ydata()
    assert np.isnan(y1[0]) and y1[1] == pytest.approx(0.002)  # zeros left out, not clipped
    lo, _ = ax.get_ylim()
    assert lo < 0.002
    _legend_outside(fig, ax)


def test_fig02_legend_outside(tmp_path, captured):
    full = fabricate(tmp_path / "a")
    figures.make("fig02", _inputs_for("fig02", full), [str(tmp_path / "fig02.png")], CONFIG)
    fig = captured[-1]
    _legend_outside(fig, fig.axes[1])
