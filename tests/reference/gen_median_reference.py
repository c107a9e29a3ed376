#!/usr/bin/python3
"""Writes median_scipy_reference.txt: scipy's running medians for
tests/core/filters/running_median_test.cc.

Run with Debian's interpreter (it has numpy and scipy), from anywhere:

    /usr/bin/python3 tests/reference/gen_median_reference.py

Every channel: scipy.ndimage.median_filter(x, size=window, mode="nearest"), which a window of an
odd size selects exactly (a sample of the window), so smoothd's output must equal it bit for bit.
With missing samples (NaN), where scipy's selection is undefined, the expected output is
numpy.nanmedian over the same window (the samples at the clamped indices f - h .. f + h, which
is what mode="nearest" reads): the median of the window's valid samples, the mean of the two
middle ones for an even count, NaN where the window has none. On samples without NaN, that rule
is checked here to be scipy's, so both kinds of case state one filter.

File format (the one filters_scipy_reference.txt uses, tests/support/reference_file.h): "#"
lines are comments; blocks of "key value value ..." lines end with "end". Doubles are Python
repr (shortest round-trip), NaN is "nan".
  signal NAME / frame_rate R / frames n / channels c, then
    input v ...                          (n * c, frame-major), or
    input_source shared PATH SEGMENT INDEX and input_sum S (a shared clip, read in place)
  case NAME / filter running_median / group G / signal NAME / window W /
    source scipy|nanmedian / output v ...    (n * c, frame-major)
"""

import pathlib

import numpy as np
import scipy
from scipy import ndimage

HERE = pathlib.Path(__file__).resolve().parent
SHARED = HERE.parent.parent.parent / "shared"  # ../shared beside the source tree.
OUT = HERE / "median_scipy_reference.txt"


def fmt(values):
    return " ".join(repr(float(v)) if not np.isnan(v) else "nan" for v in np.ravel(values))


def scipy_median(x, window):
    return np.column_stack([ndimage.median_filter(x[:, c], size=window, mode="nearest")
                            for c in range(x.shape[1])])


def nan_median(x, window):
    """The window's valid samples' median at each frame, the window's indices clamped."""
    n, h = x.shape[0], window // 2
    out = np.empty_like(x)
    for f in range(n):
        idx = np.clip(np.arange(f - h, f + h + 1), 0, n - 1)
        for c in range(x.shape[1]):
            w = x[idx, c]
            w = w[~np.isnan(w)]
            out[f, c] = np.median(w) if w.size else np.nan
    return out


def spiky(rng, n, rate):
    """Two channels of slow motion with noise and marker glitches: single samples and runs of two
    and three thrown far off, as a swap or a dropout reads."""
    t = np.arange(n) / rate
    x = np.column_stack([40.0 * np.sin(2 * np.pi * 0.7 * t) + rng.normal(0.0, 0.3, n),
                         1500.0 + 25.0 * np.sin(2 * np.pi * 1.9 * t + 1.0)
                         + rng.normal(0.0, 0.5, n)])
    for start, length, size in ((20, 1, 90.0), (61, 2, -70.0), (140, 3, 120.0), (211, 1, 500.0),
                                (298, 2, -300.0)):
        x[start:start + length, 0] += size
        x[start + 7:start + 7 + length, 1] -= 4 * size
    return np.round(x, 4)


def main():
    rng = np.random.default_rng(20261217)
    blocks = []

    def signal(name, x, rate):
        blocks.append("signal %s\nframe_rate %r\nframes %d\nchannels %d\ninput %s\nend\n"
                      % (name, rate, x.shape[0], x.shape[1], fmt(x)))

    def case(name, group, sig, x, window, source):
        y = scipy_median(x, window) if source == "scipy" else nan_median(x, window)
        if source == "scipy":
            # The window's median, written out, is scipy's: the rule the gap cases rest on.
            assert np.array_equal(y, nan_median(x, window)), name
        blocks.append("case %s\nfilter running_median\ngroup %s\nsignal %s\nwindow %d\n"
                      "source %s\noutput %s\nend\n" % (name, group, sig, window, source, fmt(y)))

    # Windows 1 (the identity) to beyond the clip (every window reaches past both ends).
    x = spiky(rng, 320, 120.0)
    signal("spikes_120hz", x, 120.0)
    for window in (1, 3, 5, 7, 11, 21, 51, 319, 641):
        case("median_w%d" % window, "windows", "spikes_120hz", x, window, "scipy")

    # Ties: whole numbers that repeat, and a constant stretch.
    ties = np.column_stack([rng.integers(-3, 4, 90).astype(float),
                            np.r_[np.full(40, 7.0), rng.integers(0, 3, 50).astype(float)]])
    signal("ties", ties, 100.0)
    for window in (3, 9):
        case("median_ties_w%d" % window, "ties", "ties", ties, window, "scipy")

    # Gaps: at the start and the end, one shorter than the window (filled) and one longer (NaN
    # in its middle), single missing samples among spikes.
    gaps = spiky(rng, 160, 120.0)
    gaps[:3, 0] = np.nan
    gaps[40:43, 0] = np.nan
    gaps[90:110, 0] = np.nan
    gaps[155:, 0] = np.nan
    gaps[[10, 21, 22, 60], 1] = np.nan
    signal("gaps_120hz", gaps, 120.0)
    for window in (5, 9):
        case("median_gaps_w%d" % window, "gaps", "gaps_120hz", gaps, window, "nanmedian")

    # The paper's clip, CMU 11_01 root.RZ, read in place (reference_file.h's shared input).
    amc = SHARED / "data" / "cmu" / "11_01.amc"
    if amc.exists():
        values = []
        for line in amc.read_text().splitlines():
            parts = line.split()
            if parts and parts[0] == "root":
                values.append(float(parts[6]))
        clip = np.array(values)[:, None]
        blocks.append("signal paper_clip_root_rz\nframe_rate 120.0\nframes %d\nchannels 1\n"
                      "input_source shared data/cmu/11_01.amc root 5\ninput_sum %r\nend\n"
                      % (clip.shape[0], float(np.sum(clip))))
        for window in (5, 11):
            blocks.append("case median_paper_clip_w%d\nfilter running_median\ngroup real_clip\n"
                          "signal paper_clip_root_rz\nwindow %d\nsource scipy\noutput %s\nend\n"
                          % (window, window, fmt(scipy_median(clip, window))))
    else:
        raise SystemExit("missing %s: the real-clip cases need it" % amc)

    header = ("# Generated by tests/reference/gen_median_reference.py with scipy %s, numpy %s: "
              "scipy.ndimage.median_filter(mode='nearest'), and numpy.nanmedian over the same "
              "windows where samples are missing (see the script's docstring).\n"
              % (scipy.__version__, np.__version__))
    OUT.write_text(header + "".join(blocks))
    print("wrote %s: %d blocks" % (OUT, len(blocks)))


if __name__ == "__main__":
    main()
