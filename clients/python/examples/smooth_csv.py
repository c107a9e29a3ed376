#!/usr/bin/python3
"""Smooths a motion-capture clip with smoothd's B-spline and plots one channel, raw vs smoothed.

The input is either
  - a CSV file: a header row of channel names, then one row a frame; an optional first column
    named "time" (seconds) gives the frame rate; an empty cell or "nan" is a missing sample; or
  - an array exported from C3D (e.g. with ezc3d or c3d: point data reshaped to frames x
    channels): a .npy file holding that 2-D array, or a .npz file with "samples" (2-D) and
    optionally "names" (one string a channel) and "frame_rate".

Writes the smoothed clip as CSV (--output) and a PNG of one channel (--plot), prints the
per-channel %SM1 and the review flags. Needs a running smoothd (--server).

Example:
    /usr/bin/python3 smooth_csv.py markers.csv --output smooth.csv --plot rz.png \\
        --channel root.RZ --control-points-per-second 20
"""

import argparse
import csv
import os
import sys

import numpy as np


def read_clip(path, frame_rate):
    """(samples, names, frame_rate) from a CSV, .npy or .npz file."""
    extension = os.path.splitext(path)[1].lower()
    if extension == ".npy":
        samples = np.load(path)
        return _two_d(samples, path), ["c%d" % i for i in range(samples.shape[1])], frame_rate
    if extension == ".npz":
        archive = np.load(path)
        samples = _two_d(archive["samples"], path)
        names = ([str(n) for n in archive["names"]] if "names" in archive
                 else ["c%d" % i for i in range(samples.shape[1])])
        rate = float(archive["frame_rate"]) if "frame_rate" in archive else frame_rate
        return samples, names, rate
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    if len(rows) < 2:
        raise SystemExit("%s: a header row and at least one frame are needed" % path)
    names, body = [n.strip() for n in rows[0]], rows[1:]
    for line, row in enumerate(body, start=2):
        if len(row) != len(names):
            raise SystemExit("%s:%d: %d values for %d columns" % (path, line, len(row),
                                                                  len(names)))
    values = np.array([[float(v) if v.strip() else np.nan for v in row] for row in body])
    if names[0].lower() == "time":
        if len(values) > 1:
            frame_rate = (len(values) - 1) / (values[-1, 0] - values[0, 0])
        values, names = values[:, 1:], names[1:]
    return values, names, frame_rate


def _two_d(samples, path):
    if samples.ndim != 2:
        raise SystemExit("%s: expected a frames x channels array, got shape %s"
                         % (path, samples.shape))
    return np.asarray(samples, dtype=np.float64)


def write_csv(path, samples, names):
    with open(path, "w", newline="") as f:
        writer = csv.writer(f)
        writer.writerow(names)
        writer.writerows([repr(float(v)) for v in row] for row in samples)


def plot(path, raw, smooth, frame_rate, name, filter_text):
    import matplotlib

    matplotlib.use("Agg")  # Files only: no display needed.
    import matplotlib.pyplot as plt

    t = np.arange(len(raw)) / frame_rate
    figure, axes = plt.subplots(figsize=(10, 4))
    axes.plot(t, raw, ".", markersize=2, color="0.6", label="raw")
    axes.plot(t, smooth, "-", linewidth=1.2, color="C0", label="smoothed (%s)" % filter_text)
    axes.set_xlabel("time (s)")
    axes.set_ylabel(name)
    axes.legend(loc="best")
    figure.tight_layout()
    figure.savefig(path, dpi=120)
    plt.close(figure)


def main(argv=None):
    parser = argparse.ArgumentParser(
        description=__doc__.split("\n\n")[0],
        epilog=__doc__[__doc__.index("The input"):],
        formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("input", help="the clip: .csv, or .npy / .npz exported from C3D")
    parser.add_argument("--output", help="write the smoothed clip here, as CSV")
    parser.add_argument("--plot", help="write a PNG of --channel, raw vs smoothed, here")
    parser.add_argument("--channel", help="the channel to plot (default: the first)")
    parser.add_argument("--frame-rate", type=float, default=120.0,
                        help="frames per second when the file gives none (default 120)")
    group = parser.add_mutually_exclusive_group()
    group.add_argument("--control-points", type=int,
                       help="the B-spline's control points m (default: 20 a second)")
    group.add_argument("--control-points-per-second", type=float,
                       help="control points per second of clip")
    parser.add_argument("--server", default=os.environ.get("SMOOTHD_SERVER", "127.0.0.1:50051"),
                        help="smoothd's address, or several replicas a,b (default "
                             "$SMOOTHD_SERVER, else 127.0.0.1:50051)")
    parser.add_argument("--wire", default="f64", choices=["f64", "f32", "double"],
                        help="sample encoding on the wire (default f64)")
    parser.add_argument("--tls-ca", help="PEM CA file: connect over TLS")
    parser.add_argument("--token-file", help="file holding a bearer token")
    args = parser.parse_args(argv)

    import smoothd  # After parsing, so that --help works without the package.

    samples, names, frame_rate = read_clip(args.input, args.frame_rate)
    if args.control_points is not None:
        spline = smoothd.BSpline(control_points=args.control_points)
        filter_text = "B-spline, m = %d" % args.control_points
    else:
        per_second = args.control_points_per_second or 20.0
        spline = smoothd.BSpline(control_points_per_second=per_second)
        filter_text = "B-spline, %g control points/s" % per_second
    token = None
    if args.token_file:
        with open(args.token_file) as f:
            token = f.readline().strip()
    try:
        with smoothd.Client(args.server, tls_ca=args.tls_ca, token=token, timeout=300) as client:
            result = client.smooth(samples, frame_rate, spline, channels=names, wire=args.wire)
    except smoothd.Error as error:
        print("smooth_csv: %s" % error, file=sys.stderr)
        return 3

    for channel in result.channels:
        print("%-24s m = %4d  %%SM1 = %6.2f  %%SM2 = %6.2f%s" % (
            channel.name, channel.control_points, channel.metrics.pct_sm1,
            channel.metrics.pct_sm2, "  (review)" if channel.metrics.needs_review else ""))
    if args.output:
        write_csv(args.output, result.samples, names)
    if args.plot:
        name = args.channel or names[0]
        if name not in names:
            raise SystemExit("--channel %s: the clip's channels are %s" % (name, ", ".join(names)))
        c = names.index(name)
        plot(args.plot, samples[:, c], result.samples[:, c], frame_rate, name, filter_text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
