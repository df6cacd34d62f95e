# A car on a 10 min drive with an error-free IMU on a continuously rotating table: at rest,
# away to 20 m/s, a flat (unbanked) 90 deg turn at 10 deg/s, the body pitched 2 deg and
# rolled -3 deg by an attitude segment (load and road crossfall: the velocity stays
# level), a 15 m ramp (a climb: the body pitches by the ramp's angle), a 270 deg spiral
# on-ramp that climbs 8 m while it turns, and back to rest. The navigation solution must
# stay on the truth. docs/motion.md describes the segments.
name: car-manoeuvres
duration: 10 min
imu_rate: 100 Hz
earth: {model: wgs84}
site: {latitude: 30 deg, longitude: 108 deg, height: 50 m}
attitude: {heading: 0 deg, pitch: 0 deg, roll: 0 deg}
turntable: {scheme: continuous, rate: 6 deg/s}
trajectory:
  speed: 0 m/s
  transition: 2 s
  segments:
    - {type: static, duration: 30 s}
    - {type: accelerate, speed: 20 m/s, duration: 20 s}
    - {type: cruise, duration: 40 s}
    - {type: turn, angle: 90 deg, rate: 10 deg/s, bank: flat}        # roll stays 0
    - {type: cruise, duration: 30 s}
    - {type: attitude, pitch: 2 deg, roll: -3 deg, rate: 1 deg/s}     # body only
    - {type: cruise, duration: 60 s}
    - {type: attitude, pitch: 0 deg, roll: 0 deg, rate: 1 deg/s, transition: 1 s}
    - {type: climb, height: 15 m, rate: 1 m/s}                         # a ramp
    - {type: accelerate, speed: 12 m/s, duration: 10 s}
    - {type: turn, angle: 270 deg, rate: 8 deg/s, bank: flat,          # spiral on-ramp
       climb: {height: 8 m, rate: 0.25 m/s}, transition: 3 s}
    - {type: accelerate, speed: 25 m/s, duration: 20 s}
    - {type: cruise, duration: 90 s}
    - {type: turn, angle: -90 deg, rate: 5 deg/s, bank: flat}
    - {type: cruise, duration: 151.25 s}
    - {type: accelerate, speed: 0 m/s, duration: 25 s}
    - {type: static, duration: 30 s}
navigation:
  vertical: free                # a moving vehicle needs the free vertical channel
  algorithm: auto               # Ignagni 2-sample with mid-update Earth rates
output: {rate: 1 Hz}
seed: 0
