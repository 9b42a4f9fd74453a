# Robot, PTP and program runs on the emulated controller, from Python.
import json

import numpy as np
import pytest

import kr210_twin as kt


def test_a_ptp_returns_views_of_the_recording_and_its_derivatives():
    m = kt.Robot(payload=76).ptp("A1", pose="transp", seed=3)
    n = len(m)
    assert m.time.shape == (n,) and m.position.shape == (n, 7)
    assert m.v.shape == m.a.shape == m.j.shape == (n, 7)
    assert m.joints == ["A1"] and m.dt == pytest.approx(0.004) and m.payload == 76
    np.testing.assert_allclose(np.diff(m.time), 0.004, atol=1e-12)
    # Views, not copies: read-only, and kept alive by the Motion.
    for a in (m.time, m.position, m.v, m.a, m.j):
        assert not a.flags.writeable and a.base is not None
        with pytest.raises(ValueError):
            a[0] = 1.0
    # A1 goes out to the pose table's target and back; the other axes stand.
    assert np.ptp(m.position[:, 0]) > 100
    assert np.abs(np.ptp(m.position[:, 1:], axis=0)).max() < 1e-3
    # The derivative is the position's: its integral over the run is the travel.
    out = np.argmax(np.abs(m.position[:, 0] - m.position[0, 0]))
    travelled = np.sum(m.v[:out, 0]) * m.dt
    assert travelled == pytest.approx(m.position[out, 0] - m.position[0, 0], rel=0.01)
    assert np.abs(m.v[:, 1:]).max() < 1.0


def test_the_same_seed_gives_the_same_run_and_another_seed_other_noise():
    r = kt.Robot(payload=36)
    a, b, c = r.ptp("A2", pose="conf1", seed=5), r.ptp("A2", pose="conf1", seed=5), r.ptp("A2", pose="conf1", seed=6)
    assert np.array_equal(a.position, b.position) and np.array_equal(a.j, b.j)
    assert not np.array_equal(a.position, c.position)


def test_a_view_outlives_the_names_of_its_motion():
    position = kt.Robot().ptp("A6").position
    first = position[0].copy()
    del position
    position = kt.Robot().ptp("A6").position
    assert np.array_equal(position[0], first)


def test_a_heavier_tool_is_slower_on_a1():
    light = kt.Robot(payload=0).ptp("A1")
    heavy = kt.Robot(payload=176).ptp("A1")
    assert np.abs(heavy.a[:, 0]).max() < np.abs(light.a[:, 0]).max()


def test_a_tool_from_a_file_or_a_dict_is_the_same_tool(source):
    path = source / "examples" / "tools" / "gripper_60kg.json"
    from_file = kt.Robot(tool=str(path))
    from_dict = kt.Robot(tool=json.loads(path.read_text()))
    assert from_file.tool == from_dict.tool and from_file.payload == from_file.tool["mass"]
    assert np.array_equal(from_file.ptp("A4").position, from_dict.ptp("A4").position)
    assert kt.Robot().tool is None and kt.Robot().payload == 76


def test_a_program_runs_its_steps(source):
    m = kt.Robot().program(str(source / "tests" / "programs" / "ten_steps.json"), seed=2)
    assert len(m.step_end) == 10 and m.step_end == sorted(m.step_end) and m.step_end[-1] <= len(m)
    assert len(m.joints) >= 2


@pytest.mark.parametrize(
    "make, message",
    [
        (lambda: kt.Robot(tool={"mass": 60, "x": 0, "y": 0, "z": 100, "a": 0, "b": 0, "c": 0, "jx": 1, "jy": 1, "jz": 1},
                          payload=5), "--tool and --payload"),
        (lambda: kt.Robot(tool="no_such_tool.json"), "no_such_tool.json"),
        (lambda: kt.Robot(tool=3), "tool: expected"),
        (lambda: kt.Robot(truth="nonsense"), "--truth"),
        (lambda: kt.Robot().ptp("A9"), "--joint"),
        (lambda: kt.Robot().ptp("A1", pose="upside_down"), "upside_down"),
        (lambda: kt.Robot().ptp("A1", target=[1e6]), "A1"),
        (lambda: kt.Robot().ptp("A1", cutoff_hz=-1), "derivation"),
        (lambda: kt.Robot(payload=60).program("x.json"), "own tool"),
        (lambda: kt.Robot().program("no_such_program.json"), "no_such_program.json"),
    ],
)
def test_bad_input_is_an_exception_with_the_command_lines_message(make, message):
    with pytest.raises((ValueError, RuntimeError)) as e:
        make()
    assert message in str(e.value) and "\n" not in str(e.value)
