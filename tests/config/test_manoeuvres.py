"""The manoeuvre segments of trajectory.segments (issue 14 part 3): flat turns, attitude
segments, turns with a climb and per-segment transitions, as the schema reads them (SI
values in the rins.truth.vehicle names) and every bad value refused in one line naming
its key."""
import math

import pytest
import yaml

from rins.config.scenario import parse_scenario
from rins.exceptions import ScenarioError

DEG = math.pi / 180
FREE = {"navigation": {"vertical": "free"}}


def scn(segments, speed="20 m/s", **keys):
    raw = {"name": "t", "duration": "10 s", "trajectory": {"speed": speed, "segments": segments}}
    raw.update(FREE)
    raw.update(keys)
    return parse_scenario(yaml.safe_dump(raw))


def bad(key, value_text, phrase, segments, **kw):
    with pytest.raises(ScenarioError) as info:
        scn(segments, **kw)
    msg = str(info.value)
    assert "\n" not in msg
    assert msg.startswith(f"scenario key '{key}': got {value_text}, expected "), msg
    assert phrase in msg, msg
    return msg


TURN = {"type": "turn", "angle": "90 deg", "rate": "10 deg/s"}


def test_new_segments_read_in_si():
    sc = scn([dict(TURN, bank="flat"),
              dict(TURN, climb={"height": "-20 m", "rate": "1 m/s"}, transition="0.5 s"),
              {"type": "attitude", "pitch": "3 deg", "rate": "1 deg/s"},
              {"type": "attitude", "roll": "-2 deg", "pitch": "0 deg", "rate": "2 deg/s",
               "transition": "1 s"},
              {"type": "accelerate", "speed": "5 m/s", "duration": "4 s", "transition": "1 s"},
              {"type": "climb", "height": "3 m", "rate": "1 m/s", "transition": "0.2 s"}])
    s = sc.trajectory.segments
    assert s[0] == {"type": "turn", "heading_change": pytest.approx(90 * DEG),
                    "rate": pytest.approx(10 * DEG), "bank": "flat"}
    assert s[1]["climb"] == {"height_change": -20.0, "rate": 1.0}
    assert s[1]["transition"] == 0.5 and "bank" not in s[1]
    assert s[2] == {"type": "attitude", "pitch": pytest.approx(3 * DEG),
                    "rate": pytest.approx(DEG)}
    assert s[3]["roll"] == pytest.approx(-2 * DEG) and s[3]["transition"] == 1.0
    assert s[4]["transition"] == 1.0 and s[5]["transition"] == 0.2
    # the text round trip keeps the new fields
    assert parse_scenario(sc.text) == sc
    # a plain turn stays as it was: no bank, no transition written in
    assert scn([TURN]).trajectory.segments[0] == {
        "type": "turn", "heading_change": pytest.approx(90 * DEG), "rate": pytest.approx(10 * DEG)}


def test_an_attitude_segment_at_rest_is_a_moving_vehicle():
    sc = scn([{"type": "attitude", "pitch": "10 deg", "rate": "5 deg/s"},
              {"type": "static", "duration": "1 s"}], speed="0 m/s")
    assert sc.trajectory.moving


