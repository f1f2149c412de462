# The paper's checkable statements (Sections 3-5 and the appendices), one entry per claim:
#   id, section, figures (the artefacts that show it), statement, paper (the paper's value),
#   quantity: {kind: a function of packings.analysis.claims.QUANTITIES, its parameters...,
#              text: what it measures, where the kind does not write it itself},
#   criterion: {name: a function of packings.analysis.claims.CRITERIA, its parameters...,
#               note: what it is applied to},
#   needs: what the paper had that a run may lack (keys of the cost notes).
# Each number is written once: criterion texts are generated from their parameters, and a
# paper value may name them ({target} ...).
paper_ek_ea: &paper_ek_ea [[0.0, 0.034], [1.0, 0.029]]  # Fig. 4's base-lines E_k/E_a
load: &load [loading_rate, size]
frames: &frames [loading_rate, size, frames]

claims:
- id: T1a
  section: "3.1"
  figures: [table1, fig02]
  statement: The jamming fraction φ_j falls as μ grows.
  paper: 0.652 (μ = 0) … 0.582 (μ = 1)
  quantity: {kind: table1_column, column: phi_j, sigma: phi_j_fit,
             text: "φ_j per μ (power-law fit of p(φ), table1.csv); σ = half the spread of the fits over their lower ends"}
  criterion: {name: falls_with_mu}
  needs: *load
- id: T1b
  section: "3.1"
  figures: [table1, fig02]
  statement: The coordination number C(p_z) falls as μ grows.
  paper: 7.72 (μ = 0) … 5.90 (μ = 1)
  quantity: {kind: table1_column, column: c_pz, sigma: c,
             text: "C at p_z per μ; σ = scatter of C about a line in p over p_z ± 20 %"}
  criterion: {name: falls_with_mu}
  needs: *load
- id: T1c
  section: "3.1, 4.1"
  figures: [table1]
  statement: "The distance to jamming at p_z is the same for every μ: φ(p_z) − φ_j ≈ {target} ± {tol}."
  paper: "{target} ± {tol}"
  quantity: {kind: table1_gap, text: "φ(p_z) − φ_j per μ; σ from the φ_j fits and the scatter of φ near p_z"}
  criterion: {name: constant_within, target: 0.056, tol: 0.002}
  needs: *load
- id: T1d
  section: "3.1"
  figures: [table1]
  statement: The volume fraction at p_z falls as μ grows.
  paper: 0.707 (μ = 0) … 0.638 (μ = 1)
  quantity: {kind: table1_column, column: phi_pz, sigma: phi,
             text: "φ(p_z) per μ; σ = scatter of φ about a line in p over p_z ± 20 %"}
  criterion: {name: falls_with_mu}
  needs: *load
- id: T1e
  section: "3.1"
  figures: [table1, fig02]
  statement: E_k/E_p at p_z falls as μ grows.
  paper: 77e-10 (μ = 0) … 0.3e-10 (μ = 1)
  quantity: {kind: table1_column, column: ek_ep_pz, sigma: log_ek_ep,
             text: "E_k/E_p at p_z per μ (log10); σ = scatter of log10 E_k/E_p near p_z"}
  criterion: {name: falls_with_mu, log: true}
  needs: *load
- id: T1f
  section: "5"
  figures: [table1, fig10]
  statement: "For μ ≳ {mu_min:g} the coordination number at p_z is C ≈ {target:g} (hence C_1 = 6)."
  paper: 6.14, 5.91, 5.90
  quantity: {kind: table1_c_high, mu_min: 0.3, text: "C(p_z) for μ ≥ {mu_min}; σ as T1b"}
  criterion: {name: constant_within, target: 6.0, tol: 0.25}
  needs: *load
- id: T1g
  section: "3.1, 4.2"
  figures: [table1, fig04]
  statement: "Table 1's E_k/E_p(p_z) (falling 250× over μ) and Fig. 4's base-lines E_k/E_a ≈ {ek_ea[0][1]} (μ = 0) and {ek_ea[1][1]} (μ = 1) describe the same packings."
  paper: "77e-10 … 0.3e-10; {ek_ea[0][1]}, {ek_ea[1][1]}"
  quantity: {kind: table1_against_fig4, ek_ea: *paper_ek_ea,
             text: "the paper's E_k/E_p(p_z) over the base-line (E_k/E_a)_Fig.4 × E_a/E_p, E_a/E_p at p_z from this run's loading scaled to the paper's rate and N (E_a ∝ rate² L²)"}
  criterion: {name: at_or_above_baseline, depth: 10.0}
  needs: *load

