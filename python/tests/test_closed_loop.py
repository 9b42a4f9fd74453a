# The closed loop from Python: plan() as `twin plan`, and Planner stepped cycle by
# cycle with bounds from a Python callable. Short A6 motions (340 deg, ~3.4 s of
# twin time, a fraction of a second each) keep the file fast.
import threading
import time

import numpy as np
import pytest

import kr210_twin as kt

A6 = dict(joints="A6", pose="transp")


@pytest.fixture(scope="module")
def robot():
    return kt.Robot(payload=76)


@pytest.fixture(scope="module")
def oracle(robot):
    return kt.plan(robot, bounds="oracle", seed=3, **A6)


def limits_along(trace, pick, factor):
    """One constant row of velocity, accel_pos, accel_neg, jerk for every axis,
    from the true limits the trace holds along the motion (KUKA units)."""
    row = np.array([pick(trace["v_bound"]), pick(trace["a_upper"]), pick(-trace["a_lower"]), pick(trace["j_bound"])])
    return np.tile(row * factor, (7, 1))


def test_safe_brake_reaches_the_target_without_a_stop(oracle):
    s = oracle.summary
    assert s["reached"] and s["stops"] == 0 and s["stop_reasons"] == [] and s["planner_result"] == "finished"
    assert s["final_error"] < 1e-3 and s["max_limit_ratio"] <= 1.0
    assert 1.0 < s["time_ratio"] < 1.1 and s["time_to_target"] == pytest.approx(s["time_ratio"] * s["ptp_time"])
    # The summary is the run's: its final position is the last measured one, at the target.
    np.testing.assert_allclose([s["final_position"][a] for a in kt.axis_names], oracle.positions[-1], atol=1e-9)
    assert oracle.positions[-1, 5] == pytest.approx(oracle.trace["target"][0, 0], abs=1e-3)
    assert s["cycles"] == len(oracle.cycle_us) == len(oracle.time)


def test_the_trace_is_views_of_consistent_shapes(oracle):
    tr = oracle.trace
    n = len(tr["t"])
    assert oracle.joints == ["A6"] and n > 500
    for name in ("q", "v", "a", "j", "q_measured", "v_bound", "a_upper", "a_lower", "j_bound", "target"):
        assert tr[name].shape == (n, 1), name
    assert tr["stop"].shape == tr["braking"].shape == (n,) and tr["stop"].dtype == bool
    assert not tr["stop"].any() and not tr["braking"].any()
    assert oracle.positions.shape[1] == 7 and len(oracle.positions) >= n
    for a in (tr["t"], tr["q"], tr["j_bound"], oracle.positions, oracle.time, oracle.cycle_us, tr["stop"]):
        assert not a.flags.writeable
        with pytest.raises(ValueError):
            a[0] = 1
    for a in (tr["t"], tr["q"], oracle.positions, oracle.time):
        assert a.base is not None  # a view of the run's buffer
    # The command's v is its position's difference, one 4 ms cycle apart.
    np.testing.assert_allclose(np.diff(tr["q"][:, 0]) / 0.004, tr["v"][1:, 0], atol=1e-6)
    assert np.all(np.abs(tr["v"][:, 0]) <= tr["v_bound"][:, 0] + 1e-9)


def test_the_trace_file_holds_the_same_rows(robot, oracle, tmp_path):
    path = tmp_path / "trace.csv"
    run = kt.plan(robot, bounds="oracle", seed=3, trace=str(path), **A6)
    lines = [line for line in path.read_text().splitlines() if not line.startswith("#")]
    header = lines[0].split(",")
    rows = np.array([[float(x) for x in line.split(",")] for line in lines[1:]])
    assert rows.shape == (len(run.trace["t"]), len(header))
    column = {name: rows[:, k] for k, name in enumerate(header)}
    np.testing.assert_allclose(column["t"], run.trace["t"], atol=1e-3)
    for name, digits in (("q", 6), ("v", 5), ("j_bound", 3), ("target", 6)):
        np.testing.assert_allclose(column[name], run.trace[name][:, 0], atol=10.0**-digits)
    assert np.array_equal(column["stop"] == 1, run.trace["stop"])


