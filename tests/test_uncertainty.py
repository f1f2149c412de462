"""The uncertainty of a window mean: batch means of correlated frames and the seed-to-seed
error cover the truth as often as a 95 % interval should (90-98 % of trials), where the
frame-to-frame standard deviation over sqrt(n) does not."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from packings.analysis.ensemble import window_ensemble
from packings.analysis.uncertainty import batch_means, decision_sigma, seed_error
from packings.analysis.window import window_averages

TRIALS = 2000


def _ar1(rng, n: int, rho: float, trials: int = TRIALS, mean: float = 0.0) -> np.ndarray:
    """AR(1) series of unit variance around `mean`, started in their stationary state."""
    x = np.empty((trials, n))
    x[:, 0] = rng.standard_normal(trials)
    kick = np.sqrt(1 - rho ** 2) * rng.standard_normal((trials, n))
    for i in range(1, n):
        x[:, i] = rho * x[:, i - 1] + kick[:, i]
    return x + mean


def _coverage(series: np.ndarray, truth: float, error) -> float:
    hits = []
    for row in series:
        e = error(row)
        hits.append(abs(e.mean - truth) <= 2 * e.sigma)
    return float(np.mean(hits))


@pytest.mark.parametrize("rho", [0.0, 0.5, 0.8])
def test_batch_means_cover_the_mean_of_correlated_frames(rho):
    """200 frames (a default window has ~190), lag-1 correlation up to 0.8 (an integrated
    correlation time of 4.5 frames)."""
    series = _ar1(np.random.default_rng(11), 200, rho, mean=3.0)
    assert 0.90 <= _coverage(series, 3.0, batch_means) <= 0.98


def test_frame_noise_over_sqrt_n_would_not_cover_them():
    series = _ar1(np.random.default_rng(12), 200, 0.8, mean=3.0)
    naive = np.mean([abs(r.mean() - 3.0) <= 2 * r.std(ddof=1) / np.sqrt(r.size) for r in series])
    assert naive < 0.6  # the reason for batch means


@pytest.mark.parametrize("k", [3, 5])
def test_seed_errors_cover_the_ensemble_mean(k):
    """k realisations whose window means scatter by a seed-to-seed spread."""
    rng = np.random.default_rng(13 + k)
    means = 1.0 + 0.05 * rng.standard_normal((TRIALS, k))
    assert 0.90 <= _coverage(means, 1.0, seed_error) <= 0.98


def test_too_few_values_give_no_error():
    assert np.isnan(batch_means(np.ones(10)).se)
    assert np.isnan(seed_error([1.0, 1.1]).se)  # two realisations: no seed error
    assert np.isnan(decision_sigma(0.1, 0))
    assert decision_sigma(1.0, 1e9) == pytest.approx(0.98, abs=0.01)  # the normal 1.96 / 2


def test_window_averages_carry_the_batch_means_error():
    rng = np.random.default_rng(3)
    n = 160
    frames = pd.DataFrame({"fn_mean": 1 + 0.01 * _ar1(rng, n, 0.5, 1)[0],
                           "ft_mean": 0.05 + 0.001 * rng.standard_normal(n)})
    measures = pd.DataFrame({"network": "normal", "dim": 0, "total_persistence": 50.0,
                             "n_generators": 150 + rng.integers(0, 5, n),
                             "mean_lifespan": 0.4})
    distances = pd.DataFrame({"network": "normal", "dim": 0,
                              "w2": 0.01 * np.exp(0.3 * rng.standard_normal(n - 1))})
    w = window_averages(frames, measures, distances, 0.1, 6.6, 1000).set_index("quantity")
    for q in ("F_n", "F_t/mu", "W2b0_n", "NG0_n", "TP0_n", "L0_n"):
        assert w.loc[q, "se_dof"] == 7
        expect = batch_means(frames["fn_mean"]).se if q == "F_n" else None
        if expect is not None:
            assert w.loc[q, "se"] == pytest.approx(expect)
        assert w.loc[q, "se"] >= 0
    assert w.loc["F_n", "scaled_se"] == pytest.approx(w.loc["F_n", "se"] * 6.6 / 6.0)
    # over realisations: the batch errors pooled, the seed spread beside them
    per_seed = {s: window_averages(frames.assign(fn_mean=frames["fn_mean"] * (1 + 0.02 * s)),
                                   measures, distances, 0.1, 6.6, 1000) for s in (1, 2, 3)}
    ens = window_ensemble(per_seed).set_index("quantity")
    assert ens.loc["F_n", "se"] == pytest.approx(w.loc["F_n", "se"] * np.sqrt(3) / 3, rel=0.05)
    assert ens.loc["F_n", "se_dof"] == 21 and ens.loc["F_n", "n_realisations"] == 3
    assert ens.loc["F_n", "sd_seeds"] > 0