- id: F2a
  section: "3.1"
  figures: [fig02]
  statement: At a given φ above jamming the pressure rises with μ.
  quantity: {kind: load_at_phi, column: p, where: above}
  criterion: {name: rises_with_mu, log: true}
  needs: *load
- id: F2b
  section: "3.1"
  figures: [fig02]
  statement: At a given φ above jamming E_k/E_p is smaller for larger μ.
  quantity: {kind: load_at_phi, column: ek_ep, where: above}
  criterion: {name: falls_with_mu, log: true}
  needs: *load
- id: F2c
  section: "3.1"
  figures: [fig02]
  statement: Below jamming (collisional regime) E_k/E_p falls systematically with μ.
  quantity: {kind: load_at_phi, column: ek_ep, where: below}
  criterion: {name: falls_with_mu, log: true}
  needs: *load
- id: F2d
  section: "3.1"
  figures: [fig02]
  statement: Below jamming the pressure rises with μ.
  quantity: {kind: load_at_phi, column: p, where: below}
  criterion: {name: rises_with_mu, log: true}
  needs: *load
- id: F3a
  section: "3.2"
  figures: [fig03]
  statement: "TP0 of the normal forces behaves like the pressure: at fixed φ it rises with μ."
  quantity: {kind: tp_at_phi, network: normal, dim: 0}
  criterion: {name: rises_with_mu, log: true}
  needs: *frames
- id: F3b
  section: "3.2"
  figures: [fig03]
  statement: The tangential TP0 scales with μ (tangential forces are proportional to μ).
  paper: ∝ μ
  quantity: {kind: tp_at_phi, network: tangential, dim: 0, positive: true}
  criterion: {name: slope_between, lo: 0.7, hi: 1.3}
  needs: *frames
- id: F3c
  section: "3.2"
  figures: [fig03]
  statement: TP0 of the normal forces converges for different μ at large φ.
  quantity: {kind: tp_convergence, text: "log10(max/min over μ) of TP0_n at φ_A (as F3a) over that 0.01 below the densest common frame"}
  criterion: {name: ratio_at_least, factor: 2.0}
  needs: *frames
- id: F13a
  section: App. A
  figures: [fig13]
  statement: "TP1 of the normal forces behaves like TP0: at fixed φ it rises with μ."
  quantity: {kind: tp_at_phi, network: normal, dim: 1}
  criterion: {name: rises_with_mu, log: true}
  needs: *frames
- id: F13b
  section: App. A
  figures: [fig13]
  statement: The tangential TP1 reflects the Coulomb scaling of the tangential forces with μ.
  paper: ∝ μ
  quantity: {kind: tp_at_phi, network: tangential, dim: 1, positive: true}
  criterion: {name: slope_between, lo: 0.7, hi: 1.3}
  needs: *frames

- id: F4a
  section: "4.2"
  figures: [fig04]
  statement: The number of events in the window falls as μ grows.
  quantity: {kind: events_by_mu, text: "events per μ at the zoom rate, summed over the realisations; σ = √max(n, 1)"}
  criterion: {name: falls_with_mu}
- id: F4b
  section: "4.2"
  figures: [fig04]
  statement: For μ = 1 there is only one event in the window.
  paper: "1"
  quantity: {kind: events_per_window, mu: 1.0, text: "events per window for μ = {mu} at the zoom rate (mean over the realisations)"}
  criterion: {name: count_between, lo: 1, hi: 2}
- id: F4c
  section: "4.2"
  figures: [fig04]
  statement: The base-line of E_k/E_p falls as μ grows.
  quantity: {kind: baselines_by_mu, column: ek_ep, plateau: true,
             text: "median E_k/E_p of the quiet rows per μ whose window has a plateau (as F6a); σ = spread of 8 block medians / √8"}
  criterion: {name: falls_with_mu, log: true}
- id: F4d
  section: "2.1.4, 4.2"
  figures: [fig04]
  statement: "The base-line E_k/E_a is small: about {targets[0][1]} for μ = 0 and {targets[1][1]} for μ = 1 (N = {paper_n})."
  paper: "{targets[0][1]} (μ = 0), {targets[1][1]} (μ = 1)"
  quantity: {kind: ek_ea_baselines, targets: *paper_ek_ea,
             text: "median E_k/E_a of the quiet rows for μ = 0 and 1 × (N/{paper_n})^(2/3) (E_a ∝ L², E_k/E_a ∝ N^(-2/3)); σ as F4c"}
  criterion: {name: within_factor, factor: 1.5, note: "μ = 0 and μ = 1 each"}
