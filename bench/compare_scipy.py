#!/usr/bin/python3
"""smoothd's B-spline core against scipy.interpolate.make_lsq_spline, side by side.

For each clip size: writes one mocap-like raw clip (sinusoids + noise, fixed seed), smooths it
with build/bench/bspline_file_bench (FitBSpline + EvaluateFrames) and with make_lsq_spline on a
multi-column y (shape frames x channels) plus BSpline.__call__, each in its own process reading
the same file, the same number of repeats; checks that the two outputs agree to 1e-9 of max|y|
(fails otherwise) and prints the median times, their ratio, ns/sample and peak RSS.

    /usr/bin/python3 bench/compare_scipy.py [--binary build/bench/bspline_file_bench]
        [--quick] [--sizes 10000,100000] [--repeat R] [--rounds K] [--json PATH] [--svg PATH]

Same problem on both sides (core/spline/bspline_basis.h): degree p = 3, m = max(4, frames // 10)
control points, t_f = f / rate, T = (frames - 1) / rate, knots
np.r_[[0] * 3, np.linspace(0, T, m - 2), [T] * 3]. Both sides run on one thread:
OMP_NUM_THREADS = OPENBLAS_NUM_THREADS = 1 for both processes; the scipy process also runs
with OPENBLAS_CORETYPE and OPENBLAS_L2_SIZE unset (both, in that process only: set, they can
slow a current numpy's OpenBLAS), and reports the BLAS/LAPACK it loaded.

Raw clip format (bench/bspline_file_bench.cc): int64 frames, int64 channels, float64 rate,
then frames x channels float64, frame-major, native byte order.
"""

import argparse
import json
import math
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time

import numpy as np

FRAME_RATE = 120.0
CHANNELS = 132
DEGREE = 3
SEED = 20240611
TOLERANCE = 1e-9  # max |smoothd - scipy| / max |y|, the agreement bound.
HEADER_BYTES = 24

