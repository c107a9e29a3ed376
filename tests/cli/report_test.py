"""smoothctl report and smooth --report: the HTML page, driven in headless Chromium (Debian's
chromium and chromium-driver, through python3-selenium).

Each page is checked against an independent source: its numbers against the summary smoothctl
prints with --json in the same run (the server's), its figure's joints against forward
kinematics written here with scipy's Rotation (BVH's intrinsic Euler angles; the Acclaim rule
of CMU's ASF/AMC, as the AMCParser of CalciferZh computes it), its markers against the C3D's
samples, and what it shows (playback, zoom, order, gaps) against the page's own pixels."""

import json
import math
import os
import re
import shutil
import tempfile

import numpy as np
from scipy.spatial.transform import Rotation

import cli_context as ctx
import png_decode
from cli_context import CHROMIUM, CliTestCase, shared, smoothctl, tmp, tmpdir, under_ci

CHROMEDRIVER = "/usr/bin/chromedriver"


def _driver():
    """A headless Chromium with its console log kept, or SkipTest (a failure under CI)."""
    missing = [p for p in (CHROMIUM, CHROMEDRIVER) if not os.path.exists(p)]
    try:
        from selenium import webdriver
        from selenium.webdriver.chrome.service import Service
    except ImportError:
        missing.append("python3-selenium")
    if missing:
        message = "missing %s (scripts/lib/common.sh installs them)" % ", ".join(missing)
        if under_ci():
            raise AssertionError(message)
        import unittest
        raise unittest.SkipTest(message)
    options = webdriver.ChromeOptions()
    options.binary_location = CHROMIUM
    profile = tempfile.mkdtemp(prefix="chromium-", dir=ctx.TMP)
    for flag in ("--headless=new", "--no-sandbox", "--disable-gpu", "--no-first-run",
                 "--disable-background-networking", "--disable-component-update",
                 "--disable-sync", "--window-size=1300,1400", "--user-data-dir=" + profile):
        options.add_argument(flag)
    options.set_capability("goog:loggingPrefs", {"browser": "ALL"})
    driver = webdriver.Chrome(service=Service(CHROMEDRIVER), options=options)
    driver.set_page_load_timeout(60)
    driver.set_script_timeout(30)
    return driver


def _png(driver, element_id):
    """The element's pixels (rows x columns x RGB), from Chromium's screenshot of it."""
    from selenium.webdriver.common.by import By
    path = tmp("report", "shot-%s-%d.png" % (element_id, _png.count))
    _png.count += 1
    with open(path, "wb") as f:
        f.write(driver.find_element(By.ID, element_id).screenshot_as_png)
    return png_decode.decode_png(path)


_png.count = 0


def _bvh_hierarchy(path):
    """The joints of a BVH file: (name, parent index, offset, channels) in file order, End Sites
    included (no channels), and the motion as a frames x channels array."""
    joints, stack, channel_names = [], [], []
    with open(path) as f:
        text = f.read()
    head, motion = text.split("MOTION", 1)
    pending = None
    for line in head.splitlines():
        words = line.split()
        if not words:
            continue
        if words[0] in ("ROOT", "JOINT"):
            pending = words[1]
        elif words[0] == "End":
            pending = joints[stack[-1]][0] + ".end"
        elif words[0] == "{":
            joints.append([pending, stack[-1] if stack else -1, None, []])
            stack.append(len(joints) - 1)
        elif words[0] == "}":
            stack.pop()
        elif words[0] == "OFFSET":
            joints[stack[-1]][2] = np.array([float(w) for w in words[1:4]])
        elif words[0] == "CHANNELS":
            joints[stack[-1]][3] = words[2:]
            channel_names += ["%s.%s" % (joints[stack[-1]][0], c) for c in words[2:]]
    rows = [line.split() for line in motion.splitlines()[3:] if line.strip()]
    return joints, channel_names, np.array(rows, dtype=float)


def _bvh_positions(joints, names, values):
    """Forward kinematics of one BVH frame: each joint's world position. A joint's rotation is
    scipy's from_euler with its rotation channels as an intrinsic sequence (upper case),
    degrees; its position the parent's plus the parent's rotation of OFFSET + translation."""
    column = {n: i for i, n in enumerate(names)}
    rotations, origins = [], []
    for name, parent, offset, chans in joints:
        axes = "".join(c[0].upper() for c in chans if c.endswith("rotation"))
        angles = [values[column[name + "." + c]] for c in chans if c.endswith("rotation")]
        local = Rotation.from_euler(axes, angles, degrees=True) if axes else Rotation.identity()
        shift = np.zeros(3)
        for c in chans:
            if c.endswith("position"):
                shift["XYZ".index(c[0].upper())] += values[column[name + "." + c]]
        parent_r = rotations[parent] if parent >= 0 else Rotation.identity()
        parent_p = origins[parent] if parent >= 0 else np.zeros(3)
        rotations.append(parent_r * local)
        origins.append(parent_p + parent_r.apply(offset + shift))
    return np.array(origins)