- id: F4e
  section: "4.2, 4.3"
  figures: [fig04, fig06]
  statement: Events are followed by undershoots below the base-line for 0 < μ ≲ 0.3, not for μ = 0 and not for μ ≳ 0.3.
  paper: after each event
  quantity: {kind: undershoots_by_mu, text: "events with an undershoot per μ at the zoom rate, summed over the realisations"}
  criterion: {name: undershoots_by_mu, knee: 0.3, share: 0.5}
  needs: [zoom_rate, slow_rates]
- id: F4f
  section: "4.2"
  figures: [fig04, fig06]
  statement: During events E_k/E_p rises by orders of magnitude over its base-line.
  paper: orders of magnitude
  quantity: {kind: event_jumps, text: "median peak/base-line of the events at the zoom rate"}
  criterion: {name: ratio_at_least, factor: 100.0}
- id: F5a
  section: "4.2"
  figures: [fig05]
  statement: An event loses many more contacts than it gains.
  paper: ≈ 150 lost, ≈ 25 gained
  quantity: {kind: event_contacts, text: "contacts lost over those gained in the largest μ = 0.1 event's rearrangement: from the frame before its start to the first after its peak, before the decay recompresses (event_particles.csv)"}
  criterion: {name: ratio_at_least, factor: 3.0}
- id: F5b
  section: "4.2"
  figures: [fig05]
  statement: During the smooth parts of loading contacts are slowly formed.
  quantity: {kind: quiet_net_gain, text: "gained − lost per frame outside every episode, μ = 0.1"}
  criterion: {name: positive_mean}
- id: F6a
  section: "4.2"
  figures: [fig06]
  statement: Along the base-line E_k/E_p ∝ (strain rate)².
  paper: slope {expect:g}
  quantity: {kind: rate_baselines, text: "base-line E_k/E_p of μ = 0.1 per zoom rate, for the windows with a plateau (quiet E_k/E_p drifting at most {plateau_drift:g} decades from the window's first half to its second); σ as F4c"}
  criterion: {name: power_law_slope, expect: 2.0, tol: 0.3}
  needs: [slow_rates, size]
- id: F6b
  section: "4.2"
  figures: [fig06]
  statement: The decay after an event is exponential in time with a relaxation time t_r independent of the strain rate.
  paper: t_r independent of rate
  quantity: {kind: rate_decay_times, text: "median t_r of μ = 0.1 per rate (fit of ln E_k/E_p against t over the first {decay_decades:g} decade(s) of each decay, at most to 2× the base-line); σ = event-to-event spread / √n"}
  criterion: {name: power_law_slope, expect: 0.0, tol: 0.3, note: "a strain-set decay gives −1"}
  needs: [slow_rates, size]
- id: F6c
  section: "4.3"
  figures: [fig06]
  statement: Undershoots appear only for slow enough compression.
  paper: seen at the two slowest of four rates
  quantity: {kind: rate_undershoots, text: "events with an undershoot over events of μ = 0.1 per rate, summed over the realisations"}
  criterion: {name: undershoots_at_slow_rates}
  needs: [slow_rates, size]
- id: F7a
  section: "4.3"
  figures: [fig07]
  statement: "For small μ nearly every contact slides: P_slide ≃ 1."
  paper: ≃ {target:g} (μ = 1e-4)
  quantity: {kind: slide_smallest_mu, text: "median P_slide of the quiet rows for the smallest μ > 0; σ as F4c"}
  criterion: {name: constant_within, target: 1.0, tol: 0.2}
- id: F7b
  section: "4.3"
  figures: [fig07]
  statement: "For μ = 1 few contacts slide: P_slide ≃ 0.01."
  paper: ≃ {target:g}
  quantity: {kind: slide_at, mu: 1.0, text: "median P_slide of the quiet rows for μ = {mu:g}; σ as F4c"}
  criterion: {name: within_factor, target: 0.01, factor: 3.0}
- id: F7c
  section: "4.3"
  figures: [fig07]
  statement: "The sliding level P_slide is strongly μ-dependent: it falls as μ grows."
  paper: 1 … 0.01
  quantity: {kind: baselines_by_mu, column: p_slide, linear: true, positive: true,
             text: "median P_slide of the quiet rows per μ > 0 (log10); σ as F4c"}
  criterion: {name: falls_with_mu, log: true}
