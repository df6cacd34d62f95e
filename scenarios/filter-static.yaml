# The reference filter's static case (docs/filter.md, `python -m tools.filter_checks`):
# a navigation-grade IMU at 30 N, at rest for 30 min, aided by zero-velocity updates and
# known-position fixes. Its gyros have a known constant bias (0.01 deg/h on each axis)
# and the angle random walk of a navigation-grade ring-laser gyro (0.0005 deg/sqrt(h):
# gyrocompassing over 30 min then resolves heading to ~0.2 arcmin; the preset's 0.002
# deg/sqrt(h) would leave ~0.75 arcmin), so that the heading the filter reaches without
# rotation can be compared with eps_E / (omega_ie cos L). The tool runs it on three
# tables: none, continuous 5 deg/s and four_position with 5 min dwells.
name: filter-static
duration: 30 min
imu_rate: 100 Hz
site: {latitude: 30 deg, longitude: 108 deg, height: 0 m}
attitude: {heading: 0 deg, pitch: 0 deg, roll: 0 deg}
turntable: {scheme: none}
imu:
  preset: navigation
  gyro: {bias: 0.01 deg/h, arw: 0.0005 deg/sqrt(h), bias_instability: 0 deg/h,
         turn_on_bias: 0 deg/h}
  accel: {bias: 20 ug, bias_instability: 0 ug, turn_on_bias: 0 ug}
navigation:
  vertical: fixed
  initial_errors: {attitude: [10 arcsec, -10 arcsec, 0.2 deg]}
aiding:
  zupt: {rate: 1 Hz, noise: 0.01 m/s}
  position: {rate: 1 Hz, noise: 0.1 m}
output: {rate: 1 Hz, imu: true}
seed: 1