def test_the_same_seed_gives_the_same_run(robot, oracle):
    again = kt.plan(robot, bounds="oracle", seed=3, **A6)
    untimed = lambda s: {k: v for k, v in s.items() if not k.startswith("cycle_us")}  # noqa: E731 (wall clock)
    assert untimed(again.summary) == untimed(oracle.summary)
    assert np.array_equal(again.positions, oracle.positions) and np.array_equal(again.trace["j"], oracle.trace["j"])
    # The seed draws the monitor's jitter: what it measures when it stops a motion.
    above = limits_along(oracle.trace, np.max, 1.5)
    reasons = [kt.plan(robot, bounds=lambda q, v: above, seed=seed, **A6).summary["stop_reasons"] for seed in (3, 3, 4)]
    assert reasons[0] == reasons[1] and reasons[0] != reasons[2]


def test_options_act(robot, oracle, tmp_path):
    slow = kt.plan(robot, bounds="oracle", seed=3, margin=0.5, **A6)
    assert slow.summary["reached"] and slow.summary["time_to_target"] > 1.3 * oracle.summary["time_to_target"]
    short = kt.plan(robot, bounds="oracle", seed=3, joints="A6", start=[0], target=[30])
    assert short.summary["final_position"]["A6"] == pytest.approx(30, abs=1e-3)
    late = kt.plan(robot, bounds="oracle", seed=3, latency=2, **A6)
    assert late.positions.shape[0] < oracle.positions.shape[0]  # settles 5 cycles sooner
    smooth = [kt.plan(robot, planner="ceres-horizon", bounds="oracle", jerk_weight=w, **A6).summary["jerk_rms"]
              for w in (None, 10.0)]
    assert smooth[1] < 0.9 * smooth[0]
    recording = tmp_path / "run.csv"
    kt.plan(robot, bounds="oracle", recording=str(recording), **A6)
    assert recording.read_text().startswith("# twin-recording") and "# joints: A6" in recording.read_text()


def test_the_loop_releases_the_gil(robot):
    inside = []
    ticks = []

    def worker():
        start = time.monotonic()
        kt.plan(robot, bounds="oracle", **A6)
        inside.extend([start, time.monotonic()])

    t = threading.Thread(target=worker)
    t.start()
    while t.is_alive():
        ticks.append(time.monotonic())
    t.join()
    assert sum(inside[0] < x < inside[1] for x in ticks) > 100


def test_true_python_bounds_let_the_motion_finish(robot, oracle):
    truth = limits_along(oracle.trace, np.min, 1.0)
    seen = []

    def bounds(q, v):
        assert q.shape == v.shape == (7,)
        seen.append(q[5])
        return truth

    run = kt.plan(robot, bounds=bounds, seed=3, **A6)
    s = run.summary
    assert s["reached"] and s["stops"] == 0 and s["max_limit_ratio"] <= 1.0
    # Asked along the path at the start (deg, KUKA units), from -340 to 340.
    assert len(seen) > 100 and min(seen) == pytest.approx(-340) and max(seen) == pytest.approx(340)
    # A6's true limits are the same along this path: the same motion as the oracle's.
    assert s["time_to_target"] == pytest.approx(oracle.summary["time_to_target"], rel=0.01)


@pytest.mark.parametrize("planner", ["ceres-horizon", "follow"])
def test_every_planner_that_plans_from_limits_takes_python_bounds(robot, oracle, planner):
    truth = limits_along(oracle.trace, np.min, 1.0)
    calls = []
    run = kt.plan(robot, planner=planner, bounds=lambda q, v: calls.append(1) or truth, seed=3, **A6)
    assert run.summary["reached"] and run.summary["stops"] == 0 and len(calls) > 0


def test_python_bounds_above_the_truth_make_the_monitor_stop(robot, oracle):
    above = limits_along(oracle.trace, np.max, 1.5)
    run = kt.plan(robot, bounds=lambda q, v: above, seed=3, **A6)
    s = run.summary
    assert not s["reached"] and s["stops"] == 1 and "the limit" in s["stop_reasons"][0]
    assert run.trace["stop"].sum() == 1 and run.trace["braking"].any()
    # Without the monitor nothing stops it: the trace shows it past the true limits.
    unwatched = kt.plan(robot, bounds=lambda q, v: above, seed=3, monitor=False, **A6).summary
    assert unwatched["stops"] == 0 and unwatched["max_limit_ratio"] > 1.2


