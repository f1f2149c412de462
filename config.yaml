# Default preset: the best reproduction that finishes on a 2-core laptop.
# Every key is documented in workflow/schemas/config.schema.yaml (with its default).
preset: default
seed: 2024
threads: 1
particles: {count: 1000, diameter_min: 0.5, diameter_max: 1.5}
material: {density: 1.0}
contact: {kn: 1.0, gamma_n: 0.025, kt: 0.2, gamma_t: 0.005}
background: {gamma_b: 0.0025, gamma_br: 0.0005}
time_step: {fraction_of_tc: 0.02}
mu: [0.0, 1.0e-4, 1.0e-3, 0.01, 0.1, 0.3, 0.5, 1.0]
preparation: {phi_start: 0.3, phi0: 0.5, strain_rate: 1.0e-3}
# 1e-5 (not 3e-5) brings phi_j within +-0.01 of Table 1 for every mu; 17 min in all (README)
loading: {strain_rate: 1.0e-5, phi_max: 0.82, p_z: 0.022, series_every_strain: 1.0e-4, frames_every_strain: 1.0e-3}
# run-in 5e-4: the window opens after it, in the zoom rate's steady state (README: run-in table)
zoom: {strain_rate: 1.0e-6, dp: 0.004, extra_rates: [1.0e-5, 1.0e-4, 1.0e-7], frames_every_strain: 2.0e-5, series_per_frame: 10, run_in_strain: 5.0e-4}
topology: {complex: flag, distance: exact}
