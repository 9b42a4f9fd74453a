# The example that draws thesis figure 2-20 from the twin.
import subprocess
import sys

import pytest


def run_example(source, *args):
    return subprocess.run([sys.executable, str(source / "examples" / "python" / "figure_2_20.py"), *args],
                          capture_output=True, text=True, timeout=300)


def test_figure_2_20_draws_every_grid_motion_and_never_overwrites(source, tmp_path):
    figure, points = tmp_path / "f.png", tmp_path / "f.csv"
    done = run_example(source, "--out", str(figure), "--csv", str(points))
    assert done.returncode == 0, done.stderr
    assert figure.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    rows = points.read_text().splitlines()
    assert rows[0] == "pose,payload_kg,peak_a" and len(rows) == 1 + 11 + 6 + 11 + 6  # table 2-7
    peak = {(r.split(",")[0], float(r.split(",")[1])): float(r.split(",")[2]) for r in rows[1:]}
    # Thesis section 2-4: a heavier payload lowers A1's peak acceleration in every pose.
    for pose in ("transp", "shorter", "conf1", "conf2"):
        assert peak[(pose, 176.0)] < peak[(pose, 0.0)]
    assert set(tmp_path.iterdir()) == {figure, points}  # no temporary file left
    before = figure.read_bytes()
    again = run_example(source, "--out", str(figure))
    assert again.returncode != 0 and "already exists" in again.stderr
    assert figure.read_bytes() == before


def test_grid_payloads_are_table_2_7s():
    import kr210_twin as kt
    assert kt.poses == ["transp", "shorter", "conf1", "conf2"]
    assert kt.grid_payloads("conf2") == [0, 6, 36, 76, 126, 176]
    with pytest.raises(ValueError, match="unknown pose"):
        kt.grid_payloads("sideways")
