# Limiters at a state and along a motion; the learned models trained and scored
# on a small grid (one axis, A5: its 34 motions record in about a second).
import json
import math
import xml.etree.ElementTree as ElementTree

import numpy as np
import pytest

import kr210_twin as kt

KEYS = ("velocity", "accel_pos", "accel_neg", "jerk")
# Few, shallow rounds: the tests check the wiring, not the fit.
QUICK = dict(joints="A5", models="linear,xgb", rounds=4, depth=4, threads=1, seed=3)


def transp_pose():
    return kt.Robot().ptp("A1", pose="transp").position[0].copy()


@pytest.fixture(scope="module")
def grid(tmp_path_factory):
    out = tmp_path_factory.mktemp("grid")
    summary = kt.record_grid(str(out), joints="A5", seed=1, jobs=2)
    assert summary["experiments"] == summary["recorded"] == 34
    return out


@pytest.fixture(scope="module")
def trained(grid, tmp_path_factory):
    model = tmp_path_factory.mktemp("models")
    return model, kt.train(data=str(grid), model=str(model), **QUICK)


def test_the_reference_limits_at_a_pose_fall_with_the_payload_and_keep_the_rated_velocity(source):
    q = transp_pose()
    light = kt.Limiter(kt.Robot(payload=0)).limits(q)
    heavy = kt.Limiter(kt.Robot(payload=176)).limits(q)
    assert set(light) == set(KEYS)
    for limits in (light, heavy):
        for key in KEYS:
            assert limits[key].shape == (7,) and np.all(np.isfinite(limits[key])) and np.all(limits[key] > 0)
    assert heavy["accel_pos"][0] < 0.95 * light["accel_pos"][0]
    assert heavy["jerk"][0] < light["jerk"][0]
    # The velocity limit is the URDF's rated one, in deg/s and E1 in mm/s.
    urdf = ElementTree.parse(source / "models" / "kr210_r2700_extra.urdf")
    rated = {j.get("name"): float(j.find("limit").get("velocity")) for j in urdf.iter("joint") if j.find("limit") is not None}
    expected = [math.degrees(rated[a]) for a in kt.axis_names[:6]] + [1000 * rated["E1"]]
    np.testing.assert_allclose(light["velocity"], expected, rtol=1e-12)
    np.testing.assert_array_equal(heavy["velocity"], light["velocity"])


def test_the_limits_at_rest_and_with_a_state_given_explicitly_are_the_same_on_the_nominal_cell():
    limiter = kt.Limiter(kt.Robot())
    q = transp_pose()
    at_rest = limiter.limits(q)
    zero = limiter.limits(list(q), v=[0.0] * 7, a=np.zeros(7))
    for key in KEYS:
        np.testing.assert_array_equal(at_rest[key], zero[key])
    assert limiter.name == "reference" and limiter.key == "reference"


def test_a_ptp_stays_within_the_reference_limits_along_it_and_rides_them():
    robot = kt.Robot(payload=76)
    m = robot.ptp("A1", seed=2)
    along = kt.Limiter(robot).along(m)
    for key in KEYS:
        assert along[key].shape == (len(m), 7) and np.all(along[key] > 0)
    a = m.a[:, 0]
    limit = np.where(a >= 0, along["accel_pos"][:, 0], along["accel_neg"][:, 0])
    # The derivation's filter rounds the corners a little; the PTP rides the limit.
    assert np.all(np.abs(a) <= 1.03 * limit)
    assert np.max(np.abs(a) / limit) > 0.9
    assert np.all(np.abs(m.v[:, 0]) <= 1.01 * along["velocity"][:, 0])
    # The pose changes along the motion and the limits with it.
    assert np.ptp(along["accel_pos"][:, 0]) > 0


