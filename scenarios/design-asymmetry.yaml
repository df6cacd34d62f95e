# rins design budget: a static 24 h mission dominated by the z gyro's scale-factor
# asymmetry (docs/design.md): every turn leaves asymmetry/2 x its angle, whatever its
# direction, so no closed path cancels it; the designer trades turns against dwells.
name: design-asymmetry
duration: 24 h
imu_rate: 10 Hz
site: {latitude: 30 deg, longitude: 108 deg}
imu:
  gyro:
    bias: [0.003 deg/h, 0.003 deg/h, 0 deg/h]
    scale_factor: [0 ppm, 0 ppm, 5 ppm]
    scale_factor_asymmetry: [0 ppm, 0 ppm, 10 ppm]
    arw: 0.0005 deg/sqrt(h)
  accel:
    bias: 10 ug
    vrw: 0.0005 m/s/sqrt(h)
output: {rate: 1 Hz}
seed: 26
design:
  table: {axes: 1, max_rate: 20 deg/s, max_accel: 20 deg/s^2, min_dwell: 5 s}
  families: [none, continuous, reversing, four_position, eight_position, moves]
  metric: final_horizontal
  confirm: {runs: 50}
  finalists: 5
