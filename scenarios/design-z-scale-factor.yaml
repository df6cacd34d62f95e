# rins design budget: a static 24 h mission whose error is dominated by the z gyro's scale
# factor (docs/design.md). Continuous rotation turns it into a heading drift of scale
# factor x table rate (10 ppm x 6 deg/s = 0.216 deg/h): the designer must not choose it.
name: design-z-scale-factor
duration: 24 h
imu_rate: 10 Hz
site: {latitude: 30 deg, longitude: 108 deg}
attitude: {heading: 0 deg}
imu:
  gyro:
    bias: [0.002 deg/h, 0.002 deg/h, 0 deg/h]
    scale_factor: [2 ppm, 2 ppm, 10 ppm]
    arw: 0.0005 deg/sqrt(h)
  accel:
    bias: 10 ug
    vrw: 0.0005 m/s/sqrt(h)
output: {rate: 1 Hz}
seed: 26
design:
  table: {axes: 1, max_rate: 20 deg/s, max_accel: 20 deg/s^2, min_dwell: 5 s}
  families: [none, continuous, reversing, four_position, eight_position]
  metric: final_horizontal
  confirm: {runs: 50}
  finalists: 5