def test_limits_along_a_motion_are_those_at_each_of_its_states():
    robot = kt.Robot(payload=36)
    m = robot.ptp("A2", seed=4)
    limiter = kt.Limiter(robot)
    along = limiter.along(m)
    for k in (0, len(m) // 3, len(m) - 1):
        at = limiter.limits(m.position[k], v=m.v[k], a=m.a[k])
        for key in KEYS:
            np.testing.assert_allclose(along[key][k], at[key], rtol=1e-12)


def test_a_program_is_asked_step_by_step_with_its_own_tool(source):
    path = source / "tests" / "programs" / "ten_steps.json"
    m = kt.Robot().program(str(path), seed=2)
    with pytest.raises(ValueError, match=r"^along: the motion's tool \(60 kg\) is not the one this Limiter's Robot declares \(76 kg\)"):
        kt.Limiter(kt.Robot()).along(m)
    limiter = kt.Limiter(kt.Robot(tool=json.loads(path.read_text())["tool"]))
    along = limiter.along(m)
    assert along["jerk"].shape == (len(m), 7)
    k = m.step_end[4]
    at = limiter.limits(m.position[k], v=m.v[k], a=m.a[k])
    np.testing.assert_allclose(along["accel_neg"][k], at["accel_neg"], rtol=1e-12)


def test_train_writes_every_axis_model_and_the_envelope(trained):
    model, summary = trained
    assert set(summary["axes"]) == {"A5"} and summary["model"] == str(model)
    axis = summary["axes"]["A5"]
    # Each recording is two motions, out and back.
    assert axis["motions"] == 68 and axis["rows"] > 1000
    for kind in ("linear", "xgb", "envelope"):
        assert (model / axis[kind]["file"].split(str(model) + "/")[1]).is_file()
    assert (model / "envelope" / "A5.json").is_file() and (model / "xgb" / "A5.json").is_file()
    assert not (model / "rf").exists()


def test_evaluate_returns_the_errors_of_the_saved_models(grid, trained, tmp_path):
    model, _ = trained
    predictions = tmp_path / "predictions"
    out = kt.evaluate(data=str(grid), model=str(model), predictions=str(predictions),
                      **{k: v for k, v in QUICK.items() if k != "threads"})
    # Truth and prediction of every test motion, per model.
    files = {kind: sorted(p.name for p in (predictions / kind / "A5").glob("*.csv")) for kind in ("linear", "xgb")}
    assert files["xgb"] and files["xgb"] == files["linear"]
    assert "sample,progress,v,v_pred" in (predictions / "xgb" / "A5" / files["xgb"][0]).read_text()
    for kind in ("linear", "xgb"):
        test = out["models"][kind]["A5"]["test"]
        for q in ("v", "a", "j"):
            assert test[q]["mae"] >= 0 and math.isfinite(test[q]["mae_pct"])
    # Shallow trees on four rounds still beat a line on a's profile.
    assert out["models"]["xgb"]["A5"]["train"]["a"]["mae"] < out["models"]["linear"]["A5"]["train"]["a"]["mae"]
    envelope = out["envelope"]["A5"]["test"]
    assert envelope["v"]["motions"] > 0 and 0 <= envelope["v"]["mae_pct"] < 20
    assert "test_data" not in out
    held_out = kt.evaluate(data=str(grid), model=str(model), test_data=str(grid), joints="A5", models="linear")
    assert held_out["test_data"] == str(grid)
    # Every motion is scored then, not only the test payloads'.
    assert held_out["envelope"]["A5"]["test"]["v"]["motions"] > envelope["v"]["motions"]


def test_the_same_seed_trains_the_same_models_and_the_options_act(grid, trained, tmp_path):
    model, _ = trained
    again = tmp_path / "again"
    kt.train(data=str(grid), model=str(again), **QUICK)
    for kind in ("xgb", "linear", "envelope"):
        assert (again / kind / "A5.json").read_bytes() == (model / kind / "A5.json").read_bytes()
    # The seed drives the trees' row and column sampling.
    other = tmp_path / "other"
    kt.train(data=str(grid), model=str(other), **dict(QUICK, seed=4))
    assert (other / "xgb" / "A5.json").read_bytes() != (model / "xgb" / "A5.json").read_bytes()
    # Evaluating with other training options than the models had refuses them as
    # stale: each option reaches the library.
    for other in (dict(rounds=5), dict(depth=5), dict(eta=0.2), dict(seed=4), dict(no_payload_transform=True),
                  dict(envelope_alpha=0.1), dict(envelope_gamma=2.0)):
        options = dict(QUICK, **other)
        del options["threads"]
        with pytest.raises(ValueError) as e:
            kt.evaluate(data=str(grid), model=str(model), **options)
        assert "stale" in str(e.value) and "A5" in str(e.value) and "\n" not in str(e.value), other
    cv = kt.train(data=str(grid), model=str(tmp_path / "cv"), cv=2, cv_by_payload=True, **QUICK)
    assert cv["axes"]["A5"]["xgb"]["cv_folds_by"] == "payload" and cv["axes"]["A5"]["xgb"]["cv_mae_pct"]["v"] >= 0


def test_a_learned_limiter_gives_finite_positive_limits_along_a_motion_of_its_axes(trained):
    model, _ = trained
    robot = kt.Robot(payload=36)
    m = robot.ptp("A5", seed=9)
    learned = kt.Limiter(robot, model=str(model))
    assert learned.name == "learned" and learned.key == "learned:" + str(model)
    along = learned.along(m)
    reference = kt.Limiter(robot).along(m)
    for key in KEYS:
        assert along[key].shape == (len(m), 7)
        assert np.all(np.isfinite(along[key][:, 4])) and np.all(along[key][:, 4] > 0)
    # Learned from the recordings, so from what the reference let through.
    assert np.median(along["accel_pos"][:, 4] / reference["accel_pos"][:, 4]) == pytest.approx(1, abs=0.25)
    # limits() is along the motion last begun: out, then (the other way) back.
    start = m.position[0].copy()
    target = start.copy()
    target[4] = m.position[np.argmax(np.abs(m.position[:, 4] - start[4])), 4]
    learned.begin_motion(start, target)
    out = learned.limits(start)
    learned.begin_motion(target, start)
    back = learned.limits(start)
    for key in KEYS:
        assert out[key][4] > 0 and back[key][4] > 0


def test_a_learned_limiter_refuses_what_its_models_do_not_cover(trained):
    model, _ = trained
    robot = kt.Robot()
    learned = kt.Limiter(robot, model=str(model))
    with pytest.raises(RuntimeError, match=r"^limits: state outside the model's range$"):
        learned.limits(transp_pose())
    with pytest.raises(RuntimeError, match=r"^along: begin_motion of PTP 1 of 2: state outside the model's range$"):
        learned.along(robot.ptp("A1"))
    q = transp_pose()
    with pytest.raises(RuntimeError, match=r"^begin_motion: invalid input$"):
        learned.begin_motion(q, [math.nan] + list(q[1:]))
    with pytest.raises(ValueError) as e:
        kt.Limiter(robot, model=str(model), robot_urdf="no_such_robot.urdf")
    assert str(e.value).startswith("model learned:" + str(model)) and "no_such_robot.urdf" in str(e.value)


@pytest.mark.parametrize(
    "call, error, message",
    [
        (lambda: kt.Limiter(kt.Robot()).limits([0, 0, 0]), ValueError, "q: expected 7 values (A1..A6, E1), got 3"),
        (lambda: kt.Limiter(kt.Robot()).limits(transp_pose(), v=[1.0] * 6), ValueError, "v: expected 7 values"),
        (lambda: kt.Limiter(kt.Robot()).limits([math.nan] * 7), RuntimeError, "limits: invalid input"),
        (lambda: kt.Limiter(kt.Robot()).limits(transp_pose(), v=[math.inf] * 7), RuntimeError, "limits: invalid input"),
        (lambda: kt.Limiter(kt.Robot(), model="no_such_models"), ValueError, "model learned:no_such_models"),
        (lambda: kt.Limiter(kt.Robot(), robot_urdf="x.urdf"), ValueError, "robot_urdf"),
        (lambda: kt.Limiter(kt.Robot(), model="."), ValueError, "model learned:.: .: no envelope files"),
        (lambda: kt.train(data="no_such_grid"), ValueError, "--data: no_such_grid is not a folder"),
        (lambda: kt.evaluate(data="no_such_grid"), ValueError, "--data: no_such_grid is not a folder"),
        (lambda: kt.train(models="linear,nonsense"), ValueError, "--models"),
        (lambda: kt.train(cv=1), ValueError, "--cv: expected 0 (off) or k >= 2, got 1"),
        (lambda: kt.train(rounds="many"), TypeError, "rounds: expected int, got str"),
        (lambda: kt.train(learning_rate=0.1), TypeError, "unexpected keyword argument 'learning_rate'"),
        (lambda: kt.train(test_data="x"), TypeError, "unexpected keyword argument 'test_data'"),
        (lambda: kt.evaluate(threads=2), TypeError, "unexpected keyword argument 'threads'"),
        (lambda: kt.record_grid("x", robot=kt.Robot(payload=5)), ValueError, "record_grid: the grid records its own"),
        (lambda: kt.record_grid("x", joints="A9"), ValueError, "--joint"),
    ],
)
def test_bad_input_is_an_exception_with_the_command_lines_message(call, error, message):
    with pytest.raises(error) as e:
        call()
    assert message in str(e.value) and "\n" not in str(e.value)


def test_bad_training_input_on_a_real_grid_names_the_field(grid, tmp_path):
    for kwargs, message in [
        (dict(joints="A9"), "--joint"),
        (dict(joints="A5", models="linear", calibrate_share=2.0), "calibrate_share"),
        (dict(joints="A5", models="linear", robot_urdf="no_such_robot.urdf"), "no_such_robot.urdf"),
    ]:
        with pytest.raises((ValueError, RuntimeError)) as e:
            kt.train(data=str(grid), model=str(tmp_path / "m"), **kwargs)
        assert message in str(e.value) and "\n" not in str(e.value)
    with pytest.raises(ValueError) as e:
        kt.evaluate(data=str(grid), model=str(tmp_path / "empty"), joints="A5", models="linear")
    assert "missing" in str(e.value) and "empty" in str(e.value) and "\n" not in str(e.value)


def test_the_conservative_models_options_act(grid, tmp_path):
    options = dict(data=str(grid), model=str(tmp_path / "m"), joints="A5", models="xgb_conservative", rounds=4,
                   depth=4, seed=3)
    kt.train(threads=1, **options)
    scored = kt.evaluate(**options)["models"]["xgb_conservative"]["A5"]
    assert 0 < scored["test_at_99"]["j"]["margin_factor"] and scored["test"]["j"]["conservative_share"] > 0.5
    for other in (dict(alpha=0.1), dict(gamma=2.0), dict(calibrate_share=0.9), dict(calibrate_folds=3),
                  dict(scale_quantile=0.5)):
        with pytest.raises(ValueError, match="stale"):
            kt.evaluate(**dict(options, **other))