def test_an_exception_in_the_callable_propagates(robot):
    def broken(q, v):
        raise KeyError("my predictor")

    with pytest.raises(KeyError, match="my predictor"):
        kt.plan(robot, bounds=broken, **A6)
    p = kt.Planner(robot, "safe-brake", broken, joints="A6")
    with pytest.raises(KeyError, match="my predictor"):
        p.begin()
    assert p.result == "bounds source failed"  # explicit, and the error raised once
    assert p.step()[0] == "bounds source failed"


def test_a_planner_steps_from_python_to_the_target(robot, oracle):
    truth = limits_along(oracle.trace, np.min, 1.0)
    p = kt.Planner(robot, "safe-brake", lambda q, v: truth, joints="A6")
    assert p.begin(start=[0], target=[60]) == "working" and p.bounds_calls > 100
    status, states = "working", []
    while status == "working" and len(states) < 5000:
        status, state = p.step()
        states.append(state)
    states = np.array(states)
    assert status == "finished" and p.cycles == len(states) and p.name == "safe-brake"
    assert states.shape[1:] == (7, 4)
    assert states[-1, 5, 0] == pytest.approx(60, abs=1e-9) and states[-1, 5, 1] == pytest.approx(0, abs=1e-9)
    assert np.abs(states[:, 5, 1]).max() <= truth[5, 0] and np.ptp(states[:, :5, 0], axis=0).max() < 1e-9
    # Begin again: a new motion, from the start.
    assert p.begin(start=[60], target=[0]) == "working" and p.state[5, 0] == pytest.approx(60)


@pytest.mark.parametrize(
    "call, error, message",
    [
        (lambda r: kt.plan(r, planner="nope", **A6), ValueError, '--planner: expected safe-brake'),
        (lambda r: kt.plan(r, bounds="nah", **A6), ValueError, '--bounds: expected oracle'),
        (lambda r: kt.plan(r, bounds=3, **A6), ValueError, "--bounds: expected oracle, artificial, real or a callable"),
        (lambda r: kt.plan(r, target=[1, 2], **A6), ValueError, "--target: expected 1 values, got 2"),
        (lambda r: kt.plan(r, target=[float("nan")], bounds="oracle", **A6), ValueError, "--target: A6 = nan"),
        (lambda r: kt.plan(r, margin=float("nan"), bounds="oracle", **A6), ValueError, "--margin"),
        (lambda r: kt.plan(r, jitter=float("inf"), bounds="oracle", **A6), ValueError, "--jitter"),
        (lambda r: kt.plan(r, model="no_models_here", **A6), ValueError, "no_models_here"),
        (lambda r: kt.plan(r, planner="thesis-one-step", bounds=lambda q, v: None, **A6), ValueError,
         "a callable gives limits"),
        (lambda r: kt.plan(r, bounds=lambda q, v: np.ones((3, 3)), **A6), ValueError, "expected 7 rows"),
        (lambda r: kt.plan(r, bounds=lambda q, v: np.full((7, 3), np.nan), **A6), ValueError,
         "A1 velocity: expected a finite limit"),
        (lambda r: kt.plan(r, bounds=lambda q, v: np.tile([60.0, 150.0, 0.0], (7, 1)), **A6), RuntimeError,
         "the caller's bounds failed before the first cycle: limits gave A6's jerk 0 deg/s"),
        (lambda r: kt.Planner(r, "nope", lambda q, v: None), ValueError, "--planner: expected"),
        (lambda r: kt.Planner(r, "safe-brake", lambda q, v: None).step(), RuntimeError, "begin"),
        (lambda r: kt.Planner(r, "safe-brake", lambda q, v: None, joints="A6").begin(target=[400]), ValueError,
         "--target: A6"),
    ],
)
def test_bad_inputs_raise_the_command_lines_message(robot, call, error, message):
    with pytest.raises(error, match=message.replace("(", r"\(")):
        call(robot)
