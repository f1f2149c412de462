# Smoke preset: every artefact from a tiny system, for CI (minutes on 2 cores).
preset: smoke
seed: 7
particles: {count: 250}
mu: [0.0, 1.0e-4, 0.1, 1.0]
preparation: {strain_rate: 1.0e-2}
loading: {strain_rate: 1.0e-4, phi_max: 0.75, series_every_strain: 5.0e-4, frames_every_strain: 2.0e-2}
zoom: {strain_rate: 1.0e-5, extra_rates: [1.0e-4], frames_every_strain: 1.2e-4, series_per_frame: 5}
accuracy: {n: 60, time_step_fractions: [0.05, 0.02, 0.01], time_step_duration: 10.0, loading_rates: [1.0e-3, 1.0e-4], sizes: [60, 120], seeds: [1], size_rate: 1.0e-3, output_strides: [1, 2], tolerance_rtols: [0.0, 1.0e-2], tolerance_pairs: 3, preparation_n: 60, preparation_rate: 1.0e-3, preparation_mu: [0.0, 1.0], preparation_seeds: [1], preparations: [compress+as_compressed, random+quenched]}
