"""Property: every robot that ``save`` accepts, ``load`` reads back equal (hypothesis)."""

import math

import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from cdpr import Cable, CdprError, CompliantActuator, InvalidInputError, Platform, Pose, Robot
from cdpr.io import dumps, load, loads, save

# any text but lone surrogates (not representable in UTF-8): control characters included
TEXT = st.text(st.characters(blacklist_categories=("Cs",)), max_size=12)
NAME = TEXT.filter(lambda s: s.strip() != "")
COORD = st.floats(-10.0, 10.0, allow_nan=False, allow_infinity=False)
VEC = st.lists(COORD, min_size=3, max_size=3)
POS = st.floats(1e-6, 1e4, allow_nan=False, allow_infinity=False)
NONNEG = st.one_of(st.just(0.0), POS)
ANGLE = st.floats(-math.pi, math.pi, allow_nan=False)


@st.composite
def cables(draw, name):
    tmax = draw(POS)
    return Cable(name, draw(VEC), draw(VEC), tension_min=draw(st.floats(0.0, tmax)),
                 tension_max=tmax, EA=draw(POS), pulley_radius=draw(NONNEG))


@st.composite
def actuators(draw, name):
    lo = draw(st.floats(0.0, 1.0))
    return CompliantActuator(
        name, draw(VEC), draw(VEC), draw(VEC), rod_axis=draw(VEC), rod_length=draw(POS),
        mass_EE2=draw(NONNEG), mass_C=draw(NONNEG), EA_B=draw(POS), EA_D=draw(POS),
        lD0=draw(POS), kA=draw(POS), lA0=draw(NONNEG), spring_range=(lo, lo + draw(POS)),
        F_enc=draw(NONNEG), tension_max=draw(POS), pulley_radius=draw(NONNEG))


@st.composite
def robots(draw):
    names = draw(st.lists(NAME, min_size=1, max_size=4, unique=True))
    n_act = draw(st.integers(0, min(2, len(names))))
    try:
        acts = [draw(actuators(n)) for n in names[:n_act]]
        cabs = [draw(cables(n)) for n in names[n_act:]]
        pose = Pose.from_euler(draw(VEC), [draw(ANGLE) for _ in range(3)])
        platform = Platform(draw(NONNEG), draw(VEC), [draw(NONNEG) for _ in range(3)], pose)
        gravity = draw(st.one_of(st.just([0.0, 0.0, -9.81]), VEC))
        return Robot(draw(NAME), tuple(cabs), platform, tuple(acts), gravity=gravity,
                     description=draw(TEXT), source=draw(TEXT))
    except InvalidInputError:
        assume(False)


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.filter_too_much,
                                                                 HealthCheck.too_slow])
@given(robot=robots())
def test_load_reads_back_everything_save_writes(robot, tmp_path_factory):
    try:
        path = save(robot, tmp_path_factory.mktemp("rt") / "robot.toml")
    except CdprError:  # save may refuse, with a typed error only
        return
    assert load(path) == robot
    assert loads(dumps(robot)) == robot


@pytest.mark.parametrize("name", ["tab\there", "bell\x07", "del\x7f", "nul\x00", "cr\r\nlf",
                                  'quote " and \\ backslash', "\x1b[31mred"])
def test_names_with_control_characters_round_trip(name):
    robot = Robot(name, (Cable(name + "!", [0, 0, 1], [0, 0, 0]),),
                  Platform(1.0, [0, 0, 0], [0, 0, 0], Pose.from_euler([0, 0, 0])),
                  description=name)
    back = loads(dumps(robot))
    assert back == robot
    assert back.name == name and back.cables[0].name == name + "!"


def test_nearly_horizontal_rod_is_refused_by_the_constructor_not_by_load():
    act = dict(rod_length=0.26, mass_EE2=0.3, lD0=0.222)
    pf = Platform(0.4, [0, 0, 0], [0, 0, 0], Pose.from_euler([0, 0, 0]))
    with pytest.raises(InvalidInputError) as info:
        Robot("r", (), pf, (CompliantActuator("a", [0, 0, 1], [0, 0, 0], [0, 0, 0],
                                               rod_axis=[1.0, 0.0, -1e-17], **act),))
    assert info.value.name == "actuators[0].rod_axis"
    ok = Robot("r", (), pf, (CompliantActuator("a", [0, 0, 1], [0, 0, 0], [0, 0, 0],
                                               rod_axis=[1.0, 0.0, -1e-6], **act),))
    assert loads(dumps(ok)) == ok


def test_lone_surrogate_is_refused_with_a_typed_error():
    robot = Robot("bad\ud800", (Cable("c", [0, 0, 1], [0, 0, 0]),),
                  Platform(1.0, [0, 0, 0], [0, 0, 0], Pose.from_euler([0, 0, 0])))
    with pytest.raises(InvalidInputError):
        dumps(robot)