# Frames at 132 channels: ~10^3 .. 10^7 samples a decade apart for the flatness check (the
# 2x target), and the n = 10^4, 10^5, 4.3 x 10^5 frames for the 5x target.
DEFAULT_FRAMES = [8, 76, 758, 7576, 10_000, 75_758, 100_000, 430_000]
TARGET_FRAMES = [10_000, 100_000, 430_000]
QUICK_FRAMES = [40, 400]
TARGET_RATIO = 5.0
TARGET_FLATNESS = 2.0
TARGET_RSS = 2.0
FLAT_RANGE = (1e3, 1.01e7)  # Samples: "10^3 to 10^7" (10^7 = 75758 x 132 = 10,000,056).

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def control_points(frames):
    return max(DEGREE + 1, frames // 10)


def default_repeat(samples):
    # Many runs where one is microseconds (noise), at least 7 where one is seconds.
    return int(max(7, min(101, 2e7 // samples)))


# --- raw clips -------------------------------------------------------------------------------

def write_raw_header(f, frames, channels, rate):
    np.array([frames, channels], dtype='<i8').tofile(f)
    np.array([rate], dtype='<f8').tofile(f)


def read_raw(path, mmap=False):
    """(frames, channels, rate, samples as a frames x channels array)."""
    with open(path, 'rb') as f:
        frames, channels = np.fromfile(f, dtype='<i8', count=2)
        (rate,) = np.fromfile(f, dtype='<f8', count=1)
    frames, channels = int(frames), int(channels)
    if mmap:
        y = np.memmap(path, dtype='<f8', mode='r', offset=HEADER_BYTES, shape=(frames, channels))
    else:
        y = np.fromfile(path, dtype='<f8', offset=HEADER_BYTES, count=frames * channels)
        if y.size != frames * channels:
            raise SystemExit(f'{path}: fewer than the header\'s {frames} x {channels} samples')
        y = y.reshape(frames, channels)
    return frames, channels, float(rate), y


def write_mocap_clip(path, frames, channels, rate, seed):
    """Joint-angle-like channels (degrees): an offset, two slow sinusoids (0.1-2 Hz) and white
    noise, written in chunks so that even 4.3e5 x 132 needs no clip-sized temporaries.
    Returns max |y|, the scale of the agreement check."""
    rng = np.random.default_rng(seed)
    offset = rng.uniform(-90, 90, channels)
    amplitude = rng.uniform(5, 60, channels)
    freq = rng.uniform(0.1, 2.0, channels)
    phase = rng.uniform(0, 2 * np.pi, channels)
    max_abs = 0.0
    chunk = 1 << 14
    with open(path, 'wb') as f:
        write_raw_header(f, frames, channels, rate)
        for first in range(0, frames, chunk):
            t = (np.arange(first, min(frames, first + chunk), dtype=np.float64) / rate)[:, None]
            y = offset + amplitude * np.sin(2 * np.pi * freq * t + phase)
            y += 0.3 * amplitude * np.sin(2 * np.pi * 2.7 * freq * t)
            y += rng.normal(0.0, 0.5, y.shape)
            max_abs = max(max_abs, float(np.abs(y).max()))
            np.ascontiguousarray(y, dtype='<f8').tofile(f)
    return max_abs


def max_abs_difference(path_a, path_b):
    fa, ca, _, a = read_raw(path_a, mmap=True)
    fb, cb, _, b = read_raw(path_b, mmap=True)
    if (fa, ca) != (fb, cb):
        raise SystemExit(f'{path_a} is {fa} x {ca} but {path_b} is {fb} x {cb}')
    worst = 0.0
    for first in range(0, fa, 1 << 14):
        d = np.abs(a[first:first + (1 << 14)] - b[first:first + (1 << 14)])
        worst = max(worst, float(d.max()))
    return worst


# --- the scipy side (its own process) --------------------------------------------------------

def loaded_blas():
    """The BLAS/LAPACK shared objects this process mapped (Linux), and threadpoolctl's view."""
    libs = set()
    try:
        with open('/proc/self/maps') as maps:
            for line in maps:
                name = line.split()[-1]
                base = os.path.basename(name).lower()
                if 'cpython' in base:  # numpy's and scipy's own wrappers, not the library.
                    continue
                if any(k in base for k in ('blas', 'lapack', 'mkl', 'blis', 'flexiblas')):
                    libs.add(os.path.realpath(name))
    except OSError:
        pass
    info = {'libraries': sorted(libs)}
    try:
        import threadpoolctl  # Optional: names the kernel (e.g. OpenBLAS Haswell) when present.
        info['threadpoolctl'] = [
            {k: p.get(k) for k in ('internal_api', 'version', 'num_threads', 'architecture')}
            for p in threadpoolctl.threadpool_info()]
    except ImportError:
        info['threadpoolctl'] = None
    return info


def peak_rss_bytes():
    """VmHWM, as bspline_file_bench reports it; ru_maxrss would include the driver's RSS, which
    execve carries over on Linux."""
    try:
        with open('/proc/self/status') as f:
            for line in f:
                if line.startswith('VmHWM:'):
                    return int(line.split()[1]) * 1024
    except OSError:
        pass
    import resource
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024  # KiB on Linux.


def scipy_worker(args):
    import scipy
    from scipy.interpolate import make_lsq_spline

    frames, channels, rate, y = read_raw(args.scipy_worker[0])
    m = args.control_points or control_points(frames)
    total, fit, evaluate, cpu = [], [], [], []
    out = None
    for _ in range(args.repeat):
        out = None  # Each run allocates its output, as smoothd's does.
        cpu_start = time.process_time()
        start = time.perf_counter()
        x = np.arange(frames, dtype=np.float64) / rate  # t_f = f / rate, as core/signal/clip.h.
        end = (frames - 1) / rate
        knots = np.r_[[0.0] * DEGREE, np.linspace(0.0, end, m - DEGREE + 1), [end] * DEGREE]
        spline = make_lsq_spline(x, y, knots, k=DEGREE)
        fitted = time.perf_counter()
        out = spline(x)
        done = time.perf_counter()
        cpu.append((time.process_time() - cpu_start) * 1e3)
        fit.append((fitted - start) * 1e3)
        evaluate.append((done - fitted) * 1e3)
        total.append((done - start) * 1e3)
    peak_rss = peak_rss_bytes()
    with open(args.scipy_worker[1], 'wb') as f:
        write_raw_header(f, frames, channels, rate)
        np.ascontiguousarray(out, dtype='<f8').tofile(f)
    median = statistics.median(total)
    json.dump({
        'frames': frames, 'channels': channels, 'samples': frames * channels,
        'control_points': m, 'repeat': args.repeat, 'median_ms': median, 'min_ms': min(total),
        'fit_median_ms': statistics.median(fit), 'evaluate_median_ms': statistics.median(evaluate),
        'ns_per_sample': median * 1e6 / (frames * channels), 'peak_rss_bytes': peak_rss,
        'cpu_median_ms': statistics.median(cpu), 'times_ms': total, 'cpu_times_ms': cpu,
        'numpy': np.__version__, 'scipy': scipy.__version__,
        'blas': loaded_blas(),
        'env': {k: os.environ.get(k) for k in (
            'OPENBLAS_CORETYPE', 'OPENBLAS_L2_SIZE', 'OPENBLAS_NUM_THREADS', 'OMP_NUM_THREADS')},
    }, sys.stdout)
    sys.stdout.write('\n')


# --- the driver ------------------------------------------------------------------------------

def one_thread_env(for_scipy):
    env = dict(os.environ)
    env['OMP_NUM_THREADS'] = '1'
    env['OPENBLAS_NUM_THREADS'] = '1'
    env['MKL_NUM_THREADS'] = '1'
    if for_scipy:
        env.pop('OPENBLAS_CORETYPE', None)
        env.pop('OPENBLAS_L2_SIZE', None)
    return env


def run_json(cmd, env):
    proc = subprocess.run(cmd, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    if proc.returncode != 0:
        raise SystemExit(f'{" ".join(cmd)} failed ({proc.returncode}):\n{proc.stderr}')
    return json.loads(proc.stdout.strip().splitlines()[-1])


def measure(binary, frames, channels, repeat, rounds, workdir):
    raw = os.path.join(workdir, f'clip_{frames}x{channels}.raw')
    ours = os.path.join(workdir, f'smoothd_{frames}x{channels}.raw')
    theirs = os.path.join(workdir, f'scipy_{frames}x{channels}.raw')
    max_abs = write_mocap_clip(raw, frames, channels, FRAME_RATE, SEED)
    m = control_points(frames)
    s_runs, p_runs = [], []
    try:
        for _ in range(rounds):  # Alternate the two, so that a noisy spell hits both.
            s_runs.append(run_json([binary, raw, ours, f'--repeat={repeat}',
                                    f'--control-points={m}'], one_thread_env(False)))
            p_runs.append(run_json([sys.executable, os.path.abspath(__file__), '--scipy-worker',
                                    raw, theirs, '--repeat', str(repeat),
                                    '--control-points', str(m)], one_thread_env(True)))
        error = max_abs_difference(ours, theirs) / max_abs
    finally:
        for path in (raw, ours, theirs):
            if os.path.exists(path):
                os.remove(path)

    def pooled(runs):
        times = [t for r in runs for t in r['times_ms']]
        median = statistics.median(times)
        cpu = statistics.median(t for r in runs for t in r['cpu_times_ms'])
        return {'median_ms': median, 'min_ms': min(times), 'runs': len(times),
                'cpu_median_ms': cpu, 'cpu_ns_per_sample': cpu * 1e6 / (frames * channels),
                'fit_median_ms': statistics.median(r['fit_median_ms'] for r in runs),
                'evaluate_median_ms': statistics.median(r['evaluate_median_ms'] for r in runs),
                'ns_per_sample': median * 1e6 / (frames * channels),
                'peak_rss_bytes': max(r['peak_rss_bytes'] for r in runs)}

    s, p = pooled(s_runs), pooled(p_runs)
    in_out = 2 * 8 * frames * channels
    return {
        'frames': frames, 'channels': channels, 'samples': frames * channels,
        'control_points': m, 'repeat': repeat * rounds, 'smoothd': s, 'scipy': p,
        'ratio': p['median_ms'] / s['median_ms'],
        'cpu_ratio': p['cpu_median_ms'] / s['cpu_median_ms'], 'max_rel_error': error,
        'agrees': error <= TOLERANCE, 'input_output_bytes': in_out,
        'rss_over_input_output': s['peak_rss_bytes'] / in_out,
        'scipy_info': {k: p_runs[-1][k] for k in ('numpy', 'scipy', 'blas', 'env')},
    }


def machine():
    model = None
    try:
        with open('/proc/cpuinfo') as f:
            for line in f:
                if line.startswith('model name'):
                    model = line.split(':', 1)[1].strip()
                    break
    except OSError:
        pass
    return {'cpu': model, 'cores': os.cpu_count(), 'python': sys.version.split()[0]}


def print_table(rows, out):
    head = ('frames', 'ch', 'samples', 'smoothd ms', 'scipy ms', 'ratio', 'smoothd cpu ms',
            'scipy cpu ms', 'cpu ratio', 'smoothd ns/s', 'scipy ns/s', 'max rel err',
            'smoothd RSS MB', 'in+out MB', 'RSS/(in+out)', 'scipy RSS MB')
    lines = [head]
    for r in rows:
        s, p = r['smoothd'], r['scipy']
        lines.append((f"{r['frames']}", f"{r['channels']}", f"{r['samples']}",
                      f"{s['median_ms']:.3f}", f"{p['median_ms']:.3f}", f"{r['ratio']:.2f}",
                      f"{s['cpu_median_ms']:.3f}", f"{p['cpu_median_ms']:.3f}",
                      f"{r['cpu_ratio']:.2f}",
                      f"{s['cpu_ns_per_sample']:.2f}", f"{p['cpu_ns_per_sample']:.2f}",
                      f"{r['max_rel_error']:.1e}" + ('' if r['agrees'] else ' FAIL'),
                      f"{s['peak_rss_bytes'] / 1e6:.1f}", f"{r['input_output_bytes'] / 1e6:.2f}",
                      f"{r['rss_over_input_output']:.2f}", f"{p['peak_rss_bytes'] / 1e6:.1f}"))
    widths = [max(len(line[i]) for line in lines) for i in range(len(head))]
    for n, line in enumerate(lines):
        print('| ' + ' | '.join(c.rjust(w) for c, w in zip(line, widths)) + ' |', file=out)
        if n == 0:
            print('|' + '|'.join('-' * (w + 1) + ':' for w in widths) + '|', file=out)


def judge(rows):
    """The issue's targets, each PASS / MISS on CPU-time medians (the wall-time figure beside)."""
    verdicts = []
    for r in rows:
        if r['frames'] in TARGET_FRAMES and r['channels'] == CHANNELS:
            verdicts.append({'target': f"throughput >= {TARGET_RATIO:g}x scipy at {r['frames']} frames",
                             'value': r['cpu_ratio'], 'wall_value': r['ratio'],
                             'pass': r['cpu_ratio'] >= TARGET_RATIO})
            verdicts.append({'target': f"peak RSS <= {TARGET_RSS:g}x (in+out) at {r['frames']} frames",
                             'value': r['rss_over_input_output'],
                             'pass': r['rss_over_input_output'] <= TARGET_RSS})
    flat = [r for r in rows if FLAT_RANGE[0] <= r['samples'] <= FLAT_RANGE[1]]
    if len(flat) >= 2 and flat[-1]['samples'] >= 1e7 and flat[0]['samples'] < 2e3:
        ns = [r['smoothd']['cpu_ns_per_sample'] for r in flat]
        wall = [r['smoothd']['ns_per_sample'] for r in flat]
        verdicts.append({'target': f'smoothd ns/sample flat within {TARGET_FLATNESS:g}x, '
                                   f"{flat[0]['samples']}..{flat[-1]['samples']} samples",
                         'value': max(ns) / min(ns), 'wall_value': max(wall) / min(wall),
                         'pass': max(ns) / min(ns) <= TARGET_FLATNESS})
    return verdicts


# --- the plot --------------------------------------------------------------------------------

def write_svg(rows, path):
    """Log-log time per sample against samples, both series, decade ticks; hand-written SVG."""
    width, height = 720, 460
    left, right, top, bottom = 80, 200, 40, 60
    pw, ph = width - left - right, height - top - bottom
    xs = [r['samples'] for r in rows]
    ys = ([r['smoothd']['cpu_ns_per_sample'] for r in rows] +
          [r['scipy']['cpu_ns_per_sample'] for r in rows] +
          [r['scipy']['cpu_ns_per_sample'] / TARGET_RATIO for r in rows])
    x0, x1 = math.floor(math.log10(min(xs))), math.ceil(math.log10(max(xs)))
    y0, y1 = math.floor(math.log10(min(ys))), math.ceil(math.log10(max(ys)))
    x1, y1 = max(x1, x0 + 1), max(y1, y0 + 1)

    def px(v):
        return left + (math.log10(v) - x0) / (x1 - x0) * pw

    def py(v):
        return top + (y1 - math.log10(v)) / (y1 - y0) * ph

    out = [f'<svg xmlns="http://www.w3.org/2000/svg" width="{width}" height="{height}" '
           f'viewBox="0 0 {width} {height}" font-family="sans-serif" font-size="12">',
           f'<rect width="{width}" height="{height}" fill="white"/>',
           f'<text x="{left + pw / 2}" y="22" text-anchor="middle" font-size="14">'
           f'B-spline fit + evaluate, p = 3, m = frames/10, {rows[0]["channels"]} channels, '
           f'one thread</text>']
    for e in range(x0, x1 + 1):  # Decade ticks and grid.
        x = px(10.0 ** e)
        out.append(f'<line x1="{x:.1f}" y1="{top}" x2="{x:.1f}" y2="{top + ph}" stroke="#ddd"/>')
        out.append(f'<text x="{x:.1f}" y="{top + ph + 18}" text-anchor="middle">10'
                   f'<tspan dy="-5" font-size="9">{e}</tspan></text>')
        for k in range(2, 10) if e < x1 else ():
            xm = px(k * 10.0 ** e)
            out.append(f'<line x1="{xm:.1f}" y1="{top + ph}" x2="{xm:.1f}" y2="{top + ph - 4}" '
                       f'stroke="#999"/>')
    for e in range(y0, y1 + 1):
        y = py(10.0 ** e)
        out.append(f'<line x1="{left}" y1="{y:.1f}" x2="{left + pw}" y2="{y:.1f}" stroke="#ddd"/>')
        out.append(f'<text x="{left - 8}" y="{y + 4:.1f}" text-anchor="end">10'
                   f'<tspan dy="-5" font-size="9">{e}</tspan></text>')
        for k in range(2, 10) if e < y1 else ():
            ym = py(k * 10.0 ** e)
            out.append(f'<line x1="{left}" y1="{ym:.1f}" x2="{left + 4}" y2="{ym:.1f}" '
                       f'stroke="#999"/>')
    out.append(f'<rect x="{left}" y="{top}" width="{pw}" height="{ph}" fill="none" stroke="black"/>')
    out.append(f'<text x="{left + pw / 2}" y="{height - 15}" text-anchor="middle">'
               f'clip size (samples = frames x channels)</text>')
    out.append(f'<text transform="translate(20 {top + ph / 2}) rotate(-90)" text-anchor="middle">'
               f'CPU time per sample (ns, median of runs)</text>')
    series = [
        ('smoothd (FitBSpline + EvaluateFrames)', '#1f77b4', '',
         [(r['samples'], r['smoothd']['cpu_ns_per_sample']) for r in rows]),
        ('scipy make_lsq_spline + BSpline()', '#d62728', '',
         [(r['samples'], r['scipy']['cpu_ns_per_sample']) for r in rows]),
        (f'{TARGET_RATIO:g}x-target (scipy time / {TARGET_RATIO:g})', '#d62728', '4 4',
         [(r['samples'], r['scipy']['cpu_ns_per_sample'] / TARGET_RATIO) for r in rows]),
    ]
    for n, (label, color, dash, points) in enumerate(series):
        d = ' '.join(f'{px(x):.1f},{py(y):.1f}' for x, y in points)
        dash_attr = f' stroke-dasharray="{dash}"' if dash else ''
        out.append(f'<polyline points="{d}" fill="none" stroke="{color}" stroke-width="2"{dash_attr}/>')
        if not dash:
            for x, y in points:
                out.append(f'<circle cx="{px(x):.1f}" cy="{py(y):.1f}" r="3.5" fill="{color}"/>')
        ly = top + 20 + 34 * n
        out.append(f'<line x1="{left + pw + 12}" y1="{ly}" x2="{left + pw + 36}" y2="{ly}" '
                   f'stroke="{color}" stroke-width="2"{dash_attr}/>')
        words = label.split(' ', 1)
        out.append(f'<text x="{left + pw + 42}" y="{ly + 4}">{words[0]}</text>')
        if len(words) > 1:
            out.append(f'<text x="{left + pw + 42}" y="{ly + 16}" font-size="10" fill="#555">'
                       f'{words[1]}</text>')
    out.append('</svg>')
    with open(path, 'w') as f:
        f.write('\n'.join(out) + '\n')


def main():
    ap = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    ap.add_argument('binary_pos', nargs='?', metavar='BINARY',
                    help='bspline_file_bench (default build/bench/bspline_file_bench)')
    ap.add_argument('--binary', help='same as BINARY')
    ap.add_argument('--quick', action='store_true',
                    help=f'CI smoke run: frames {QUICK_FRAMES}, 1 repeat, agreement checked')
    ap.add_argument('--sizes', help='comma-separated frame counts (default: the issue\'s sizes)')
    ap.add_argument('--channels', type=int, default=CHANNELS)
    ap.add_argument('--repeat', type=int, help='runs per process (default: by size, >= 7)')
    ap.add_argument('--rounds', type=int, default=1,
                    help='alternating smoothd/scipy processes per size, times pooled (default 1)')
    ap.add_argument('--json', metavar='PATH', help='write the results as JSON ("-": stdout)')
    ap.add_argument('--svg', metavar='PATH', help='write the log-log plot')
    ap.add_argument('--workdir', help='where the raw files go (default: a temporary directory)')
    ap.add_argument('--scipy-worker', nargs=2, metavar=('IN', 'OUT'), help=argparse.SUPPRESS)
    ap.add_argument('--control-points', type=int, default=0, help=argparse.SUPPRESS)
    args = ap.parse_args()

    if args.scipy_worker:
        args.repeat = args.repeat or 1
        return scipy_worker(args)

    binary = args.binary or args.binary_pos or os.path.join(ROOT, 'build', 'bench',
                                                            'bspline_file_bench')
    if not os.access(binary, os.X_OK):
        raise SystemExit(f'{binary}: not an executable; build it with '
                         f'cmake --build build --target bspline_file_bench')
    if args.sizes:
        frames_list = [int(s) for s in args.sizes.split(',')]
    else:
        frames_list = QUICK_FRAMES if args.quick else DEFAULT_FRAMES
    report = sys.stderr if args.json == '-' else sys.stdout
    workdir = args.workdir or tempfile.mkdtemp(prefix='compare_scipy_')
    os.makedirs(workdir, exist_ok=True)
    rows = []
    try:
        for frames in frames_list:
            samples = frames * args.channels
            repeat = 1 if args.quick else (args.repeat or default_repeat(samples))
            rows.append(measure(binary, frames, args.channels, repeat, args.rounds, workdir))
            r = rows[-1]
            print(f"{frames} x {args.channels}: smoothd {r['smoothd']['median_ms']:.3f} ms, "
                  f"scipy {r['scipy']['median_ms']:.3f} ms, ratio {r['ratio']:.2f}, "
                  f"max rel error {r['max_rel_error']:.1e}", file=sys.stderr, flush=True)
    finally:
        if not args.workdir:
            shutil.rmtree(workdir, ignore_errors=True)

    info = rows[0]['scipy_info']
    env = info['env']
    print(f"machine: {machine()['cpu']}, {machine()['cores']} cores; python {machine()['python']}, "
          f"numpy {info['numpy']}, scipy {info['scipy']}", file=report)
    print(f"scipy process BLAS/LAPACK: {', '.join(info['blas']['libraries']) or 'none mapped'}"
          + (f"; threadpoolctl: {info['blas']['threadpoolctl']}"
             if info['blas']['threadpoolctl'] is not None else '; threadpoolctl not installed'),
          file=report)
    print(f"one thread each: OMP_NUM_THREADS={env['OMP_NUM_THREADS']} "
          f"OPENBLAS_NUM_THREADS={env['OPENBLAS_NUM_THREADS']}; scipy process with "
          f"OPENBLAS_CORETYPE={env['OPENBLAS_CORETYPE']} OPENBLAS_L2_SIZE={env['OPENBLAS_L2_SIZE']}"
          f" (unset; in the parent: {os.environ.get('OPENBLAS_CORETYPE')}, "
          f"{os.environ.get('OPENBLAS_L2_SIZE')})", file=report)
    print(f"p = {DEGREE}, m = max(4, frames // 10), uniform knots, {FRAME_RATE:g} Hz; medians of "
          f"{'1 run (quick)' if args.quick else 'the pooled runs'} of fit + evaluate, wall clock "
          f"and process CPU time (ns/s = CPU ns per sample); error = max|smoothd - scipy| "
          f"/ max|y|", file=report)
    print_table(rows, report)
    verdicts = [] if args.quick else judge(rows)
    for v in verdicts:
        wall = f" (wall clock: {v['wall_value']:.2f})" if 'wall_value' in v else ''
        print(f"{'PASS' if v['pass'] else 'MISS'}  {v['target']}: {v['value']:.2f}{wall}",
              file=report)
    if args.json:
        doc = {'machine': machine(), 'scipy_info': info, 'degree': DEGREE,
               'frame_rate': FRAME_RATE, 'tolerance': TOLERANCE, 'quick': args.quick,
               'rows': [{k: v for k, v in r.items() if k != 'scipy_info'} for r in rows],
               'targets': verdicts}
        if args.json == '-':
            json.dump(doc, sys.stdout, indent=1)
            print()
        else:
            with open(args.json, 'w') as f:
                json.dump(doc, f, indent=1)
    if args.svg:
        write_svg(rows, args.svg)
    failed = [r for r in rows if not r['agrees']]
    if failed:
        for r in failed:
            print(f"FAIL: {r['frames']} x {r['channels']}: smoothd and scipy differ by "
                  f"{r['max_rel_error']:.3e} of max|y| > {TOLERANCE:g}", file=sys.stderr)
        return 1
    return 0


if __name__ == '__main__':
    sys.exit(main())