def _asf(path):
    """An ASF's bones: name -> (direction, length, axis angles, axis order, dofs), the root's
    orientation and order, and the hierarchy (child -> parent)."""
    bones, parents, section, bone = {}, {}, None, None
    root = {"axis": np.zeros(3), "order": "XYZ", "dofs": []}
    with open(path) as f:
        for line in f:
            words = line.split()
            if not words or words[0].startswith("#"):
                continue
            if words[0].startswith(":"):
                section = words[0]
                continue
            if section == ":root":
                if words[0] == "order":
                    root["dofs"] = words[1:]
                elif words[0] == "orientation":
                    root["axis"] = np.array([float(w) for w in words[1:4]])
                elif words[0] == "axis":
                    root["order"] = words[1]
            elif section == ":bonedata":
                if words[0] == "begin":
                    bone = {"dofs": []}
                elif words[0] == "end":
                    bones[bone["name"]] = bone
                elif words[0] == "name":
                    bone["name"] = words[1]
                elif words[0] == "direction":
                    bone["direction"] = np.array([float(w) for w in words[1:4]])
                elif words[0] == "length":
                    bone["length"] = float(words[1])
                elif words[0] == "axis":
                    bone["axis"] = np.array([float(w) for w in words[1:4]])
                    bone["order"] = words[4]
                elif words[0] == "dof":
                    bone["dofs"] = words[1:]
            elif section == ":hierarchy" and words[0] not in ("begin", "end"):
                for child in words[1:]:
                    parents[child] = words[0]
    return root, bones, parents


def _amc_frame(path, number):
    """Frame `number` (1-based) of an AMC file: segment -> values."""
    frame, found = {}, False
    with open(path) as f:
        for line in f:
            words = line.split()
            if not words or words[0].startswith((":", "#")):
                continue
            if len(words) == 1 and words[0].isdigit():
                if found:
                    break
                found = int(words[0]) == number
            elif found:
                frame[words[0]] = [float(w) for w in words[1:]]
    return frame


def _amc_positions(root, bones, parents, frame):
    """The Acclaim rule (CalciferZh/AMCParser's set_motion): C from the axis (extrinsic, in its
    order), L from the rotation dofs (extrinsic xyz, scipy's lower case), a bone's matrix the
    parent's times C L C^-1, its end the parent's end plus length times its matrix applied to
    its direction; the root at its translation. Returns {segment: end position}."""
    def c_of(angles, order):
        return Rotation.from_euler(order.lower(), [angles["XYZ".index(a)] for a in order.upper()],
                                   degrees=True)

    def l_of(dofs, values):
        angles = {d.lower(): v for d, v in zip(dofs, values)}
        return Rotation.from_euler("xyz", [angles.get(a, 0.0) for a in ("rx", "ry", "rz")],
                                   degrees=True)

    c = c_of(root["axis"], root["order"])
    values = frame["root"]
    root_r = c * l_of(root["dofs"], values) * c.inv()
    translation = np.array([values[root["dofs"].index(a)] for a in ("TX", "TY", "TZ")])
    matrices, ends = {"root": root_r}, {"root": translation}
    pending = [b for b in bones if b in parents]
    while pending:
        for name in list(pending):
            parent = parents[name]
            if parent not in matrices:
                continue
            bone = bones[name]
            c = c_of(bone["axis"], bone["order"])
            m = matrices[parent] * c * l_of(bone["dofs"], frame.get(name, [])) * c.inv()
            matrices[name] = m
            ends[name] = ends[parent] + bone["length"] * m.apply(bone["direction"])
            pending.remove(name)
    return ends


