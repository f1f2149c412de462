# Classical measures and per-mu window averages from the DEM runs and their topology.


rule series_csv:
    """Time series of one run as CSV (with E_k/E_p)."""
    input:
        run=f"{RESULTS}/sim/{{run}}.h5",
    output:
        f"{RESULTS}/analysis/{{run}}_series.csv",
    log:
        f"{RESULTS}/logs/series_{{run}}.log",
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
        run=f"{RESULTS}/sim/zoom_mu{{mu}}_rate{{rate}}.h5",
    output:
        frames=f"{RESULTS}/analysis/zoom_mu{{mu}}_rate{{rate}}_frames.csv",
        events=f"{RESULTS}/analysis/zoom_mu{{mu}}_rate{{rate}}_events.csv",
        summary=f"{RESULTS}/analysis/zoom_mu{{mu}}_rate{{rate}}_event_summary.csv",
    log:
        f"{RESULTS}/logs/zoom_frames_mu{{mu}}_rate{{rate}}.log",
    params:
        kind="frames",
        events=config["events"],
    script:
        "../scripts/analysis.py"


rule window_averages:
    """Pressure-window averages per mu at the zoom rate (Figs 10-12, 14-18)."""
    input:
        frames=expand(f"{RESULTS}/analysis/zoom_mu{{mu}}_rate{ZOOM_RATE}_frames.csv", mu=MUS),
        measures=expand(f"{RESULTS}/analysis/zoom_mu{{mu}}_rate{ZOOM_RATE}_measures.csv", mu=MUS),
        distances=expand(
            f"{RESULTS}/analysis/zoom_mu{{mu}}_rate{ZOOM_RATE}_distances.csv", mu=MUS
        ),
    output:
        f"{RESULTS}/analysis/window_averages.csv",
    log:
        f"{RESULTS}/logs/window_averages.log",
    localrule: True
    params:
        kind="window",
        mus=MUS,
        n=N_PARTICLES,
    script:
        "../scripts/analysis.py"


rule table1_data:
    """Table 1: phi_j, phi(p_z), E_k/E_p(p_z), C(p_z) per mu, with the paper's values."""
    input:
        series=expand(f"{RESULTS}/analysis/load_mu{{mu}}_series.csv", mu=MUS),
        runs=expand(f"{RESULTS}/sim/load_mu{{mu}}.h5", mu=MUS),
    output:
        f"{RESULTS}/analysis/table1.csv",
    log:
        f"{RESULTS}/logs/table1_data.log",
    localrule: True
    params:
        kind="table1",
        mus=MUS,
        n=N_PARTICLES,
        loading_rate=config["loading"]["strain_rate"],
    script:
        "../scripts/analysis.py"


rule event_particles:
    """Particles gaining / losing contacts from before to after the largest event of mu = 0.1,
    its decay included (Fig. 5b)."""
    input:
        run=f"{RESULTS}/sim/zoom_mu0.1_rate{ZOOM_RATE}.h5",
        frames=f"{RESULTS}/analysis/zoom_mu0.1_rate{ZOOM_RATE}_frames.csv",
        events=f"{RESULTS}/analysis/zoom_mu0.1_rate{ZOOM_RATE}_events.csv",
    output:
        f"{RESULTS}/analysis/event_particles.csv",
    log:
        f"{RESULTS}/logs/event_particles.log",
    localrule: True
    params:
        kind="event_particles",
    script:
        "../scripts/analysis.py"
