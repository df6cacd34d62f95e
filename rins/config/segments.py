"""The checks of ``trajectory.segments`` that need the motion before each segment: the
speed [m/s] and the body's pitch and roll [rad] that the earlier segments leave. The
schema (``rins.config.schema._segments``) has read each segment alone into SI values in
the ``rins.truth.vehicle`` names; docs/motion.md describes the segments."""
import math

from ..exceptions import ScenarioError


def check_segments(trajectory, speed, attitude, dt, written):
    """Refuse, in one line naming the key, a static segment while the vehicle moves, an
    attitude segment that changes neither pitch nor roll, a segment's transition shorter
    than two samples, and a shaped segment (or a turn's climb) shorter than one sample
    dt [s], as ``MovingVehicle`` makes it: D = |change| / rate plus a transition of
    min(tau, D).

    trajectory: a ``TrajectoryConfig``; speed [m/s] and attitude (an ``Attitude``, rad)
    at the start; written: the segments as the user wrote them (for the messages)."""
    s, pitch, roll = speed, attitude.pitch, attitude.roll
    for i, seg in enumerate(trajectory.segments):
        key, kind = f"trajectory.segments[{i}]", seg["type"]
        D = 0.0
        if kind == "accelerate":
            s = seg["speed"]
        elif kind == "static" and s != 0:
            raise ScenarioError(f"{key}.type", "static",
                                "a vehicle at rest: decelerate to 0 m/s first")
        elif kind == "attitude":
            to = seg.get("pitch", pitch), seg.get("roll", roll)
            D = max(abs(to[0] - pitch), abs(to[1] - roll)) / seg["rate"]
            if D == 0:
                raise ScenarioError(key, written[i],
                                    f"an attitude segment that changes the pitch or the roll "
                                    f"(they are {math.degrees(pitch):.6g} deg and "
                                    f"{math.degrees(roll):.6g} deg already)")
            pitch, roll = to
        elif kind == "turn":
            D = abs(seg["heading_change"]) / seg["rate"]
        elif kind == "climb":
            D = abs(seg["height_change"]) / seg["rate"]
        tau = seg.get("transition", trajectory.transition)
        if tau < 2 * dt:
            # as trajectory.transition: a join needs samples to be smooth on
            raise ScenarioError(f"{key}.transition", written[i]["transition"],
                                f"a time of at least two samples ({2 * dt:.3g} s)")
        parts = [(D, f"{key}.rate", written[i].get("rate"))]
        if "climb" in seg:
            parts.append((abs(seg["climb"]["height_change"]) / seg["climb"]["rate"],
                          f"{key}.climb.rate", written[i]["climb"]["rate"]))
        for D, k, rate in parts:
            length = D + min(tau, D)
            if 0 < length < dt:
                raise ScenarioError(k, rate, f"a rate at which the segment lasts at least one "
                                             f"sample ({dt:.3g} s); at this one it lasts "
                                             f"{length:.3g} s")
