"""Short static-base sweep scenarios for the sweep tests (10 Hz, minutes of navigation)."""

BASE = """
name: {name}
duration: {duration}
imu_rate: 10 Hz
earth: {{model: spherical, radius: 6378137 m, gravity: 9.80665 m/s^2}}
site: {{latitude: 30 deg, longitude: 108 deg, height: 0 m}}
turntable: {{scheme: continuous, rate: 6 deg/s}}
imu: {{preset: navigation, gyro: {{turn_on_bias: 0 deg/h}}, accel: {{turn_on_bias: 0 ug}}}}
output: {{rate: {out_rate}}}
seed: 11
"""


def scenario(sweep, name="sw", duration="10 min", out_rate="0.1 Hz"):
    """Scenario text with the sweep block ``sweep`` (YAML flow text)."""
    return BASE.format(name=name, duration=duration, out_rate=out_rate) + f"sweep: {sweep}\n"


def write(tmp_path, sweep, **kw):
    path = tmp_path / f"{kw.get('name', 'sw')}.yaml"
    path.write_text(scenario(sweep, **kw))
    return path