- id: F7d
  section: "4.3"
  figures: [fig07]
  statement: During each event P_slide drops considerably.
  quantity: {kind: slide_drops, mus: [0.0001, 0.1, 1.0], text: "minimum P_slide within each event against the mean of the 20 quiet rows before it, μ = 1e-4, 0.1, 1"}
  criterion: {name: drops_during_events}

- id: F8a
  section: "4.4"
  figures: [fig08]
  statement: With the force scaling, W2 of the normal-force networks essentially collapses over μ.
  quantity: {kind: w2_collapse, network: normal, text: "mean W2β0_n and W2β1_n per μ > 0 at the zoom rate (distance tables)"}
  criterion: {name: collapses, factor: 2.0, note: "β0 and β1"}
- id: F8b
  section: "4.4"
  figures: [fig08]
  statement: W2 of the tangential networks is much larger for small μ.
  quantity: {kind: w2_small_over_large, network: tangential, text: "mean W2β0_t and W2β1_t of the smallest over the largest μ > 0"}
  criterion: {name: ratio_at_least, factor: 10.0, note: "β0 and β1"}
- id: F8c
  section: "4.4"
  figures: [fig08]
  statement: For large μ, W2 of the tangential networks is much smaller than that of the normal ones.
  quantity: {kind: w2_normal_over_tangential, mu_min: 0.5, text: "mean W2 normal over tangential at the largest μ (at least {mu_min:g}), β0 and β1"}
  criterion: {name: ratio_at_least, factor: 2.0, note: "β0 and β1"}
- id: F8d
  section: "4.4"
  figures: [fig08]
  statement: The bottleneck distance is 2–3 orders of magnitude smaller than W2.
  paper: 10² – 10³
  quantity: {kind: w2_over_bottleneck, text: "median W2/bottleneck over all frame pairs at the zoom rate, and the largest ratio the definitions allow, √(2(n_A + n_B)) for diagrams of n_A and n_B points, at N = {paper_n}"}
  criterion: {name: ratio_at_least, factor: 100.0, note: "paper inconsistent where the bound at N = {paper_n} is below it"}
- id: F9a
  section: "4.4"
  figures: [fig09]
  statement: Events in E_k/E_p are captured by peaks of W2β0_t.
  quantity: {kind: w2_peaks, mus: [0.0001, 0.1], text: "largest W2β0_t among the frame pairs overlapping each event (μ = 1e-4, 0.1) against the quantile of the pairs outside events"}
  criterion: {name: peaks_coincide, quantile: 0.9}
- id: F9b
  section: "4.4"
  figures: [fig09]
  statement: W2β0_t for μ = 1e-4 is orders of magnitude larger than for μ = 0.1.
  paper: orders of magnitude
  quantity: {kind: w2_ratio, mus: [0.0001, 0.1], text: "median W2β0_t of μ = 1e-4 over that of μ = 0.1"}
  criterion: {name: ratio_at_least, factor: 10.0}

- id: F10a
  section: "5"
  figures: [fig10]
  statement: The normal force F_n increases with μ up to μ ≈ 0.3 and is constant for larger μ.
  quantity: {kind: window, name: F_n}
  criterion: {name: rises_then_flat, knee: 0.3, log: true}
- id: F10b
  section: "5"
  figures: [fig10]
  statement: The scaled normal force F_n C/C1 stays essentially constant.
  paper: C1 = 6
  quantity: {kind: window, name: F_n, scaled: true}
  criterion: {name: constant_with_mu}
- id: F10c
  section: "5"
  figures: [fig10]
  statement: For larger μ, F_t/μ decreases approximately as 1/μ.
  paper: ∝ 1/μ
  quantity: {kind: window, name: F_t/mu, mu_min: 0.1}
  criterion: {name: slope_between, lo: -1.3, hi: -0.7}
- id: F10d
  section: "5"
  figures: [fig10]
  statement: The same 1/μ decrease holds for F_t C/C1.
  paper: ∝ 1/μ
  quantity: {kind: window, name: F_t/mu, scaled: true, mu_min: 0.1}
  criterion: {name: slope_between, lo: -1.3, hi: -0.7}
- id: F10e
  section: "5"
  figures: [fig10]
  statement: For the smallest μ, F_t/μ decreases more slowly than 1/μ (many sliding contacts).
  paper: slower than 1/μ
  quantity: {kind: window, name: F_t/mu, mu_max: 0.01}
  criterion: {name: slope_between, lo: -0.7, hi: -0.1, note: "decreasing, slower than 1/μ: flat data fail as 1/μ does"}
