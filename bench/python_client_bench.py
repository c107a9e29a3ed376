#!/usr/bin/python3
"""The Python client against scipy, side by side on the same data, in one run.

    /usr/bin/python3 bench/python_client_bench.py --smoothd build/server/smoothd \
        --frames 100000 --channels 132

(a) scipy.interpolate.make_lsq_spline in-process (fit and evaluation), B-spline with
    m = frames / 10 control points on the knots the server uses;
(b) smoothd.Client.smooth, BSpline(control_points=frames // 10), wire f64;
(c) the same, wire f32;
(d) smoothd.Client.smooth with filter none, wire f64: the transport alone, in GB/s (bytes up
    plus bytes down over the wall time).
Each the best of --repeat runs. The client-side phases: encode (array to request bytes), upload
(the call's start to the last request handed to gRPC), the wait from then to the first
response, decode (response bytes into the output array). Ratios b/a and c/a compare the
service with scipy on one core here.

--check (for CI, on small sizes) asserts ratios only, never absolute times: the none clip is not
more than --check-factor times slower than the B-spline on the same path, and f32 sends about
half the bytes of f64. The package is imported if installed, else pip-installed into a
temporary folder from clients/python (as its tests do).
"""

import argparse
import importlib
import json
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time

import numpy as np

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
RATE = 120.0


def import_smoothd(proto_dir, work):
    try:
        return importlib.import_module("smoothd")
    except ImportError:
        pass
    source = os.path.join(work, "src")
    shutil.copytree(os.path.join(REPO, "clients", "python"), source,
                    ignore=shutil.ignore_patterns("build", "*.egg-info", "__pycache__", "tests"))
    site = os.path.join(work, "site")
    subprocess.run([sys.executable, "-m", "pip", "install", "--no-deps", "--no-build-isolation",
                    "--no-index", "--quiet", "--disable-pip-version-check", "--target", site,
                    source], check=True, env=dict(os.environ, SMOOTHD_PROTO_DIR=proto_dir))
    sys.path.insert(0, site)
    return importlib.import_module("smoothd")


class Server:
    """smoothd on 127.0.0.1, port 0; the port from its JSON log's "listening" event."""

    def __init__(self, binary):
        self.proc = subprocess.Popen([binary, "--listen=127.0.0.1:0", "--log_rpcs=false"],
                                     stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL,
                                     stderr=subprocess.PIPE, text=True)
        deadline = time.monotonic() + 15
        for line in self.proc.stderr:
            try:
                event = json.loads(line)
            except ValueError:
                continue
            if event.get("event") == "listening":
                self.address = "127.0.0.1:%d" % event["port"]
                break
            if time.monotonic() > deadline:
                break
        else:
            raise SystemExit("smoothd did not start")

    def stop(self):
        self.proc.send_signal(signal.SIGTERM)
        try:
            self.proc.wait(10)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait()


def mocap_like(frames, channels, seed=1):
    """Random walks (the body's motion) plus 0.05 of white noise (the markers' jitter)."""
    rng = np.random.default_rng(seed)
    walk = np.cumsum(rng.standard_normal((frames, channels)) * 0.02, axis=0)
    return walk + 0.05 * rng.standard_normal((frames, channels))


def scipy_bspline(y, m, degree=3):
    """make_lsq_spline on the server's knots: clamped, m - p + 1 uniform breakpoints over
    [0, (n - 1) / rate], samples at f / rate; fitted on every column at once, evaluated."""
    from scipy.interpolate import make_lsq_spline

    n = len(y)
    t = np.arange(n) / RATE
    span = (n - 1) / RATE
    knots = np.r_[[0.0] * degree, np.linspace(0.0, span, m - degree + 1), [span] * degree]
    return make_lsq_spline(t, y, knots, k=degree)(t)


def best(runs, key):
    return min(runs, key=key)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0],
                                     epilog=__doc__.split("\n\n", 2)[2],
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--smoothd", default=os.path.join(REPO, "build", "server", "smoothd"),
                        help="the smoothd binary (started on a free port)")
    parser.add_argument("--proto-dir", default=os.path.join(REPO, "proto"),
                        help="the folder holding smoothd/v1/smoothd.proto (to install the "
                             "client when it is not importable)")
    parser.add_argument("--frames", type=int, default=12000, help="frames (default 12000)")
    parser.add_argument("--channels", type=int, default=132, help="channels (default 132)")
    parser.add_argument("--repeat", type=int, default=3,
                        help="runs of each, the best reported (default 3)")
    parser.add_argument("--check", action="store_true",
                        help="assert the ratios (exit 1 if one fails)")
    parser.add_argument("--check-factor", type=float, default=3.0,
                        help="--check: none may take at most this times the B-spline's time")
    args = parser.parse_args()

    work = tempfile.TemporaryDirectory(prefix="smoothd_bench_")
    smoothd = import_smoothd(os.path.abspath(args.proto_dir), work.name)
    server = Server(args.smoothd)
    try:
        return run(smoothd, server.address, args)
    finally:
        server.stop()
        work.cleanup()


