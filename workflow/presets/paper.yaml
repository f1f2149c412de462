# Paper preset: the parameters of Taghizadeh et al. (2024) exactly; cluster work.
# (gamma_n, gamma_b: the values consistent with the paper's own r, t_c, t_v, t_b; README explains.)
preset: paper
seed: 2024
threads: 2
particles: {count: 4096, diameter_min: 0.5, diameter_max: 1.5}
contact: {kn: 1.0, gamma_n: 0.025, kt: 0.2, gamma_t: 0.005}
background: {gamma_b: 0.0025, gamma_br: 0.0005}
time_step: {fraction_of_tc: 0.02}
mu: [0.0, 1.0e-4, 1.0e-3, 0.01, 0.1, 0.3, 0.5, 1.0]
preparation: {phi_start: 0.3, phi0: 0.5, strain_rate: 1.0e-4}
loading: {strain_rate: 1.0e-7, phi_max: 0.82, p_z: 0.022, series_every_strain: 1.0e-5, frames_every_strain: 1.0e-3}
zoom: {strain_rate: 1.0e-8, dp: 0.004, extra_rates: [1.0e-9, 1.0e-7, 1.0e-6], frames_every_strain: 4.0e-6, series_per_frame: 20}
