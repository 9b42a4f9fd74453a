"""What the Python path costs: a 7-axis PTP from Python against the same from the
command line, and a limits query per call.

    python3 python/benchmarks/bench_module.py [--repeat 20] [--twin build/apps/twin/twin] [--json]

Wall times from this process: Robot.ptp (the run, its recording and the derivation
of all seven axes) and `twin record` of the same motion as a child process (start-up,
the same run, the CSV written). A limits query: Limiter.limits at one state of that
motion, timed per call over --queries calls in batches of 100, against Limiter.along,
the same per sample along the whole motion. p50 / p99 / max over --repeat runs; the
machine should be quiet.
"""
import argparse
import json
import os
import subprocess
import sys
import tempfile
import time

import kr210_twin as kt

# The synchronized 7-axis PTP `twin bench` times (176 kg, and back).
START = [-90, -120, 110, -90, -60, -90, -4000]
TARGET = [90, -60, 60, 90, 60, 90, -2000]
JOINTS = "A1,A2,A3,A4,A5,A6,E1"


def percentiles(samples):
    s = sorted(samples)
    pick = lambda share: s[min(len(s) - 1, int(round(share * (len(s) - 1))))]
    return {"p50": pick(0.5), "p99": pick(0.99), "max": s[-1], "runs": len(s)}


def timed(call, repeat):
    out = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        call()
        out.append(time.perf_counter() - t0)
    return percentiles(out)


def main(argv):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=20)
    parser.add_argument("--queries", type=int, default=20000, help="limits calls timed")
    parser.add_argument("--twin", default=os.path.join("build", "apps", "twin", "twin"), help="the built program")
    parser.add_argument("--json", action="store_true", help="one JSON line")
    args = parser.parse_args(argv)
    if args.repeat < 1 or args.queries < 100:
        raise SystemExit("bench_module: expected --repeat >= 1 and --queries >= 100")
    if not os.access(args.twin, os.X_OK):
        raise SystemExit(f"bench_module: --twin: {args.twin} is not an executable (build it with ./twin)")

    robot = kt.Robot(payload=176)
    ptp = lambda: robot.ptp(JOINTS, start_pose=START, target=TARGET, seed=1)
    motion = ptp()  # warm: the first run loads the robot model
    results = {"motion_s": float(motion.time[-1]), "python_ptp_s": timed(ptp, args.repeat)}

    limiter = kt.Limiter(robot)
    middle = len(motion) // 2
    q, v, a = (list(map(float, x[middle])) for x in (motion.position, motion.v, motion.a))
    per_call = []
    for _ in range(args.queries // 100):
        t0 = time.perf_counter()
        for _ in range(100):
            limiter.limits(q, v, a)
        per_call.append((time.perf_counter() - t0) / 100)
    results["limits_call_s"] = percentiles(per_call)
    results["along_per_sample_s"] = percentiles(
        [t / len(motion) for t in (timed(lambda: limiter.along(motion), 1)["max"] for _ in range(args.repeat))])

    with tempfile.TemporaryDirectory() as folder:
        runs = iter(range(args.repeat))
        command = lambda: [args.twin, "record", "--joint", JOINTS, "--payload", "176", "--seed", "1",
                           "--start-pose", ",".join(map(str, START)), "--target", ",".join(map(str, TARGET)),
                           "--out", os.path.join(folder, f"run{next(runs)}.csv")]
        results["command_line_record_s"] = timed(lambda: subprocess.run(command(), check=True, capture_output=True),
                                                 args.repeat)
    if args.json:
        print(json.dumps(results))
        return
    print(f"7-axis PTP, 176 kg, {results['motion_s']:.2f} s of motion, {args.repeat} runs each")
    for key, label, unit, scale in (("python_ptp_s", "Robot.ptp from Python", "ms", 1e3),
                                    ("command_line_record_s", "twin record, a child process", "ms", 1e3),
                                    ("limits_call_s", "Limiter.limits, per call", "us", 1e6),
                                    ("along_per_sample_s", "Limiter.along, per sample", "us", 1e6)):
        p = results[key]
        print(f"  {label:32s} p50 {p['p50'] * scale:8.1f} {unit}  p99 {p['p99'] * scale:8.1f} {unit}  "
              f"max {p['max'] * scale:8.1f} {unit}")


if __name__ == "__main__":
    main(sys.argv[1:])
