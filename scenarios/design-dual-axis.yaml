# rins design budget: a navigation-grade IMU on a dual-axis table (docs/design.md): the
# z gyro bias, which no single axis modulates, scale factors and misalignments; the
# 16-position orders, PSINS' improved one among them, against the single-axis schemes.
name: design-dual-axis
duration: 24 h
imu_rate: 10 Hz
site: {latitude: 30 deg, longitude: 108 deg}
imu:
  gyro:
    bias: [0.005 deg/h, 0.005 deg/h, 0.005 deg/h]
    scale_factor: [5 ppm, 5 ppm, 5 ppm]
    misalignment: [10 arcsec, -8 arcsec, 6 arcsec, 9 arcsec, -7 arcsec, 5 arcsec]
    arw: 0.0005 deg/sqrt(h)
  accel:
    bias: [20 ug, 20 ug, 20 ug]
    vrw: 0.0005 m/s/sqrt(h)
output: {rate: 1 Hz}
seed: 26
design:
  table: {axes: 2, max_rate: 20 deg/s, max_accel: 20 deg/s^2, min_dwell: 5 s}
  families: [none, four_position, eight_position, dual_axis_16, moves]
  metric: final_horizontal
  confirm: {runs: 50}
  finalists: 5