def test_bad_manoeuvre_values_are_one_line_errors():
    seg = "trajectory.segments[0]"
    bad(f"{seg}.bank", "'banked'", "one of: coordinated, flat", [dict(TURN, bank="banked")])
    bad(f"{seg}.bank", "'flat'", "a field of a climb segment",
        [{"type": "climb", "height": "1 m", "rate": "1 m/s", "bank": "flat"}])
    bad(f"{seg}.transition", "'0 s'", "a transition > 0", [dict(TURN, transition="0 s")])
    bad(f"{seg}.transition", "'-1 s'", "a transition > 0", [dict(TURN, transition="-1 s")])
    bad(f"{seg}.transition", "'0.01 s'", "at least two samples", [dict(TURN, transition="0.01 s")])
    bad(f"{seg}.transition", "'1 m'", "a time", [dict(TURN, transition="1 m")])
    bad(f"{seg}.transition", "'1 s'", "a field of a cruise segment: duration",
        [{"type": "cruise", "duration": "1 s", "transition": "1 s"}])
    bad(f"{seg}.climb", "'10 m'", "a climb {height, rate}", [dict(TURN, climb="10 m")])
    bad(f"{seg}.climb.rate", "nothing", "the climb's rate",
        [dict(TURN, climb={"height": "10 m"})])
    bad(f"{seg}.climb.height", "'0 m'", "nonzero height",
        [dict(TURN, climb={"height": "0 m", "rate": "1 m/s"})])
    bad(f"{seg}.climb.rate", "'0 m/s'", "a rate > 0",
        [dict(TURN, climb={"height": "1 m", "rate": "0 m/s"})])
    bad(f"{seg}.climb.rate", "'-2 m/s'", "a rate > 0",
        [dict(TURN, climb={"height": "1 m", "rate": "-2 m/s"})])
    bad(f"{seg}.climb.speed", "'1 m/s'", "a field of a turn's climb: height, rate",
        [dict(TURN, climb={"height": "1 m", "rate": "1 m/s", "speed": "1 m/s"})])
    bad(f"{seg}.climb.rate", "'1 deg/s'", "a velocity",
        [dict(TURN, climb={"height": "1 m", "rate": "1 deg/s"})])
    # attitude segments
    att = {"type": "attitude", "pitch": "5 deg", "rate": "1 deg/s"}
    bad(f"{seg}.pitch", "nothing", "pitch or roll", [{"type": "attitude", "rate": "1 deg/s"}])
    bad(f"{seg}.rate", "nothing", "the attitude segment's rate", [{"type": "attitude",
                                                                  "pitch": "5 deg"}])
    bad(f"{seg}.rate", "'0 deg/s'", "a rate > 0", [dict(att, rate="0 deg/s")])
    bad(f"{seg}.rate", "'-1 deg/s'", "a rate > 0", [dict(att, rate="-1 deg/s")])
    bad(f"{seg}.rate", "'1000 deg/s'", "at most 573", [dict(att, pitch="30 deg",
                                                           rate="1000 deg/s")])
    bad(f"{seg}.pitch", "'90 deg'", "strictly between -90 deg and 90 deg",
        [dict(att, pitch="90 deg")])
    bad(f"{seg}.roll", "'5 m'", "an angle", [dict(att, roll="5 m")])
    bad(f"{seg}.heading", "'5 deg'", "a field of a attitude segment",
        [dict(att, heading="5 deg")])
    msg = bad(seg, "{'pitch': '2 deg', 'rate': '1 deg/s', 'type': 'attitude'}",
              "changes the pitch or the roll", [dict(att, pitch="2 deg")],
              attitude={"pitch": "2 deg"})
    assert "2 deg and 0 deg already" in msg
    bad("trajectory.segments[1]", "{'rate': '1 deg/s', 'roll': '0 deg', 'type': 'attitude'}",
        "changes the pitch or the roll", [att, {"type": "attitude", "roll": "0 deg",
                                                "rate": "1 deg/s"}])
    # a segment shorter than one sample
    bad(f"{seg}.rate", "'1 deg/s'", "lasts at least one sample",
        [{"type": "attitude", "roll": "0.001 deg", "rate": "1 deg/s"}])
    bad(f"{seg}.climb.rate", "'10 m/s'", "lasts at least one sample",
        [dict(TURN, climb={"height": "0.01 m", "rate": "10 m/s"})])
    # a static segment while the vehicle moves, also after manoeuvres
    bad("trajectory.segments[2].type", "'static'", "decelerate to 0 m/s",
        [att, dict(TURN, bank="flat"), {"type": "static", "duration": "1 s"}])
    # the turn's rate limit holds for a flat turn and a turn with a climb alike
    bad(f"{seg}.rate", "'1000 deg/s'", "at most 573",
        [dict(TURN, rate="1000 deg/s", bank="flat", climb={"height": "1 m", "rate": "1 m/s"})])


def test_segment_list_message_names_the_new_type():
    bad("trajectory.segments[0].type", "'roll'", "attitude", [{"type": "roll"}])
