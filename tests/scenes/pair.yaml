box: {length: 20.0}
initial: {file: pair.csv}   # CSV header: x,y,z,d,vx,vy,vz,wx,wy,wz ; path relative to the YAML
material: {density: 1.0}
contact: {kn: 1.0, gamma_n: 0.025, kt: 0.2, gamma_t: 0.005, mu: 0.5}
background: {gamma_b: 0.0, gamma_br: 0.0}
time_step: {fraction_of_tc: 0.02}
protocol:
  - {strain_rate: 0.0, until: {duration: 3.0}}
output: {series_every: {duration: 0.01}, frames_every: {duration: 0.01}}