- id: F11a
  section: "5"
  figures: [fig11]
  statement: The normal-force networks change less from frame to frame as μ grows (W2β0_n).
  quantity: {kind: window, name: W2b0_n, scaled: true}
  criterion: {name: falls_with_mu, log: true}
- id: F11b
  section: "5"
  figures: [fig11]
  statement: Likewise for the loops (W2β1_n).
  quantity: {kind: window, name: W2b1_n, scaled: true}
  criterion: {name: falls_with_mu, log: true}
- id: F12a
  section: "5"
  figures: [fig12]
  statement: The tangential networks change much more for small μ (W2β0_t falls with μ).
  quantity: {kind: window, name: W2b0_t, scaled: true}
  criterion: {name: falls_with_mu, log: true}
- id: F12b
  section: "5"
  figures: [fig12]
  statement: Likewise for the loops (W2β1_t).
  quantity: {kind: window, name: W2b1_t, scaled: true}
  criterion: {name: falls_with_mu, log: true}
- id: F14a
  section: App. B
  figures: [fig14]
  statement: TP0_n (normalised by F_n) decreases with μ for μ ≲ 0.3 and is constant above.
  quantity: {kind: window, name: TP0_n}
  criterion: {name: falls_then_flat, knee: 0.3, log: true}
- id: F14b
  section: App. B
  figures: [fig14]
  statement: TP1_n (normalised by F_n) decreases with μ for μ ≲ 0.3 and is constant above.
  quantity: {kind: window, name: TP1_n}
  criterion: {name: falls_then_flat, knee: 0.3, log: true}
- id: F14c
  section: App. B
  figures: [fig14]
  statement: Scaled by C/C1, TP0_n is constant within the error bars.
  quantity: {kind: window, name: TP0_n, scaled: true}
  criterion: {name: constant_with_mu}
- id: F14d
  section: App. B
  figures: [fig14]
  statement: Scaled by C/C1, TP1_n is constant within the error bars.
  quantity: {kind: window, name: TP1_n, scaled: true}
  criterion: {name: constant_with_mu}
- id: F15a
  section: App. B
  figures: [fig15]
  statement: TP0_t decreases continuously as μ grows.
  quantity: {kind: window, name: TP0_t, scaled: true}
  criterion: {name: falls_with_mu, log: true}
- id: F15b
  section: App. B
  figures: [fig15]
  statement: TP1_t decreases continuously as μ grows.
  quantity: {kind: window, name: TP1_t, scaled: true}
  criterion: {name: falls_with_mu, log: true}
- id: F16a
  section: App. C
  figures: [fig16]
  statement: The number of components of the normal network N_G0_n is essentially constant.
  quantity: {kind: window, name: NG0_n}
  criterion: {name: constant_with_mu}
- id: F16b
  section: App. C
  figures: [fig16]
  statement: The number of loops N_G1_n decreases with μ for μ ≲ 0.3.
  quantity: {kind: window, name: NG1_n, mu_max: 0.3}
  criterion: {name: falls_with_mu, log: true}
- id: F16c
  section: App. C
  figures: [fig16]
  statement: The number of components of the tangential network N_G0_t increases with μ.
  quantity: {kind: window, name: NG0_t}
  criterion: {name: rises_with_mu, log: true}
- id: F16d
  section: App. C
  figures: [fig16]
  statement: "The tangential loops N_G1_t behave as the normal ones: decreasing for μ ≲ 0.3."
  quantity: {kind: window, name: NG1_t, mu_max: 0.3}
  criterion: {name: falls_with_mu, log: true}
- id: F17a
  section: App. C
  figures: [fig17]
  statement: Lifespans of the normal-force components are essentially μ-independent.
  quantity: {kind: window, name: L0_n, scaled: true}
  criterion: {name: constant_with_mu}
- id: F17b
  section: App. C
  figures: [fig17]
  statement: Lifespans of the normal-force loops grow for μ ≲ 0.3.
  quantity: {kind: window, name: L1_n, scaled: true, mu_max: 0.3}
  criterion: {name: rises_with_mu, log: true}
- id: F18a
  section: App. C
  figures: [fig18]
  statement: Lifespans of the tangential components decrease as μ grows.
  quantity: {kind: window, name: L0_t, scaled: true}
  criterion: {name: falls_with_mu, log: true}
- id: F18b
  section: App. C
  figures: [fig18]
  statement: Lifespans of the tangential loops decrease as μ grows.
  quantity: {kind: window, name: L1_t, scaled: true}
  criterion: {name: falls_with_mu, log: true}
