#!/usr/bin/python3
"""How fast smoothctl's HTML report opens and answers, on a long clip (docs/performance.md).

Writes a synthetic 10-minute, 120 Hz clip (a BVH skeleton of 32 joints, 102 channels, and a TRC
of 34 markers, 102 channels: sinusoids plus noise), smooths each with a smoothd it starts on a
free loopback port (smoothctl smooth --report), then opens each report in headless Chromium
(Debian's chromium and chromium-driver, through python3-selenium) --repeat times and prints,
per load: the file's size; when the page's bytes were read (responseEnd), when its script had
decoded the samples, built the table and drawn the first frame and plots (ready), and the
load event; then the cost of a channel change, a playback frame and a zoom. No assertion on
time: the machine is shared and noisy (run it alone). --quick: a 1-minute clip, one load each,
for CI to keep the benchmark working.

  /usr/bin/python3 bench/report_open.py --smoothd build/server/smoothd \\
      --smoothctl build/client/smoothctl [--minutes 10] [--repeat 3]
"""

import argparse
import math
import os
import signal
import socket
import subprocess
import sys
import tempfile
import time

import numpy as np

RATE = 120.0


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def write_bvh(path, frames, joints, rng):
    """A chain-and-branch skeleton: root with 6 channels, `joints` joints of ZXY rotations."""
    lines = ["HIERARCHY", "ROOT Hips", "{", "  OFFSET 0 0 0",
             "  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation"]
    depth = 1
    for j in range(joints):
        indent = "  " * depth
        lines += [indent + "JOINT J%d" % j, indent + "{",
                  indent + "  OFFSET %g %g 0" % ((j % 3 - 1) * 2.0, 4.0),
                  indent + "  CHANNELS 3 Zrotation Xrotation Yrotation"]
        depth += 1
        if j % 8 == 7:  # Close a limb of 8 joints: back to the root.
            for _ in range(8):
                depth -= 1
                lines.append("  " * depth + "}")
    while depth > 1:
        depth -= 1
        lines.append("  " * depth + "}")
    lines += ["}", "MOTION", "Frames: %d" % frames, "Frame Time: %.8f" % (1 / RATE)]
    t = np.arange(frames) / RATE
    channels = 6 + 3 * joints
    phase = rng.uniform(0, 2 * math.pi, channels)
    freq = rng.uniform(0.2, 1.5, channels)
    amp = np.concatenate([[30, 5, 30], rng.uniform(5, 40, channels - 3)])
    values = amp * np.sin(2 * math.pi * freq * t[:, None] + phase) + rng.normal(0, 0.4, (frames, channels))
    values[:, 0] += 20 * t / t[-1]  # The root walks.
    with open(path, "w") as f:
        f.write("\n".join(lines) + "\n")
        np.savetxt(f, values, fmt="%.4f")
    return channels


def write_trc(path, frames, markers, rng):
    """OpenSim's TRC: `markers` markers circling, noisy, in mm."""
    t = np.arange(frames) / RATE
    header = ["PathFileType\t4\t(X/Y/Z)\t" + os.path.basename(path),
              "DataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\tOrigDataRate\tOrigDataStartFrame\tOrigNumFrames",
              "%g\t%g\t%d\t%d\tmm\t%g\t1\t%d" % (RATE, RATE, frames, markers, RATE, frames),
              "Frame#\tTime\t" + "\t\t\t".join("M%d" % m for m in range(markers)),
              "\t\t" + "\t".join("X%d\tY%d\tZ%d" % (m + 1, m + 1, m + 1) for m in range(markers)), ""]
    radius = rng.uniform(50, 400, markers)
    height = rng.uniform(0, 1800, markers)
    freq = rng.uniform(0.1, 0.8, markers)
    rows = np.empty((frames, 2 + 3 * markers))
    rows[:, 0] = np.arange(1, frames + 1)
    rows[:, 1] = t
    for m in range(markers):
        a = 2 * math.pi * freq[m] * t
        rows[:, 2 + 3 * m] = radius[m] * np.cos(a) + rng.normal(0, 1.0, frames)
        rows[:, 3 + 3 * m] = height[m] + 30 * np.sin(3 * a) + rng.normal(0, 1.0, frames)
        rows[:, 4 + 3 * m] = radius[m] * np.sin(a) + rng.normal(0, 1.0, frames)
    with open(path, "w") as f:
        f.write("\n".join(header) + "\n")
        np.savetxt(f, rows, fmt=["%d", "%.5f"] + ["%.3f"] * (3 * markers), delimiter="\t")
    return 3 * markers


