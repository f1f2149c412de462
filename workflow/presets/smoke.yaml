# Smoke preset: every artefact from a tiny system, for CI (minutes on 2 cores).
preset: smoke
seed: 7
particles: {count: 250}
mu: [0.0, 1.0e-4, 0.1, 1.0]
preparation: {strain_rate: 1.0e-2}
loading: {strain_rate: 1.0e-4, phi_max: 0.75, series_every_strain: 5.0e-4, frames_every_strain: 2.0e-2}
zoom: {strain_rate: 1.0e-5, extra_rates: [1.0e-4], frames: 30, series_per_frame: 5}