def run(smoothd, address, args):
    n, c = args.frames, args.channels
    m = n // 10
    y = mocap_like(n, c)
    with smoothd.Client(address, timeout=600) as client:
        encodings = client.capabilities().sample_encodings
        client.smooth(y[:200], RATE, smoothd.NoFilter())  # Connect and warm up.
        rows = {}

        times = []
        for _ in range(args.repeat):
            start = time.perf_counter()
            reference = scipy_bspline(y, m)
            times.append(time.perf_counter() - start)
        rows["a"] = ("scipy make_lsq_spline, in-process", min(times), None)

        results = {}
        for key, label, filter, wire in [
                ("b", "Client.smooth BSpline, f64", smoothd.BSpline(control_points=m), "f64"),
                ("c", "Client.smooth BSpline, f32", smoothd.BSpline(control_points=m), "f32"),
                ("d", "Client.smooth none, f64", smoothd.NoFilter(), "f64")]:
            runs = [client.smooth(y, RATE, filter, wire=wire) for _ in range(args.repeat)]
            result = best(runs, key=lambda r: r.stats.wall_seconds)
            results[key] = result
            rows[key] = (label + " (%s)" % result.encoding, result.stats.wall_seconds,
                         result.stats)

    error = np.max(np.abs(results["b"].samples - reference)) / np.max(np.abs(reference))
    print("smoothd %s, sample encodings %s" % (address, ", ".join(
        e.replace("SAMPLE_ENCODING_", "") for e in encodings) or "none (repeated doubles)"))
    print("%d frames x %d channels = %.1f M samples (%.0f MB of doubles), m = %d\n"
          % (n, c, n * c / 1e6, n * c * 8 / 1e6, m))
    header = ("", "what", "wall s", "ns/sample", "MB up", "MB down", "GB/s", "encode s",
              "upload s", "1st resp s", "decode s")
    print("%-2s %-42s %7s %9s %6s %7s %5s %8s %8s %10s %8s" % header)
    for key, (label, wall, stats) in rows.items():
        cells = [key, label, "%.3f" % wall, "%.2f" % (wall / (n * c) * 1e9)]
        if stats is None:
            cells += [""] * 7
        else:
            moved = stats.bytes_sent + stats.bytes_received
            cells += ["%.1f" % (stats.bytes_sent / 1e6), "%.1f" % (stats.bytes_received / 1e6),
                      "%.2f" % (moved / wall / 1e9), "%.4f" % stats.encode_seconds,
                      "%.4f" % stats.upload_seconds, "%.4f" % stats.first_response_seconds,
                      "%.4f" % stats.decode_seconds]
        print("%-2s %-42s %7s %9s %6s %7s %5s %8s %8s %10s %8s" % tuple(cells))
    wall = {k: v[1] for k, v in rows.items()}
    print("\nb/a = %.2f   c/a = %.2f   d/b = %.2f   (B-spline f64 vs scipy: max rel. "
          "difference %.1e)" % (wall["b"] / wall["a"], wall["c"] / wall["a"],
                                wall["d"] / wall["b"], error))

    if not args.check:
        return 0
    failures = []
    if wall["d"] > args.check_factor * wall["b"]:
        failures.append("none took %.2fx the B-spline's time on the same path (limit %.1fx)"
                        % (wall["d"] / wall["b"], args.check_factor))
    if "SAMPLE_ENCODING_FLOAT32_LE" in encodings:
        ratio = rows["c"][2].bytes_sent / rows["b"][2].bytes_sent
        if not 0.45 < ratio < 0.55:
            failures.append("f32 sent %.2f of f64's bytes (expected about 0.5)" % ratio)
    if error > 1e-9:
        failures.append("the B-spline differs from scipy by %.1e (relative)" % error)
    for failure in failures:
        print("CHECK FAILED: " + failure)
    print("check: %s" % ("FAILED" if failures else "OK"))
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
