# Classical measures and per-mu window averages from the DEM runs and their topology: per
# realisation (results/<preset>/seed<S>/analysis/), then over the realisations
# (results/<preset>/analysis/: means and seed-to-seed spreads, event counts).


rule series_csv:
    """Time series of one run as CSV (with E_k/E_p)."""
    input:
        run=f"{REAL}/sim/{{run}}.h5",
    output:
        f"{REAL}/analysis/{{run}}_series.csv",
    log:
        f"{REAL}/logs/series_{{run}}.log",
    wildcard_constraints:
        run=r"(load|zoom)_mu[^/]+",
    localrule: True
    params:
        kind="series",
    script:
        "../scripts/analysis.py"


rule zoom_frames:
    """Per-frame table of a zoom run (forces, gained/lost contacts) and its events."""
    input:
        run=f"{REAL}/sim/zoom_mu{{mu}}_rate{{rate}}.h5",
    output:
        frames=f"{REAL}/analysis/zoom_mu{{mu}}_rate{{rate}}_frames.csv",
        events=f"{REAL}/analysis/zoom_mu{{mu}}_rate{{rate}}_events.csv",
        summary=f"{REAL}/analysis/zoom_mu{{mu}}_rate{{rate}}_event_summary.csv",
    log:
        f"{REAL}/logs/zoom_frames_mu{{mu}}_rate{{rate}}.log",
    params:
        kind="frames",
        events=config["events"],
    script:
        "../scripts/analysis.py"


rule window_averages_realisation:
    """Pressure-window averages per mu at the zoom rate of one realisation."""
    input:
        frames=expand(f"{REAL}/analysis/zoom_mu{{mu}}_rate{ZOOM_RATE}_frames.csv", mu=MUS,
                      allow_missing=True),
        measures=expand(f"{REAL}/analysis/zoom_mu{{mu}}_rate{ZOOM_RATE}_measures.csv", mu=MUS,
                        allow_missing=True),
        distances=expand(f"{REAL}/analysis/zoom_mu{{mu}}_rate{ZOOM_RATE}_distances.csv",
                         mu=MUS, allow_missing=True),
    output:
        f"{REAL}/analysis/window_averages.csv",
    log:
        f"{REAL}/logs/window_averages.log",
    localrule: True
    params:
        kind="window",
        mus=MUS,
        n=N_PARTICLES,
    script:
        "../scripts/analysis.py"


rule window_averages:
    """Pressure-window averages per mu over the realisations (Figs 10-12, 14-18)."""
    input:
        expand(f"{REAL}/analysis/window_averages.csv", seed=SEEDS),
    output:
        f"{RESULTS}/analysis/window_averages.csv",
    log:
        f"{RESULTS}/logs/window_averages.log",
    localrule: True
    params:
        kind="window_ensemble",
        seeds=SEEDS,
    script:
        "../scripts/analysis.py"


rule table1_realisation:
    """Table 1 of one realisation: phi_j, phi(p_z), E_k/E_p(p_z), C(p_z) per mu."""
    input:
        series=expand(f"{REAL}/analysis/load_mu{{mu}}_series.csv", mu=MUS, allow_missing=True),
        runs=expand(f"{REAL}/sim/load_mu{{mu}}.h5", mu=MUS, allow_missing=True),
    output:
        f"{REAL}/analysis/table1.csv",
    log:
        f"{REAL}/logs/table1_data.log",
    localrule: True
    params:
        kind="table1",
        mus=MUS,
        n=N_PARTICLES,
        loading_rate=config["loading"]["strain_rate"],
    script:
        "../scripts/analysis.py"


rule table1_data:
    """Table 1 over the realisations: mean and seed-to-seed sd per mu, with the paper's
    values."""
    input:
        expand(f"{REAL}/analysis/table1.csv", seed=SEEDS),
    output:
        f"{RESULTS}/analysis/table1.csv",
    log:
        f"{RESULTS}/logs/table1_data.log",
    localrule: True
    params:
        kind="table1_ensemble",
        seeds=SEEDS,
    script:
        "../scripts/analysis.py"


rule event_counts:
    """Events and undershoots of every zoom window, per realisation and summed over them."""
    input:
        summaries=[f"{RESULTS}/seed{s}/analysis/zoom_mu{m}_rate{r}_event_summary.csv"
                   for s, m, r in SEED_ZOOM_RUNS],
        series=[f"{RESULTS}/seed{s}/analysis/zoom_mu{m}_rate{r}_series.csv"
                for s, m, r in SEED_ZOOM_RUNS],
    output:
        f"{RESULTS}/analysis/event_counts.csv",
    log:
        f"{RESULTS}/logs/event_counts.log",
    localrule: True
    params:
        kind="event_counts",
        runs=[(s, float(m), float(r)) for s, m, r in SEED_ZOOM_RUNS],
    script:
        "../scripts/analysis.py"


rule event_particles:
    """Particles gaining / losing contacts from before to after the largest event of mu = 0.1,
    its decay included (Fig. 5b)."""
    input:
        run=f"{REAL}/sim/zoom_mu0.1_rate{ZOOM_RATE}.h5",
        frames=f"{REAL}/analysis/zoom_mu0.1_rate{ZOOM_RATE}_frames.csv",
        events=f"{REAL}/analysis/zoom_mu0.1_rate{ZOOM_RATE}_events.csv",
    output:
        f"{REAL}/analysis/event_particles.csv",
    log:
        f"{REAL}/logs/event_particles.log",
    localrule: True
    params:
        kind="event_particles",
    script:
        "../scripts/analysis.py"
