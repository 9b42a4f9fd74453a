"""Thesis figure 2-20 from the twin: A1's peak |acceleration| against the payload, per pose.

Each point is one PTP of the thesis grid (table 2-7) run on the emulated KR C4 and
derived as the thesis does (FFD + zero-phase Butterworth). Run it with the module
built (`./twin` builds it):

    python3 examples/python/figure_2_20.py --out figure_2_20.png [--csv peaks.csv] [--seed 1]

A file already there is refused, never overwritten.
"""
import argparse
import os
import sys
import tempfile

import kr210_twin as kt


def peaks(seed):
    """{pose: [(payload kg, peak |a| deg/s^2), ...]} for A1 over the thesis grid."""
    out = {}
    for pose in kt.poses:
        out[pose] = [(p, float(abs(kt.Robot(payload=p).ptp("A1", pose=pose, seed=seed).a[:, 0]).max()))
                     for p in kt.grid_payloads(pose)]
    return out


def write_new(path, write):
    """Writes through a temporary file beside `path`, renamed into place only when whole."""
    if os.path.exists(path):
        raise SystemExit(f"figure_2_20: {path} already exists: give another --out")
    folder = os.path.dirname(os.path.abspath(path))
    fd, temporary = tempfile.mkstemp(dir=folder, prefix=".figure_2_20.", suffix=os.path.splitext(path)[1])
    os.close(fd)
    try:
        write(temporary)
        mask = os.umask(0)
        os.umask(mask)
        os.chmod(temporary, 0o666 & ~mask)  # mkstemp's 0600 is for while it is being written
        os.replace(temporary, path)
    except BaseException:
        os.unlink(temporary)
        raise


def main(argv):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", required=True, help="the figure, PNG")
    parser.add_argument("--csv", help="also the points, CSV: pose,payload_kg,peak_a")
    parser.add_argument("--seed", type=int, default=1, help="the recordings' measurement noise")
    args = parser.parse_args(argv)
    for path in (args.out, args.csv):
        if path and os.path.exists(path):
            raise SystemExit(f"figure_2_20: {path} already exists: give another name")

    import matplotlib
    matplotlib.use("Agg")  # off-screen: no display needed
    import matplotlib.pyplot as plt

    points = peaks(args.seed)
    figure, axes = plt.subplots(figsize=(7, 4.5), dpi=120)
    for pose, rows in points.items():
        axes.plot([p for p, _ in rows], [a for _, a in rows], marker="o", label=pose)
    axes.set_xlabel("payload (kg)")
    axes.set_ylabel("A1 peak |a| (deg/s$^2$)")
    axes.set_title("A1: peak acceleration against payload, per pose (thesis figure 2-20)")
    axes.grid(True, alpha=0.3)
    axes.legend(title="pose")
    figure.tight_layout()
    write_new(args.out, lambda path: figure.savefig(path, format="png"))
    if args.csv:
        text = "pose,payload_kg,peak_a\n" + "".join(
            f"{pose},{p:g},{a:.3f}\n" for pose, rows in points.items() for p, a in rows)
        write_new(args.csv, lambda path: open(path, "w").write(text))
    for pose, rows in points.items():
        print(f"{pose:8s} " + " ".join(f"{p:g}:{a:.1f}" for p, a in rows))


if __name__ == "__main__":
    main(sys.argv[1:])
