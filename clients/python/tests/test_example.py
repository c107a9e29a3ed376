"""examples/smooth_csv.py, run as a user would: a small CSV in, a CSV and a PNG out."""

import csv
import os
import subprocess
import sys

import numpy as np

import harness
from clips import RATE, noisy_clip
from conftest import require

EXAMPLE = os.path.join(harness.PACKAGE_DIR, "examples", "smooth_csv.py")


def _run(args, site, timeout=120):
    env = dict(os.environ, PYTHONPATH=site, MPLBACKEND="Agg")
    return subprocess.run([sys.executable, EXAMPLE] + args, env=env, capture_output=True,
                          text=True, timeout=timeout)


def test_help_documents_the_inputs():
    done = _run(["--help"], "")
    assert done.returncode == 0, done.stderr
    for words in ("C3D", "--control-points", "--plot", "header row"):
        assert words in done.stdout


def test_smooths_a_csv_and_writes_the_plot(server, pytestconfig, tmp_path):
    require("matplotlib")
    y = noisy_clip(240, 2)
    y[30, 1] = np.nan
    source = tmp_path / "clip.csv"
    with open(source, "w", newline="") as f:
        writer = csv.writer(f)
        writer.writerow(["time", "root.TX", "root.RZ"])
        for i, row in enumerate(y):
            writer.writerow([i / RATE] + ["" if np.isnan(v) else repr(v) for v in row])
    png, out = tmp_path / "rz.png", tmp_path / "smooth.csv"
    done = _run([str(source), "--server", server.address, "--channel", "root.RZ",
                 "--control-points", "24", "--plot", str(png), "--output", str(out)],
                pytestconfig.smoothd_site)
    assert done.returncode == 0, done.stderr
    assert "root.RZ" in done.stdout and "m =   24" in done.stdout
    with open(png, "rb") as f:
        assert f.read(8) == b"\x89PNG\r\n\x1a\n"  # The PNG signature.
    with open(out, newline="") as f:
        rows = list(csv.reader(f))
    assert rows[0] == ["root.TX", "root.RZ"] and len(rows) == 241
    assert all(v != "nan" for v in rows[31])  # The gap was filled.
