# The reference filter's moving case (docs/filter.md, `python -m tools.filter_checks`):
# a car with a tactical MEMS IMU (ADIS16488 class) on a table turning at 6 deg/s, driving
# 30 min with flat turns (a car does not bank), aided by 1 Hz GNSS that drops out for
# 60 s at 15 min, in the middle of a turn.
name: filter-car
duration: 30 min
imu_rate: 100 Hz
site: {latitude: 30 deg, longitude: 108 deg, height: 100 m}
attitude: {heading: 30 deg, pitch: 0 deg, roll: 0 deg}
trajectory:
  speed: 0 m/s
  transition: 2 s
  segments:
    - {type: static, duration: 60 s}
    - {type: accelerate, speed: 15 m/s, duration: 20 s}
    - {type: cruise, duration: 100 s}
    - {type: turn, angle: 90 deg, rate: 5 deg/s, bank: flat}
    - {type: cruise, duration: 120 s}
    - {type: turn, angle: -120 deg, rate: 6 deg/s, bank: flat}
    - {type: cruise, duration: 150 s}
    - {type: turn, angle: 150 deg, rate: 5 deg/s, bank: flat}
    - {type: cruise, duration: 200 s}
    - {type: turn, angle: -90 deg, rate: 3 deg/s, bank: flat}
    - {type: cruise, duration: 120 s}
    - {type: turn, angle: 180 deg, rate: 6 deg/s, bank: flat}
    - {type: cruise, duration: 150 s}
    - {type: turn, angle: -60 deg, rate: 4 deg/s, bank: flat}
    - {type: cruise, duration: 200 s}
    - {type: accelerate, speed: 0 m/s, duration: 20 s}
turntable: {scheme: continuous, rate: 6 deg/s}
imu: {preset: tactical_mems}
navigation:
  vertical: free
  initial_errors: {attitude: [0.05 deg, -0.05 deg, 0.5 deg], velocity: 0.05 m/s, position: 1 m}
aiding:
  gnss:
    rate: 1 Hz
    position_noise: [1.5 m, 1.5 m, 3 m]
    velocity_noise: [0.05 m/s, 0.05 m/s, 0.1 m/s]
    lever_arm: [0 m, 1 m, 1.2 m]
    outages: [{start: 900 s, duration: 60 s}]
output: {rate: 1 Hz, imu: true}
seed: 0
