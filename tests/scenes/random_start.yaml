particles: {count: 1000, diameter_min: 0.5, diameter_max: 1.5, seed: 7}
initial: {phi: 0.5}
material: {density: 1.0}
contact: {kn: 1.0, gamma_n: 0.025, kt: 0.2, gamma_t: 0.005, mu: 0.1}
background: {gamma_b: 0.0025, gamma_br: 0.0005}
time_step: {fraction_of_tc: 0.02}
protocol:
  - {strain_rate: 1.0e-4, until: {pressure: 0.022}}
  - {strain_rate: 1.0e-5, until: {phi: 0.72}}
output: {series_every: {strain: 1.0e-4}, frames_every: {strain: 1.0e-2}}