def browser(profile):
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service
    options = webdriver.ChromeOptions()
    options.binary_location = "/usr/bin/chromium"
    for flag in ("--headless=new", "--no-sandbox", "--disable-gpu", "--no-first-run",
                 "--window-size=1300,1400", "--user-data-dir=" + profile):
        options.add_argument(flag)
    options.set_capability("goog:loggingPrefs", {"browser": "ALL"})
    driver = webdriver.Chrome(service=Service("/usr/bin/chromedriver"), options=options)
    driver.set_page_load_timeout(120)
    return driver


def measure(driver, page, repeat):
    rows = []
    for _ in range(repeat):
        driver.get("file://" + page)
        timing = driver.execute_script("""
            const t = performance.getEntriesByType('navigation')[0];
            return [t.responseEnd, smoothdReport.loadedMs, t.loadEventEnd];""")
        costs = driver.execute_script("""
            const r = smoothdReport, names = r.meta.channels.map((c) => c.name);
            let t = performance.now();
            r.selectChannel(names[names.length - 1]);
            const channel = performance.now() - t;
            t = performance.now();
            for (let f = 0; f < 100; f++) r.setFrame(1000 + f);
            const frame = (performance.now() - t) / 100;
            t = performance.now();
            r.setRange(r.meta.frames * 0.4, r.meta.frames * 0.45);
            const zoom = performance.now() - t;
            return [channel, frame, zoom];""")
        errors = [e for e in driver.get_log("browser") if e["level"] in ("SEVERE", "WARNING")]
        if errors:
            raise SystemExit("console messages: %s" % errors)
        rows.append(timing + costs)
    return rows


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--smoothd", required=True)
    parser.add_argument("--smoothctl", required=True)
    parser.add_argument("--minutes", type=float, default=10.0)
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--quick", action="store_true")
    args = parser.parse_args()
    if args.quick:
        args.minutes, args.repeat = 1.0, 1
    frames = int(args.minutes * 60 * RATE)
    rng = np.random.default_rng(3)
    with tempfile.TemporaryDirectory(prefix="report_open_") as tmp:
        port = free_port()
        server = subprocess.Popen([args.smoothd, "--listen=127.0.0.1:%d" % port],
                                  stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                                  start_new_session=True)
        driver = None
        try:
            clips = [("bvh", write_bvh(os.path.join(tmp, "long.bvh"), frames, 32, rng)),
                     ("trc", write_trc(os.path.join(tmp, "long.trc"), frames, 34, rng))]
            deadline = time.monotonic() + 30
            print("clip: %d frames (%.1f min at %g Hz)" % (frames, frames / RATE / 60, RATE))
            print("%-4s %8s %9s %9s %9s %9s %9s %9s %9s" % (
                "file", "channels", "size MB", "read ms", "ready ms", "load ms", "channel", "frame", "zoom"))
            for ext, channels in clips:
                source = os.path.join(tmp, "long." + ext)
                command = [args.smoothctl, "smooth", source, os.path.join(tmp, "smooth." + ext),
                           "--server", "127.0.0.1:%d" % port, "--filter", "bspline",
                           "--control-points-per-second", "15", "--report", tmp, "--timeout", "300s"]
                while True:
                    done = subprocess.run(command, capture_output=True, text=True, timeout=600)
                    if done.returncode == 0 or time.monotonic() > deadline:
                        break
                    time.sleep(0.2)  # The server may still be starting.
                if done.returncode != 0:
                    raise SystemExit("smoothctl smooth failed:\n" + done.stderr)
                page = os.path.join(tmp, "smooth.report.html")
                if driver is None:
                    driver = browser(os.path.join(tmp, "profile"))
                for row in measure(driver, page, args.repeat):
                    print("%-4s %8d %9.1f %9.0f %9.0f %9.0f %9.1f %9.2f %9.1f" % (
                        (ext, channels, os.path.getsize(page) / 1e6) + tuple(row)))
                sys.stdout.flush()
        finally:
            if driver is not None:
                driver.quit()
            os.killpg(server.pid, signal.SIGTERM)
            server.wait(30)
    return 0


if __name__ == "__main__":
    sys.exit(main())
