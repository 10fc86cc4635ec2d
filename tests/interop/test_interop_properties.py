"""Properties of the CASPR and WireX readers: a changed number is read as written, any mutation
or encoding gives the file's robot or a typed error, never another exception.

Oracles: the number the test wrote into the XML (parsed back with the standard library only),
and the unmutated file's robot.
"""

from __future__ import annotations

import re
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from cdpr.errors import CdprError, InvalidInputError
from cdpr.interop.caspr import read_caspr
from cdpr.interop.wirex import read_wcrfx
from cdpr.robot import Robot

DATA = Path(__file__).parent / "data"
BODIES = (DATA / "IPAnema_1_bodies.xml").read_text(encoding="utf-8")
CABLES = (DATA / "IPAnema_1_cables.xml").read_text(encoding="utf-8")
WCRFX = (DATA / "IPAnema.wcrfx").read_text(encoding="utf-8")
CASPR = read_caspr(BODIES, CABLES)
WIREX = read_wcrfx(WCRFX)
PROPS = settings(max_examples=40, deadline=None,
                 suppress_health_check=[HealthCheck.function_scoped_fixture])
NUMBER = st.floats(-50.0, 50.0, allow_nan=False).map(lambda v: round(v, 6))


@PROPS
@given(k=st.integers(0, 7), axis=st.integers(0, 2), value=NUMBER)
def test_property_a_changed_anchor_is_read_as_written(k, axis, value):
    root = ET.fromstring(CABLES)
    cable = root.find("cable_set")[k]
    loc = next(a for a in cable.iter("attachment") if a.find("link").text.strip() == "0")
    xyz = loc.find("location").text.split()
    xyz[axis] = repr(value)
    loc.find("location").text = " ".join(xyz)
    text = ET.tostring(root, encoding="unicode")
    try:
        robot = read_caspr(BODIES, text)
    except InvalidInputError:  # e.g. an anchor on its attachment: refused, typed
        return
    np.testing.assert_array_equal(robot.cables[k].anchor, [float(v) for v in xyz])
    others = [i for i in range(8) if i != k]
    np.testing.assert_array_equal([robot.cables[i].anchor for i in others],
                                  [CASPR.cables[i].anchor for i in others])


@PROPS
@given(k=st.integers(0, 7), value=st.floats(-100.0, 5000.0, allow_nan=False))
def test_property_a_changed_winch_force_is_read_as_written_or_refused(k, value):
    names = re.findall(r'<winch name="([^"]+)"', WCRFX)
    text = WCRFX
    if names:  # every chain has its winch type: change the k-th type's f_max
        name = names[k % len(names)]
        text = re.sub(rf'(<winch name="{re.escape(name)}"[^>]*>\s*<cable[^>]*f_max=")[^"]*"',
                      lambda m: m.group(1) + repr(value) + '"', WCRFX, count=1)
    try:
        robot = read_wcrfx(text)
    except InvalidInputError:
        assert value <= max(c.tension_min for c in WIREX.cables) or not np.isfinite(value)
        return
    chains = ET.fromstring(text).findall("./robot/geometry/chain")
    winches = {w.get("name"): float(w.find("cable").get("f_max"))
               for w in ET.fromstring(text).findall("winch")}
    assert [c.tension_max for c in robot.cables] == [winches[ch.get("winchtype")] for ch in chains]


@PROPS
@given(which=st.sampled_from(["bodies", "cables", "wcrfx"]), pos=st.integers(0, 10**6),
       byte=st.integers(0, 255), how=st.sampled_from(["replace", "insert", "delete"]))
def test_property_a_mutated_byte_gives_a_robot_or_a_typed_error(tmp_path, which, pos, byte, how):
    src = {"bodies": BODIES, "cables": CABLES, "wcrfx": WCRFX}[which].encode()
    i = pos % len(src)
    data = {"replace": src[:i] + bytes([byte]) + src[i + 1:],
            "insert": src[:i] + bytes([byte]) + src[i:], "delete": src[:i] + src[i + 1:]}[how]
    f = tmp_path / f"m.{which}"
    f.write_bytes(data)
    try:
        if which == "wcrfx":
            robot = read_wcrfx(f)
        else:
            files = {"bodies": DATA / "IPAnema_1_bodies.xml", "cables": DATA / "IPAnema_1_cables.xml"}
            files[which] = f
            robot = read_caspr(files["bodies"], files["cables"])
    except CdprError:
        return
    assert isinstance(robot, Robot)


@PROPS
@given(which=st.sampled_from(["bodies", "cables", "wcrfx"]),
       encoding=st.sampled_from(["utf-8", "utf-8-sig", "utf-16", "utf-16-le", "latin-1"]))
def test_property_a_re_encoded_file_gives_the_same_robot(tmp_path, which, encoding):
    text = {"bodies": BODIES, "cables": CABLES, "wcrfx": WCRFX}[which]
    name = encoding.replace("-sig", "")
    if text.startswith("<?xml"):
        text = re.sub(r'encoding="[^"]*"', f'encoding="{name}"', text, count=1)
    else:
        text = f'<?xml version="1.0" encoding="{name}"?>\n' + text
    f = tmp_path / f"m.{which}"
    f.write_bytes(text.encode(encoding))
    if which == "wcrfx":
        assert read_wcrfx(f) == WIREX
    else:
        files = {"bodies": DATA / "IPAnema_1_bodies.xml", "cables": DATA / "IPAnema_1_cables.xml"}
        files[which] = f
        assert read_caspr(files["bodies"], files["cables"]) == CASPR