class ReportTest(CliTestCase):
    """One smooth --report run per file, each page opened once in one browser."""

    @classmethod
    def setUpClass(cls):
        cls.driver = None
        cls.driver = _driver()

    @classmethod
    def tearDownClass(cls):
        if cls.driver is not None:
            cls.driver.quit()

    def smooth_with_report(self, source, name, *flags):
        """smoothctl smooth SOURCE OUT --json --report DIR FLAGS: (summary, page path)."""
        out_dir = tmpdir("report", name)
        out = os.path.join(out_dir, name + os.path.splitext(source)[1])
        result = smoothctl("smooth", source, out, "--json", "--report", out_dir, *flags)
        self.assertExit(result, 0)
        page = os.path.join(out_dir, name + ".report.html")
        self.assertIn("report: " + page, result.stderr)
        return json.loads(result.stdout), page

    def open(self, page):
        """Loads the page; fails on anything its console said at warning level or above."""
        self.driver.get("file://" + os.path.abspath(page))
        self.assertTrue(self.driver.execute_script("return !!window.smoothdReport"),
                        "the page's script did not finish")
        logs = [e for e in self.driver.get_log("browser")
                if e["level"] in ("SEVERE", "WARNING")]
        self.assertEqual(logs, [], "console messages")

    def js(self, script, *args):
        return self.driver.execute_script(script, *args)

    def table_rows(self):
        """The summary table as shown: [(channel, {key: (text, value)}, is review)]."""
        return self.js("""
            return Array.from(document.querySelectorAll('#summary-table tbody tr')).map((tr) =>
              [tr.dataset.channel, Object.fromEntries(Array.from(tr.cells).map((td) =>
                [td.dataset.key, [td.textContent, td.dataset.value]])),
               tr.classList.contains('review')]);""")

    def assertNumbersEqualSummary(self, summary, rows):
        """Every metric the table shows is the summary's (the same double) and printed as
        smoothctl prints it (%.2f, %.4g; - for a max deviation the server did not give)."""
        by_name = {r["name"]: r for r in summary["results"]}
        self.assertEqual(sorted(name for name, _, _ in rows), sorted(by_name))
        for name, cells, review in rows:
            m = by_name[name]["metrics"]
            self.assertEqual(review, m["needs_review"], name)
            self.assertEqual(cells["needs_review"][0], "REVIEW" if m["needs_review"] else "", name)
            for key in ("sm1_before", "sm1_after", "pct_sm1", "sm2_before", "sm2_after", "pct_sm2"):
                self.assertEqual(float(cells[key][1]), float(m[key]), "%s %s" % (name, key))
                self.assertEqual(cells[key][0], "%.2f" % float(m[key]), "%s %s" % (name, key))
            self.assertEqual(float(cells["rms_deviation"][1]), float(m["rms_deviation"]), name)
            self.assertEqual(cells["rms_deviation"][0], "%.4g" % float(m["rms_deviation"]), name)
            if "max_abs_deviation" in m:
                self.assertEqual(cells["max_abs_deviation"][0], "%.4g" % float(m["max_abs_deviation"]))
            else:
                self.assertEqual(cells["max_abs_deviation"][0], "-")

    # --- BVH: the skeleton, smoothed as rotations with a B-spline and its derivatives ----------

    def bvh(self):
        if not hasattr(ReportTest, "_bvh"):
            source = shared("data/cmu/01_01.bvh")
            summary, page = self.smooth_with_report(
                source, "walk", "--filter", "bspline", "--control-points-per-second", "10",
                "--derivatives", "2")
            ReportTest._bvh = (source, summary, page)
        return ReportTest._bvh

    def test_bvh_page_numbers_equal_the_summary_and_review_comes_first(self):
        source, summary, page = self.bvh()
        self.open(page)
        rows = self.table_rows()
        self.assertNumbersEqualSummary(summary, rows)
        review = [r for _, _, r in rows]
        needing = sum(review)
        self.assertEqual(needing, int(summary["channels_needing_review"]))
        self.assertGreater(needing, 0, "10 control points a second over-smooth some channels")
        self.assertEqual(review, [True] * needing + [False] * (len(rows) - needing),
                         "the review channels first")
        # Within each part, by %SM1 descending (the page's default order).
        for part in (rows[:needing], rows[needing:]):
            pct = [float(c["pct_sm1"][1]) for _, c, _ in part]
            self.assertEqual(pct, sorted(pct, reverse=True))
        # The plotted channel is the table's first.
        self.assertEqual(self.js("return smoothdReport.selected()"), rows[0][0])
        # The rotation groups' table: the summary's geodesic metrics.
        groups = self.js("""return Array.from(document.querySelectorAll('#rotations-table tbody tr'))
            .map((tr) => [tr.dataset.rotation, Object.fromEntries(Array.from(tr.cells).map((td) =>
              [td.dataset.key, td.textContent]))]);""")
        self.assertEqual(sorted(g for g, _ in groups), sorted(g["name"] for g in summary["rotations"]))
        by_group = {g["name"]: g["metrics"] for g in summary["rotations"]}
        for name, cells in groups:
            self.assertEqual(cells["pct_sm1"], "%.2f" % float(by_group[name]["pct_sm1"]), name)
            self.assertEqual(cells["rms_deviation"], "%.4g" % float(by_group[name]["rms_deviation"]))

    def test_sorting_by_a_column_keeps_review_first(self):
        _, summary, page = self.bvh()
        self.open(page)
        from selenium.webdriver.common.by import By
        for key in ("rms_deviation", "pct_sm2"):
            self.driver.find_element(By.CSS_SELECTOR, "th[data-sort=%s]" % key).click()
            rows = self.table_rows()
            needing = int(summary["channels_needing_review"])
            self.assertTrue(all(r for _, _, r in rows[:needing]), key)
            for part in (rows[:needing], rows[needing:]):
                values = [float(c[key][1]) for _, c, _ in part]
                self.assertEqual(values, sorted(values, reverse=True), key)
            # A second click: ascending.
            self.driver.find_element(By.CSS_SELECTOR, "th[data-sort=%s]" % key).click()
            rows = self.table_rows()
            values = [float(c[key][1]) for _, c, _ in rows[needing:]]
            self.assertEqual(values, sorted(values), key)

    def test_skeleton_joints_are_the_bvh_forward_kinematics(self):
        source, _, page = self.bvh()
        self.open(page)
        joints, names, motion = _bvh_hierarchy(source)
        self.assertEqual(self.js("return smoothdReport.nodes"), [j[0] for j in joints])
        for frame in (0, 700, 2000):
            page_positions = np.array(self.js("return smoothdReport.positions(arguments[0], 'raw')", frame))
            # The page draws float32 samples: angles to ~1e-7 relative, positions to ~1e-5.
            reference = _bvh_positions(joints, names, motion[frame])
            self.assertLess(float(np.max(np.abs(page_positions - reference))), 1e-3, frame)
            # A real pose: the figure spans ~ the person's size in the file's units.
            self.assertGreater(float(np.ptp(reference[:, 1])), 10.0)

    def test_playback_moves_the_skeleton(self):
        _, _, page = self.bvh()
        self.open(page)
        from selenium.webdriver.common.by import By
        before = _png(self.driver, "stage")
        points_before = self.js("return smoothdReport.screenPoints()")
        self.driver.find_element(By.ID, "play").click()
        self.driver.execute_async_script("""const done = arguments[arguments.length - 1];
            const wait = () => smoothdReport.frame() >= 60 ? done() : setTimeout(wait, 20);
            wait();""")
        self.driver.find_element(By.ID, "play").click()  # Pause.
        self.assertFalse(self.js("return smoothdReport.playing()"))
        frame = self.js("return smoothdReport.frame()")
        self.assertGreaterEqual(frame, 60)
        self.assertEqual(self.driver.find_element(By.ID, "frame").get_attribute("value"), str(frame))
        after = _png(self.driver, "stage")
        points_after = self.js("return smoothdReport.screenPoints()")
        changed = np.any(np.abs(before.astype(int) - after.astype(int)) > 40, axis=2)
        rows, cols = np.nonzero(changed)
        self.assertGreater(len(rows), 50, "the frames' pictures differ")
        # Where they differ is where the skeleton was or went: within its joints' box at the
        # two frames (screen pixels, the page's own projection), give or take a line's width.
        scale = before.shape[1] / self.js("return document.getElementById('stage').clientWidth")
        box = np.array(points_before + points_after, dtype=float) * scale
        self.assertGreaterEqual(cols.min(), box[:, 0].min() - 8)
        self.assertLessEqual(cols.max(), box[:, 0].max() + 8)
        self.assertGreaterEqual(rows.min(), box[:, 1].min() - 8)
        self.assertLessEqual(rows.max(), box[:, 1].max() + 8)
        # The joints whose channels (or rotation group) need review, and only those, in red.
        _, summary, _ = self.bvh()
        columns = self.js("return smoothdReport.meta.columns")
        review = {r["name"] for r in summary["results"] if r["metrics"]["needs_review"]}
        for g in summary["rotations"]:
            if g["metrics"]["needs_review"]:
                review.update(g["channels"])
        nodes = self.js("return smoothdReport.meta.figure.nodes")
        expected = [n["name"] for n in nodes
                    if any(columns[op[0]] in review for op in n["rot"] + n["trans"])]
        self.assertTrue(expected)
        self.assertEqual(self.js("return smoothdReport.reviewNodes"), expected)
        red = np.all(np.abs(after.astype(int) - [0xd6, 0x27, 0x28]) <= 30, axis=2)
        self.assertGreater(int(red.sum()), 20, "review joints drawn in red")
        # Side by side: the original in the left half, the smoothed in the right.
        self.js("const l = document.getElementById('layout'); l.value = 'side'; l.dispatchEvent(new Event('change'));")
        points = self.js("return smoothdReport.screenPoints()")
        half = self.js("return document.getElementById('stage').clientWidth") / 2
        self.assertEqual(len(points), 2 * len(nodes))
        self.assertTrue(all(p[0] < half for p in points[:len(nodes)]), "original on the left")
        self.assertTrue(all(p[0] > half for p in points[len(nodes):]), "smoothed on the right")
        # A click on a joint plots its channel: one of its own, one needing review if it has one.
        self.js("const l = document.getElementById('layout'); l.value = 'overlay'; l.dispatchEvent(new Event('change'));")
        points = self.js("return smoothdReport.screenPoints()")
        i = [n["name"] for n in nodes].index(expected[0])
        stage = self.driver.find_element(By.ID, "stage")
        from selenium.webdriver.common.action_chains import ActionChains
        ActionChains(self.driver).move_to_element_with_offset(
            stage, int(points[len(nodes) + i][0] - stage.size["width"] / 2),
            int(points[len(nodes) + i][1] - stage.size["height"] / 2)).click().perform()
        picked = self.js("return smoothdReport.selected()")
        own = [columns[op[0]] for op in nodes[i]["rot"] + nodes[i]["trans"]]
        self.assertIn(picked, own)
        self.assertIn(picked, review)
        # The keyboard: space plays and pauses, the arrows step.
        self.js("smoothdReport.setFrame(20)")
        body = self.driver.find_element(By.TAG_NAME, "body")
        from selenium.webdriver.common.keys import Keys
        body.send_keys(Keys.ARROW_RIGHT)
        self.assertEqual(self.js("return smoothdReport.frame()"), 21)
        body.send_keys(Keys.SHIFT, Keys.ARROW_LEFT)
        self.assertEqual(self.js("return smoothdReport.frame()"), 11)
        body.send_keys(" ")
        self.assertTrue(self.js("return smoothdReport.playing()"))
        body.send_keys(" ")
        self.assertFalse(self.js("return smoothdReport.playing()"))
        # The slider moves the playback too.
        self.js("const s = document.getElementById('frame'); s.value = '5'; s.dispatchEvent(new Event('input'));")
        self.assertEqual(self.js("return smoothdReport.frame()"), 5)

    def test_brushing_a_plot_zooms_to_the_brushed_frames(self):
        _, summary, page = self.bvh()
        self.open(page)
        from selenium.webdriver.common.action_chains import ActionChains
        from selenium.webdriver.common.by import By
        frames = self.js("return smoothdReport.meta.frames")
        label = self.driver.find_element(By.ID, "range-label")
        self.assertEqual((label.get_attribute("data-first"), label.get_attribute("data-last")),
                         ("0", str(frames - 1)))
        plot = self.driver.find_element(By.ID, "plot-signal")
        width = plot.size["width"]
        signal_before = _png(self.driver, "plot-signal")
        # Drag from 30 % to 60 % of the plotting area (64 px left margin, 10 px right).
        area = width - 74
        x0, x1 = 64 + 0.3 * area, 64 + 0.6 * area
        ActionChains(self.driver).move_to_element_with_offset(plot, int(x0 - width / 2), 0) \
            .click_and_hold().move_by_offset(int(x1 - x0), 0).release().perform()
        first, last = self.js("return smoothdReport.range()")
        self.assertAlmostEqual(first, 0.3 * (frames - 1), delta=frames / area * 2)
        self.assertAlmostEqual(last, 0.6 * (frames - 1), delta=frames / area * 2)
        self.assertEqual(label.get_attribute("data-first"), str(round(first)))
        self.assertEqual(label.get_attribute("data-last"), str(round(last)))
        self.assertFalse(np.array_equal(signal_before, _png(self.driver, "plot-signal")))
        # The strip above zooms too, over the whole clip: 10 % to 20 %.
        strip = self.driver.find_element(By.ID, "overview")
        x0, x1 = 64 + 0.1 * area, 64 + 0.2 * area
        ActionChains(self.driver).move_to_element_with_offset(strip, int(x0 - width / 2), 0) \
            .click_and_hold().move_by_offset(int(x1 - x0), 0).release().perform()
        first, last = self.js("return smoothdReport.range()")
        self.assertAlmostEqual(first, 0.1 * (frames - 1), delta=frames / area * 2)
        self.assertAlmostEqual(last, 0.2 * (frames - 1), delta=frames / area * 2)
        # Under the pointer, the samples' values at its frame.
        ActionChains(self.driver).move_to_element_with_offset(plot, int(64 + 0.5 * area - width / 2), 0).perform()
        readout = self.driver.find_element(By.ID, "readout")
        frame = int(readout.get_attribute("data-frame"))
        self.assertAlmostEqual(frame, 0.15 * (frames - 1), delta=frames / area * 2)
        raw, smooth = self.js("const s = smoothdReport.series(); return [s.raw[arguments[0]], s.smooth[arguments[0]]]", frame)
        self.assertIn("frame %d (%.3f s): raw %s, smoothed %s," % (
            frame + 1, frame / 120.0, "%.4g" % raw, "%.4g" % smooth), readout.text)
        # "Scale to the smoothed line": the velocity plot redrawn to the smoothed line's range.
        velocity = _png(self.driver, "plot-velocity")
        self.driver.find_element(By.ID, "scale-smoothed").click()
        self.assertFalse(np.array_equal(velocity, _png(self.driver, "plot-velocity")))
        self.driver.find_element(By.ID, "scale-smoothed").click()
        self.assertTrue(np.array_equal(velocity, _png(self.driver, "plot-velocity")))
        self.driver.find_element(By.ID, "reset-zoom").click()
        self.assertEqual(self.js("return smoothdReport.range()"), [0, frames - 1])

    def test_velocity_of_a_channel_alone_is_the_fits_derivative(self):
        # With --rotations channels each channel is its own B-spline, whose velocity the
        # server returns: the page plots it, said so in the plot's title.
        source = shared("data/cmu/01_01.bvh")
        summary, page = self.smooth_with_report(
            source, "channels", "--filter", "bspline", "--control-points-per-second", "10",
            "--derivatives", "2", "--rotations", "channels")
        self.open(page)
        self.assertTrue(self.js("return smoothdReport.meta.fitDerivatives"))
        velocity = np.loadtxt(os.path.join(os.path.dirname(page), "channels.bvh.velocity.csv"),
                              delimiter=",", skiprows=1)
        name = self.js("return smoothdReport.selected()")
        column = self.js("return smoothdReport.meta.columns.indexOf(arguments[0])", name)
        shown = np.array(self.js("return Array.from(smoothdReport.series().velSmooth)"))
        header = open(os.path.join(os.path.dirname(page), "channels.bvh.velocity.csv")).readline()
        csv_column = header.strip().split(",").index(name)
        np.testing.assert_allclose(shown, velocity[:, csv_column], rtol=1e-6, atol=1e-4)
        self.assertTrue(self.js("return smoothdReport.series().fitVelocity"))

    # --- C3D: markers, gaps filled by the spline -----------------------------------------------

    def c3d(self):
        if not hasattr(ReportTest, "_c3d"):
            source = shared("data/c3d/Vicon.c3d")
            summary, page = self.smooth_with_report(
                source, "vicon", "--filter", "bspline", "--control-points-per-second", "10")
            ReportTest._c3d = (source, summary, page)
        return ReportTest._c3d

    def test_c3d_markers_and_gaps(self):
        source, summary, page = self.c3d()
        self.open(page)
        self.assertNumbersEqualSummary(summary, self.table_rows())
        self.assertEqual(self.js("return smoothdReport.meta.figure.kind"), "markers")
        # Each marker is its three channels: the positions the page draws are the samples.
        names = self.js("return smoothdReport.nodes")
        columns = self.js("return smoothdReport.meta.columns")
        dump = tmp("report", "vicon.csv")
        self.assertExit(smoothctl("smooth", source, dump, "--filter", "none", server=None), 0)
        samples = np.genfromtxt(dump, delimiter=",", skip_header=1)
        header = open(dump).readline().strip().split(",")
        frame = 100
        positions = np.array(self.js("return smoothdReport.positions(arguments[0], 'raw')", frame),
                             dtype=float)
        for i, marker in enumerate(names):
            for k, axis in enumerate("XYZ"):
                expected = samples[frame, header.index("%s.%s" % (marker, axis))]
                if math.isnan(expected):
                    self.assertTrue(math.isnan(positions[i][k]))
                else:
                    self.assertAlmostEqual(positions[i][k], expected, delta=abs(expected) * 1e-6 + 1e-4)
        self.assertEqual(len(names) * 3, sum(1 for c in columns if c.rsplit(".", 1)[-1] in "XYZ"))
        # A channel with gaps: the page's gaps are the server's, shaded as filled.
        with_gaps = [r for r in summary["results"] if r["gaps"]]
        self.assertTrue(with_gaps, "Vicon.c3d has occlusion gaps")
        r = max(with_gaps, key=lambda r: max(int(g["frame_count"]) for g in r["gaps"]))
        self.assertTrue(self.js("return smoothdReport.selectChannel(arguments[0])", r["name"]))
        shown = self.js("return smoothdReport.meta.channels.find((c) => c.name === arguments[0]).gaps",
                        r["name"])
        self.assertEqual(shown, [[int(g["first_frame"]), int(g["frame_count"]), g["filled"]]
                                 for g in r["gaps"]])
        gap = max(r["gaps"], key=lambda g: int(g["frame_count"]))
        self.assertTrue(gap["filled"], "a B-spline fills its gaps")
        centre = int(gap["first_frame"]) + int(gap["frame_count"]) / 2
        frames = int(self.js("return smoothdReport.meta.frames"))
        image = _png(self.driver, "plot-signal")
        css_width = self.js("return document.getElementById('plot-signal').clientWidth")
        scale = image.shape[1] / css_width
        x = int((64 + centre / (frames - 1) * (css_width - 74)) * scale)
        pixel = image[int(20 * scale), x].astype(int)  # Just inside the plot's top edge.
        self.assertTrue(pixel[0] > 240 and pixel[2] < 225 and pixel[1] > pixel[2],
                        "a filled gap is shaded orange, found %s" % pixel)

    def test_trc_markers_are_the_c3ds(self):
        source, _, page = self.c3d()
        trc = tmp("report", "trc", "vicon.trc")
        self.assertExit(smoothctl("smooth", source, trc, "--filter", "none"), 0)
        trc_page = tmp("report", "trc", "page.html")
        self.assertExit(smoothctl("report", trc, trc, "--html", trc_page, server=False), 0)
        self.open(page)
        c3d_markers = self.js("return smoothdReport.nodes")
        self.assertEqual(self.js("return smoothdReport.meta.figure.up"), 2)  # C3D: z up.
        self.open(trc_page)
        self.assertEqual(self.js("return smoothdReport.nodes"), c3d_markers)
        self.assertEqual(self.js("return smoothdReport.meta.figure.up"), 1)  # OpenSim: y up.
        self.assertEqual(self.js("return smoothdReport.meta.figure.kind"), "markers")

    # --- report IN SMOOTHED: two files, metrics computed by smoothctl --------------------------

    def test_report_of_two_files_measures_as_the_server(self):
        source = shared("data/cmu/11_01.amc")
        asf = shared("data/cmu/11.asf")
        out = tmp("report", "two", "smooth.csv")
        csv_in = tmp("report", "two", "in.csv")
        result = smoothctl("smooth", source, out, "--asf", asf, "--json", "--filter", "bspline",
                           "--control-points", "200", "--rotations", "channels")
        self.assertExit(result, 0)
        summary = json.loads(result.stdout)
        # The original as CSV too: report reads any two files of the clip.
        self.assertExit(smoothctl("smooth", source, csv_in, "--asf", asf, "--filter", "none",
                                  "--rotations", "channels"), 0)
        page = tmp("report", "two", "page.html")
        result = smoothctl("report", csv_in, out, "--html", page, "--rotations", "channels",
                           server=False)
        self.assertExit(result, 0)
        self.assertIn("-> " + page, result.stdout)
        self.open(page)
        rows = self.table_rows()
        by_name = {r["name"]: r["metrics"] for r in summary["results"]}
        self.assertEqual(sorted(n for n, _, _ in rows), sorted(by_name))
        # The smoothed CSV holds the server's samples exactly (shortest round-trip digits):
        # the same sums, to their order of summation. The server's RMS deviation of a B-spline
        # fitted as the frames arrive is the fit's residual sum of squares (it reports no max
        # deviation then), the page's the samples' differences: equal to rounding of the
        # squares' sum, ~1e-8 relative.
        for name, cells, review in rows:
            m = by_name[name]
            for key in ("sm1_before", "sm1_after", "pct_sm1", "sm2_before", "sm2_after",
                        "pct_sm2"):
                self.assertClose(float(cells[key][1]), float(m[key]), 1e-12, "%s %s" % (name, key))
            # (A constant channel's residual sum is 0 to rounding: 1e-12 absolute.)
            rms, expected = float(cells["rms_deviation"][1]), float(m["rms_deviation"])
            self.assertLessEqual(abs(rms - expected), (1e-12 if "max_abs_deviation" in m else 1e-6)
                                 * abs(expected) + 1e-12, name)
            if "max_abs_deviation" in m:
                self.assertClose(float(cells["max_abs_deviation"][1]), float(m["max_abs_deviation"]),
                                 1e-12, name)
            self.assertEqual(review, m["needs_review"], name)
        self.assertEqual(self.js("return smoothdReport.meta.figure.kind"), "none")

    def test_amc_skeleton_is_the_acclaim_forward_kinematics(self):
        source = shared("data/cmu/01_01.amc")
        asf = shared("data/cmu/01.asf")
        page = tmp("report", "amc", "page.html")
        # The file against itself: nothing smoothed, every %SM1 0 (an identity).
        result = smoothctl("report", source, source, "--asf", asf, "--html", page, server=False)
        self.assertExit(result, 0)
        self.assertIn(", 0 need review ->", result.stdout)
        self.open(page)
        for _, cells, review in self.table_rows():
            self.assertEqual(float(cells["pct_sm1"][1]), 0.0)
            self.assertFalse(review)
        root, bones, parents = _asf(asf)
        names = self.js("return smoothdReport.nodes")
        for frame in (1, 900, 2400):
            reference = _amc_positions(root, bones, parents, _amc_frame(source, frame))
            shown = np.array(self.js("return smoothdReport.positions(arguments[0], 'raw')", frame - 1))
            self.assertEqual(sorted(names), sorted(reference))
            expected = np.array([reference[n] for n in names])
            self.assertLess(float(np.max(np.abs(shown - expected))), 1e-3, frame)
            self.assertGreater(float(np.ptp(expected[:, 1])), 10.0, "a standing figure")

    def test_numbers_are_printed_as_printf_prints_them(self):
        # The page prints with %.2f and %.4g as smoothctl's table does; C rounds the double's
        # exact value with ties to even, JavaScript's toFixed ties up (7.125 -> 7.13): the
        # page's own formatting against Python's (C's) on ties, carries and random values.
        _, _, page = self.c3d()
        self.open(page)
        rng = np.random.default_rng(7)
        values = [7.125, -7.125, 0.125, 2.5, 0.005, 1234.5, 99999.0, 9.9995, 0.00099999,
                  0.0001234, 0.000099995, 123456789.0, 1e-7, 0.0, -0.001, 1e20]
        values += [k / 8 for k in range(-80, 80)] + [k / 1000 for k in range(0, 2000, 5)]
        values += list(rng.choice([-1, 1], 500) * 10 ** rng.uniform(-8, 9, 500))
        values += [round(v, 3) for v in 10 ** rng.uniform(-2, 4, 500)]
        shown = self.js("""const f = smoothdReport.format;
            return arguments[0].map((v) => [f.fixed2(v), f.general4(v)]);""", [float(v) for v in values])
        for v, (fixed, general) in zip(values, shown):
            self.assertEqual((fixed, general), ("%.2f" % v, "%.4g" % v), repr(v))

    def test_bad_requests_are_named(self):
        source = shared("data/cmu/01_01.bvh")
        page = tmp("report", "bad", "page.html")
        result = smoothctl("report", source, source, "--html", page, "--channels", "Hips.Nope",
                           server=False)
        self.assertExit(result, 2)
        self.assertIn("smoothctl report: --channels: 'Hips.Nope' is not a channel of", result.stderr)
        self.assertFalse(os.path.exists(page))
        other = shared("data/synthetic/sinusoidal.bvh")
        result = smoothctl("report", source, other, "--html", page, server=False)
        self.assertExit(result, 4)
        self.assertRegex(result.stderr, r"smoothctl report: .*sinusoidal\.bvh against .*01_01\.bvh: "
                                        r"the smoothed file has \d+ (frames|channels)")
        self.assertFalse(os.path.exists(page))

    def test_channels_limits_the_per_channel_views(self):
        source = shared("data/cmu/01_01.bvh")
        page = tmp("report", "some", "page.html")
        result = smoothctl("report", source, source, "--html", page, "--channels",
                           "Hips.Zrotation,LeftLeg.Xrotation", server=False)
        self.assertExit(result, 0)
        self.open(page)
        options = self.js("return Array.from(document.querySelectorAll('#channel-select option')).map((o) => o.value)")
        self.assertEqual(sorted(options), ["Hips.Zrotation", "LeftLeg.Xrotation"])
        # The table keeps every channel; the figure is still drawn whole.
        self.assertEqual(len(self.table_rows()), 96)
        self.assertGreater(len(self.js("return smoothdReport.nodes")), 30)
