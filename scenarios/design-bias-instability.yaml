# rins design budget: a static 24 h mission dominated by the horizontal gyro and
# accelerometer biases, with bias instability (docs/design.md): rotation averages the
# biases out and the instability once omega * T > 1; the white noise stays.
name: design-bias-instability
duration: 24 h
imu_rate: 10 Hz
site: {latitude: 30 deg, longitude: 108 deg}
imu:
  gyro:
    bias: [0.02 deg/h, -0.015 deg/h, 0.001 deg/h]
    bias_instability: [0.005 deg/h, 0.005 deg/h, 0.0005 deg/h]
    bias_correlation_time: 600 s
    bias_model: gauss_markov
    arw: 0.001 deg/sqrt(h)
  accel:
    bias: [50 ug, -40 ug, 0 ug]
    bias_instability: 5 ug
    bias_correlation_time: 600 s
    bias_model: gauss_markov
    vrw: 0.001 m/s/sqrt(h)
output: {rate: 1 Hz}
seed: 26
design:
  table: {axes: 1, max_rate: 20 deg/s, max_accel: 20 deg/s^2, min_dwell: 5 s}
  families: [none, continuous, reversing, four_position, eight_position]
  metric: final_horizontal
  confirm: {runs: 50}
  finalists: 5
