"""smoothctl smooth and stream with the filters beyond the paper: each one's flags reach the
server, and what comes back equals the filter's definition computed here (scipy's filtfilt,
savgol_filter, make_lsq_spline and make_smoothing_spline, the Whittaker and P-spline normal
equations, the 1-euro authors' own conformance vectors), with what the server chose (m, lambda,
effective dof, criterion scores, robust outliers, gaps, unwrapping) reported in --json and in the
table; flags a filter does not read are the client's usage errors, out-of-range values the
server's."""

import json
import math
import re

import numpy as np

import cli_context as ctx
import harness
import references as ref
from cli_context import RATE, CliTestCase, amc_paths, shared, smoothctl, tmp

NAMES = ["arm.rx", "hip.tx", "pressure"]  # A rotation, a position, another (csv_format.cc).


def synthetic(frames=600, seed=11):
    """Three noisy channels at 120 Hz: slow sines under white noise, no gap."""
    rng = np.random.default_rng(seed)
    t = np.arange(frames) / RATE
    data = np.column_stack([
        30 * np.sin(2 * np.pi * 0.7 * t) + 10 * np.sin(2 * np.pi * 2.3 * t),
        100 + 5 * t + 3 * np.cos(2 * np.pi * 1.1 * t),
        2 + np.sin(2 * np.pi * 0.4 * t)])
    return data + rng.standard_normal(data.shape) * [0.5, 0.2, 0.05]


def capabilities():
    """{filter: {parameter: default}} as the server lists them (GetCapabilities)."""
    result = smoothctl("capabilities", "--json")
    if result.returncode != 0:
        raise AssertionError("capabilities exited %d: %s" % (result.returncode, result.stderr))
    return {f["name"]: {p["name"]: p["default_value"] for p in f.get("parameters", [])}
            for f in json.loads(result.stdout)["filters"]}


class FiltersTest(CliTestCase):

    @classmethod
    def setUpClass(cls):
        cls.csv = tmp("filters", "in.csv")
        cls.values = ref.write_csv(cls.csv, NAMES, synthetic(), rate=RATE)

    def smooth(self, name, *flags, source=None, code=0):
        """smoothctl smooth SOURCE OUT FLAGS --json: (output values, {channel: result})."""
        out = tmp("filters", name)
        result = smoothctl("smooth", source or self.csv, out, *flags, "--json")
        self.assertExit(result, code)
        if code != 0:
            return None, result
        results = {r["name"]: r for r in json.loads(result.stdout)["results"]}
        return out, results

    def smooth_csv(self, name, *flags):
        out, results = self.smooth(name, *flags)
        return ref.Csv(out).values, results

    # -- Offline filters equal to their definitions --------------------------------------------

    def test_butterworth_cutoff_6_equals_scipy_filtfilt_butter_2(self):
        out, results = self.smooth_csv("butter6.csv", "--filter", "butterworth", "--cutoff", "6")
        # order 2: smoothd.proto's default; 6 / 60 of the 60 Hz Nyquist frequency.
        self.assertClose(out, ref.butterworth(self.values, 6.0, RATE, order=2), 1e-9,
                         "filtfilt(butter(2, 6/60))")
        for r in results.values():
            self.assertEqual((r["filter"], r["gap_fill"], r["gaps"]),
                             ("butterworth", "interpolation", []))
        out, _ = self.smooth_csv("butter4.csv", "--filter", "butterworth", "--order", "4",
                                 "--cutoff", "10")
        self.assertClose(out, ref.butterworth(self.values, 10.0, RATE, order=4), 1e-9,
                         "filtfilt(butter(4, 10/60))")

    def test_savitzky_golay_equals_scipy_savgol_filter(self):
        out, results = self.smooth_csv("savgol-default.csv", "--filter", "savgol")
        # No flag: nothing sent, the server's default window 11, polyorder 3 (smoothd.proto).
        self.assertClose(out, ref.savitzky_golay(self.values, 11, 3), 1e-9, "savgol(11, 3)")
        self.assertEqual({r["filter"] for r in results.values()}, {"savitzky_golay"})
        out, _ = self.smooth_csv("savgol-15-2.csv", "--filter", "savitzky_golay", "--window", "15",
                                 "--polyorder", "2")
        self.assertClose(out, ref.savitzky_golay(self.values, 15, 2), 1e-9, "savgol(15, 2)")

    def test_running_median_equals_scipy_median_filter_with_its_gaps_reported(self):
        # A filter added through the server's registry alone: smoothctl's --filter and --window
        # reach it with no client edit (the flags come from the server's parameter tables).
        spiked = synthetic(300, seed=5)
        spiked[[30, 31, 120, 200], 0] += [80.0, -60.0, 120.0, -150.0]  # arm.rx: degrees, |step| < 180.
        spiked[50:53, 1] = np.nan  # Shorter than the window: filled.
        spiked[150:170, 2] = np.nan  # Longer: its middle is not.
        source = tmp("filters", "spiked.csv")
        ref.write_csv(source, NAMES, spiked, rate=RATE)
        values = ref.Csv(source).values  # As smoothctl reads them.
        for window in (5, 9):
            out, results = self.smooth("median-%d.csv" % window, "--filter", "running_median",
                                       "--window", str(window), source=source)
            # A median is one of its window's samples: equal to the bit, not to a tolerance.
            want = ref.running_median(values, window)
            got = ref.Csv(out).values
            self.assertTrue(np.array_equal(got, want, equal_nan=True), "window %d" % window)
            self.assertEqual({r["gap_fill"] for r in results.values()}, {"window"})
            self.assertEqual([g.get("filled", False) for g in results["hip.tx"]["gaps"]], [True])
            self.assertEqual([g.get("filled", False) for g in results["pressure"]["gaps"]],
                             [False])
        # The default window is the server's (capabilities), 5.
        out, _ = self.smooth("median-default.csv", "--filter", "running_median", source=source)
        self.assertEqual(capabilities()["running_median"]["window"], "5")
        self.assertTrue(np.array_equal(ref.Csv(out).values, ref.running_median(values, 5),
                                       equal_nan=True))

    def test_whittaker_fixed_lambda_equals_the_penalized_normal_equations(self):
        for lam, order in ((50.0, 2), (400.0, 3)):
            out, results = self.smooth_csv("whittaker-%g.csv" % lam, "--filter", "whittaker",
                                           "--lambda", repr(lam), "--penalty-order", str(order))
            for k, name in enumerate(NAMES):
                z, h = ref.whittaker(self.values[:, k], lam, order)
                self.assertClose(out[:, k], z, 1e-9, "%s lambda %g d %d" % (name, lam, order))
                r = results[name]
                self.assertEqual(r["lambda"], lam)
                self.assertAlmostEqual(r["effective_dof"], h.sum(), delta=1e-6 * h.sum())
                self.assertNotIn("auto_choice", r, "a given lambda is not chosen")

    def assertMinimumOfCriterion(self, criterion, flags, score_of):
        """Whittaker with lambda chosen by `criterion`: the output at the reported lambda, its
        dof and score computed here, and the score higher either side of that lambda."""
        out, results = self.smooth_csv("whittaker-%s.csv" % criterion, "--filter", "whittaker",
                                       *flags)
        for k, name in enumerate(NAMES):
            y, r = self.values[:, k], results[name]
            lam = r["lambda"]
            z, h = ref.whittaker(y, lam)
            what = "%s %s" % (name, criterion)
            self.assertClose(out[:, k], z, 1e-8, what + " output at the reported lambda")
            self.assertAlmostEqual(r["effective_dof"], h.sum(), delta=1e-6 * h.sum())
            self.assertEqual(r["auto_choice"]["criterion"], criterion)
            score = score_of(y, z, h)
            self.assertAlmostEqual(r["auto_choice"]["score"], score, delta=1e-6 * score,
                                   msg=what)
            # The search stops within 1e-3 decades of the minimum (core/penalized/lambda_search.h): 0.04
            # decades either side the criterion is higher.
            for other in (lam * 1.1, lam / 1.1):
                z2, h2 = ref.whittaker(y, other)
                self.assertGreater(score_of(y, z2, h2), score * (1 - 1e-9), what)

    def test_whittaker_gcv_chooses_a_minimum_of_gcv(self):
        self.assertMinimumOfCriterion("gcv", [], lambda y, z, h: ref.gcv(y, z, h.sum()))

    def test_whittaker_loo_chooses_a_minimum_of_leave_one_out(self):
        # AutoChoice.criterion: "gcv", "loo" (leave-one-out) or "sm1_band" (smoothd.proto).
        self.assertMinimumOfCriterion("loo", ["--criterion", "loo"], ref.loo)

    def test_pspline_fixed_lambda_and_derivative_equal_eilers_marx(self):
        out_path, results = self.smooth("pspline.csv", "--filter", "pspline", "--control-points",
                                        "40", "--lambda", "5", "--derivatives", "1")
        out, velocity = ref.Csv(out_path).values, ref.Csv(out_path + ".velocity.csv").values
        t = np.arange(len(self.values)) / RATE
        for k, name in enumerate(NAMES):
            curve, trace = ref.pspline(self.values[:, k], RATE, 40, 5.0)
            self.assertClose(out[:, k], curve(t), 1e-8, name)
            self.assertClose(velocity[:, k], curve.derivative(1)(t), 1e-7, name + " velocity")
            r = results[name]
            self.assertEqual((r["control_points"], r["lambda"]), ("40", 5.0))
            self.assertAlmostEqual(r["effective_dof"], trace, delta=1e-6 * trace)

    def test_pspline_gcv_uses_the_default_knots_and_reports_its_choice(self):
        out, results = self.smooth_csv("pspline-gcv.csv", "--filter", "pspline")
        # The default rule as GetCapabilities lists it ("K knot spans a second + degree"): over
        # the clip's 599 / 120 s, ceil(599 / 120 x K) spans, + degree 3.
        rule = capabilities()["pspline"]["control_points"]
        per_second = float(re.match(r"([0-9.]+) knot spans a second \+ degree$", rule).group(1))
        m = math.ceil((len(self.values) - 1) / RATE * per_second) + 3
        t = np.arange(len(self.values)) / RATE
        for k, name in enumerate(NAMES):
            r = results[name]
            self.assertEqual(r["control_points"], str(m))
            curve, trace = ref.pspline(self.values[:, k], RATE, m, r["lambda"])
            self.assertClose(out[:, k], curve(t), 1e-8, name)
            self.assertAlmostEqual(r["effective_dof"], trace, delta=1e-6 * trace)
            score = ref.gcv(self.values[:, k], curve(t), trace)
            self.assertEqual(r["auto_choice"]["criterion"], "gcv")
            self.assertAlmostEqual(r["auto_choice"]["score"], score, delta=1e-6 * score)

    def test_constant_velocity_rts_equals_the_cubic_smoothing_spline(self):
        out, results = self.smooth_csv("cv.csv", "--filter", "cv", "--measurement-noise", "0.5",
                                       "--process-noise", "100")
        self.assertClose(out, np.column_stack(
            [ref.rts_constant_velocity(self.values[:, k], RATE, 0.5, 100.0) for k in range(3)]),
            1e-8, "RTS vs make_smoothing_spline(lam = 0.25 / 100)")
        self.assertEqual({r["gap_fill"] for r in results.values()}, {"smoother"})
        # No flag: the defaults GetCapabilities lists apply (nothing is sent).
        defaults = capabilities()["constant_velocity"]
        sigma, q = float(defaults["measurement_noise"]), float(defaults["process_noise"])
        out, _ = self.smooth_csv("cv-default.csv", "--filter", "constant_velocity")
        self.assertClose(out, np.column_stack(
            [ref.rts_constant_velocity(self.values[:, k], RATE, sigma, q) for k in range(3)]),
            1e-7, "RTS with the listed defaults")

    def test_constant_velocity_forward_only_is_causal_and_equals_the_stream(self):
        changed = self.values.copy()
        changed[300:] += 5.0
        changed_csv = tmp("filters", "cv-changed.csv")
        ref.write_csv(changed_csv, NAMES, changed, rate=RATE)
        flags = ["--filter", "cv", "--measurement-noise", "0.5", "--process-noise", "100"]
        a, results = self.smooth_csv("cv-forward.csv", *flags, "--forward-only")
        b_path, _ = self.smooth("cv-forward-changed.csv", *flags, "--forward-only",
                                source=changed_csv)
        b = ref.Csv(b_path).values
        np.testing.assert_array_equal(a[:300], b[:300])  # Frames before the change: unchanged.
        self.assertGreater(np.min(np.abs(b[300:] - a[300:])[-100:]), 1.0)
        self.assertEqual({r["gap_fill"] for r in results.values()}, {"prediction"})
        smoothed, _ = self.smooth_csv("cv-rts.csv", *flags)
        self.assertGreater(ref.rel_err(a, smoothed), 1e-3, "forward-only is not the smoother")
        streamed = tmp("filters", "cv-stream.csv")
        self.assertExit(smoothctl("stream", self.csv, streamed, *flags), 0)
        self.assertClose(ref.Csv(streamed).values, a, 1e-12, "stream = smooth --forward-only")

    def test_one_euro_reproduces_the_authors_conformance_vectors(self):
        # groundTruth.csv (casiez/OneEuroFilter): timestamp, signal, noisy, filtered at 120 Hz,
        # mincutoff 1, beta 0.1, dcutoff 1; their checker accepts |error| <= 0.001.
        truth_path = shared("reference/one_euro/groundTruth.csv")
        truth = ref.Csv(truth_path)
        expected = truth.column("filtered")
        flags = ["--filter", "1euro", "--min-cutoff", "1", "--beta", "0.1", "--d-cutoff", "1"]
        out, results = self.smooth("one-euro.csv", *flags, source=truth_path)
        offline = ref.Csv(out).column("noisy")
        self.assertLessEqual(float(np.max(np.abs(offline - expected))), 0.001, "SmoothClip")
        self.assertEqual(results["noisy"]["filter"], "one_euro")
        streamed = tmp("filters", "one-euro-stream.csv")
        self.assertExit(smoothctl("stream", truth_path, streamed, *flags, "--frames-per-request",
                                  "16"), 0)
        online = ref.Csv(streamed).column("noisy")
        self.assertLessEqual(float(np.max(np.abs(online - expected))), 0.001, "StreamFilter")

    # -- B-spline: automatic m, robust fit -----------------------------------------------------

    def rz(self):
        """The paper's clip (CMU 11_01, read in place) and its values."""
        amc, asf = amc_paths()
        return amc, ref.Amc(amc, asf)

    def test_auto_sm1_on_the_papers_channel_lands_in_the_papers_band(self):
        amc, clip = self.rz()
        out, results = self.smooth("auto-sm1.amc", "--channels", "root.RZ", "--control-points",
                                   "auto:sm1", source=amc)
        r = results["root.RZ"]
        m, pct = int(r["control_points"]), r["metrics"]["pct_sm1"]
        # The paper's rule of thumb (Section 2.4): 10-15 %, the server's default band.
        self.assertGreaterEqual(pct, 10.0)
        self.assertLessEqual(pct, 15.0)
        self.assertEqual(r["auto_choice"]["criterion"], "sm1_band")
        self.assertTrue(r["auto_choice"]["in_band"])
        self.assertAlmostEqual(r["auto_choice"]["score"], pct, delta=1e-9)
        y = clip.column("root.RZ")
        spline, t = ref.lsq_spline(y, m, RATE)
        written = ref.Amc(out, amc_paths()[1]).column("root.RZ")
        self.assertClose(written, spline(t), 1e-9, "root.RZ vs make_lsq_spline(m = %d)" % m)
        self.assertAlmostEqual(pct, ref.pct(ref.sm1(y), ref.sm1(spline(t))), delta=1e-7)
        self.assertEqual({n: x["filter"] for n, x in results.items() if n != "root.RZ"},
                         {n: "none" for n in clip.names if n != "root.RZ"})
        # The table says the same: the chosen m and the criterion's %SM1.
        table = smoothctl("smooth", amc, tmp("filters", "auto-sm1-table.amc"), "--channels",
                          "root.RZ", "--control-points", "auto:sm1")
        self.assertExit(table, 0)
        row = ref.table_rows(ref.parse_tables(table.stdout)[table.stdout.splitlines()[0]])
        self.assertEqual(row["root.RZ"]["m"], str(m))
        self.assertEqual(row["root.RZ"]["chosen by"], "sm1_band %.2f%%" % pct)
        self.assertEqual(row["root.TX"]["m"], "-")

    def test_sm1_band_and_search_bounds_flags_reach_the_server(self):
        amc, clip = self.rz()
        _, results = self.smooth("auto-band.amc", "--channels", "root.RZ", "--control-points",
                                 "auto:sm1", "--sm1-band", "20,25", source=amc)
        r = results["root.RZ"]
        self.assertTrue(r["auto_choice"]["in_band"])
        self.assertGreaterEqual(r["metrics"]["pct_sm1"], 20.0)
        self.assertLessEqual(r["metrics"]["pct_sm1"], 25.0)
        _, results = self.smooth("auto-bounds.amc", "--channels", "root.RZ", "--control-points",
                                 "auto", "--min-control-points", "30", "--max-control-points",
                                 "60", source=amc)
        self.assertTrue(30 <= int(results["root.RZ"]["control_points"]) <= 60)

    def test_auto_gcv_reports_m_and_its_gcv_score(self):
        amc, clip = self.rz()
        out, results = self.smooth("auto-gcv.amc", "--channels", "root.RZ", "--control-points",
                                   "auto", source=amc)
        r = results["root.RZ"]
        m = int(r["control_points"])
        y = clip.column("root.RZ")
        self.assertTrue(4 <= m <= len(y) // 2, m)  # Degree + 1 to the default bound, n / 2.
        spline, t = ref.lsq_spline(y, m, RATE)
        self.assertClose(ref.Amc(out, amc_paths()[1]).column("root.RZ"), spline(t), 1e-9, "m=%d" % m)
        self.assertEqual(r["auto_choice"]["criterion"], "gcv")
        score = ref.gcv(y, spline(t), m)  # n RSS / (n - m)^2 (smoothd.proto).
        self.assertAlmostEqual(r["auto_choice"]["score"], score, delta=1e-6 * score)

    def spiky(self):
        """A smooth channel with noise (sd 0.05) and 6 spikes of +-20: (clean, spiky, frames)."""
        rng = np.random.default_rng(5)
        t = np.arange(600) / RATE
        clean = 10 * np.sin(2 * np.pi * 0.5 * t) + 0.05 * rng.standard_normal(600)
        spikes = [50, 130, 210, 333, 420, 555]
        spiky = clean.copy()
        spiky[spikes] += [20, -20, 20, 20, -20, 20]
        return clean, spiky, spikes

    def test_robust_bspline_ignores_spikes_that_pull_the_plain_fit(self):
        clean, spiky, spikes = self.spiky()
        path = tmp("filters", "spiky.csv")
        spiky = ref.write_csv(path, ["marker"], spiky[:, None], rate=RATE)[:, 0]
        reference = ref.lsq_spline(clean, 40, RATE)[0](np.arange(600) / RATE)
        plain = ref.lsq_spline(spiky, 40, RATE)[0](np.arange(600) / RATE)
        plain_error = np.max(np.abs(plain - reference))
        self.assertGreater(plain_error, 1.0)  # Each spike pulls the plain fit ~1.5 off.
        for loss in ("huber", "tukey"):
            out, results = self.smooth("robust-%s.csv" % loss, "--control-points", "40",
                                       "--robust", loss, source=path)
            robust = ref.Csv(out).column("marker")
            report = results["marker"]["robust"]
            self.assertLess(np.max(np.abs(robust - reference)), 0.1 * plain_error, loss)
            self.assertGreaterEqual(int(report["outliers"]), len(spikes), loss)
            self.assertLessEqual(int(report["outliers"]), 3 * len(spikes), loss)
            self.assertTrue(report["converged"], loss)
            # 1.4826 MAD of the residuals: the noise's sd, 0.05, to the fit's own error.
            self.assertAlmostEqual(report["scale"], 0.05, delta=0.015, msg=loss)
        _, results = self.smooth("robust-1.csv", "--control-points", "40", "--robust", "huber",
                                 "--robust-iterations", "1", source=path)
        self.assertEqual(results["marker"]["robust"]["iterations"], 1)

    # -- Per channel, rotations, gaps ----------------------------------------------------------

    def test_per_channel_accepts_the_new_filters_and_their_keys(self):
        out, results = self.smooth_csv(
            "per-channel.csv", "--filter", "none",
            "--per-channel", "arm.rx=butterworth:cutoff=4,order=3",
            "--per-channel", "kind:position=savgol:window=7,polyorder=2",
            "--per-channel", "pressure=whittaker:lambda=30,penalty-order=2")
        self.assertEqual({n: r["filter"] for n, r in results.items()},
                         {"arm.rx": "butterworth", "hip.tx": "savitzky_golay",
                          "pressure": "whittaker"})
        self.assertClose(out[:, 0], ref.butterworth(self.values[:, 0], 4.0, RATE, 3), 1e-9, "arm.rx")
        self.assertClose(out[:, 1], ref.savitzky_golay(self.values[:, 1], 7, 2), 1e-9, "hip.tx")
        self.assertClose(out[:, 2], ref.whittaker(self.values[:, 2], 30.0)[0], 1e-9, "pressure")
        amc, _ = self.rz()
        _, results = self.smooth("per-channel-band.amc", "--filter", "none", "--per-channel",
                                 "root.RZ=bspline:control-points=auto:sm1,sm1-band=20,25",
                                 "--per-channel", "root.RX=cv:forward-only", source=amc)
        self.assertTrue(20 <= results["root.RZ"]["metrics"]["pct_sm1"] <= 25)
        self.assertEqual(results["root.RX"]["gap_fill"], "prediction")  # Forward only.

    def test_rotations_are_unwrapped_unless_raw_rotations(self):
        # A joint turning through 180 degrees: the file wraps it to [-180, 180).
        turn = np.linspace(150.0, 210.0, 240) + np.random.default_rng(3).normal(0, 0.3, 240)
        wrapped = np.mod(turn + 180.0, 360.0) - 180.0
        path = tmp("filters", "turn-in.csv")
        wrapped = ref.write_csv(path, ["neck.rz"], wrapped[:, None], rate=RATE)[:, 0]
        flags = ["--filter", "ma", "--window", "5"]
        out, results = self.smooth("turn.csv", *flags, source=path)
        smoothed = ref.Csv(out).column("neck.rz")
        expected = ref.centered_mean(np.unwrap(wrapped, period=360.0), 5)
        self.assertLess(np.max(np.abs(ref.wrap_difference(smoothed, expected))), 1e-9)
        r = results["neck.rz"]
        self.assertTrue(r["unwrapped"])
        # Metrics of the unwrapped signal: no 360-degree jump in SM1 (Eq. 9).
        self.assertAlmostEqual(r["metrics"]["sm1_before"], ref.sm1(np.unwrap(wrapped, period=360.0)),
                               delta=1e-9)
        out, results = self.smooth("turn-raw.csv", *flags, "--raw-rotations", source=path)
        self.assertClose(ref.Csv(out).column("neck.rz"), ref.centered_mean(wrapped, 5), 1e-12, "raw")
        self.assertFalse(results["neck.rz"]["unwrapped"])
        self.assertGreater(results["neck.rz"]["metrics"]["sm1_before"], 360.0)
        for raw in ([], ["--raw-rotations"]):
            streamed = smoothctl("stream", path, tmp("filters", "turn-stream.csv"), "--json", *raw)
            self.assertExit(streamed, 0)
            self.assertEqual(json.loads(streamed.stdout)["results"][0]["unwrapped"], not raw)
        table = smoothctl("smooth", path, tmp("filters", "turn-table.csv"), *flags)
        self.assertIn("Unwrapped before smoothing, wrapped back after", table.stdout)
        self.assertIn(": neck.rz.", table.stdout)

    def test_gaps_are_reported_with_how_each_filter_filled_them(self):
        data = self.values.copy()
        data[100:105, 0] = np.nan   # 5 frames: a window of 3 has none valid in the middle.
        data[400:402, 2] = np.nan   # 2 frames.
        path = tmp("filters", "gaps.csv")
        ref.write_csv(path, NAMES, data, rate=RATE)
        for flags, fill, filled in ((["--control-points", "60"], "spline", True),
                                    (["--filter", "whittaker", "--lambda", "10"], "penalty", True),
                                    (["--filter", "butterworth"], "interpolation", True),
                                    (["--filter", "ma", "--window", "3"], "window", False)):
            out, results = self.smooth("gaps-%s.csv" % fill, *flags, source=path)
            arm, pressure = results["arm.rx"], results["pressure"]
            what = " ".join(flags)
            self.assertEqual([(g["first_frame"], g["frame_count"]) for g in arm["gaps"]],
                             [("100", "5")], what)
            self.assertEqual([(g["first_frame"], g["frame_count"], g["filled"])
                              for g in pressure["gaps"]], [("400", "2", True)], what)
            self.assertEqual(arm["gaps"][0]["filled"], filled, what)
            self.assertEqual(arm["gap_fill"], fill, what)
            self.assertEqual(results["hip.tx"]["gaps"], [])
            written = ref.Csv(out).column("arm.rx")
            self.assertEqual(bool(np.all(np.isfinite(written[100:105]))), filled, what)
        table = smoothctl("smooth", path, tmp("filters", "gaps-table.csv"), "--filter", "ma",
                          "--window", "3")
        self.assertExit(table, 0)
        row = ref.table_rows(ref.parse_tables(table.stdout)[table.stdout.splitlines()[0]])
        self.assertEqual(row["arm.rx"]["gaps"], "1 (5 fr) window, 1 unfilled")
        self.assertEqual(row["pressure"]["gaps"], "1 (2 fr) window")
        self.assertEqual(row["hip.tx"]["gaps"], "-")

    # -- Errors and help -----------------------------------------------------------------------

    def test_a_flag_the_filter_does_not_read_is_a_usage_error(self):
        out = tmp("filters", "refused.csv")
        for flags, says in (
                (["--filter", "bspline", "--control-points", "10", "--cutoff", "6"],
                 "--cutoff: not a parameter of bspline (butterworth reads it)"),
                (["--filter", "pspline", "--process-noise", "1"],
                 "--process-noise: not a parameter of pspline (kalman and constant_velocity read it)"),
                (["--filter", "whittaker", "--order", "2"],
                 "--order: not a parameter of whittaker (butterworth reads it)"),
                (["--filter", "ma", "--polyorder", "2"],
                 "--polyorder: not a parameter of moving_average (savitzky_golay reads it)"),
                (["--control-points", "10", "--sm1-band", "10,15"],
                 "--sm1-band: only with control-points auto or auto:sm1"),
                (["--control-points", "auto", "--sm1-band", "10,15"],
                 "--sm1-band: only with control-points auto:sm1"),
                (["--control-points", "auto:sm1", "--sm1-band", "10"], "--sm1-band = \"10\""),
                (["--control-points", "10", "--robust-tuning", "2"],
                 "--robust-tuning: only with robust huber or tukey"),
                (["--control-points", "10", "--robust", "cauchy"], "--robust = \"cauchy\""),
                (["--filter", "whittaker", "--lambda", "3", "--criterion", "gcv"],
                 "--criterion: not read when lambda is given"),
                (["--filter", "pspline", "--control-points", "auto"], "a P-spline chooses lambda"),
                (["--filter", "whittaker", "--criterion", "aic"], "--criterion = \"aic\""),
                (["--filter", "butterworth", "--order", "3000000000"], "out of range"),
                (["--filter", "none", "--per-channel", "arm.rx=bspline:control-points=9,cutoff=6"],
                 "cutoff: not a parameter of bspline")):
            result = smoothctl("smooth", self.csv, out, *flags)
            self.assertExit(result, 2)
            self.assertIn(says, result.stderr)
        result = smoothctl("stream", self.csv, out, "--cutoff", "6")  # The default: kalman.
        self.assertExit(result, 2)
        self.assertIn("--cutoff: not a parameter of kalman", result.stderr)
        result = smoothctl("stream", self.csv, out, "--filter", "butterworth")
        self.assertExit(result, 3)  # An offline filter: the server's refusal.
        self.assertIn("butterworth", result.stderr)

    def test_out_of_range_values_get_the_servers_error_naming_the_field(self):
        out = tmp("filters", "server-refused.csv")
        for flags, field in ((["--filter", "whittaker", "--lambda", "-1"], "whittaker.lambda"),
                             (["--filter", "pspline", "--lambda", "-1"], "pspline.lambda"),
                             (["--filter", "butterworth", "--cutoff", "70"], "butterworth.cutoff_hz"),
                             (["--filter", "savgol", "--window", "4"], "savitzky_golay.window"),
                             (["--filter", "1euro", "--min-cutoff", "0"], "one_euro.min_cutoff")):
            result = smoothctl("smooth", self.csv, out, *flags)
            self.assertExit(result, 3)  # The server refused it: INVALID_ARGUMENT.
            self.assertIn(field, result.stderr, " ".join(flags))
            self.assertIn("header.filter", result.stderr)

    def test_constant_velocity_errors_name_its_proto_field(self):
        # FilterSpec.constant_velocity: the field a client sets, in SmoothClip and StreamFilter.
        out = tmp("filters", "server-refused-cv.csv")
        for command, flags, field in (
                ("smooth", ["--measurement-noise", "-2"], "header.filter.constant_velocity."
                                                          "measurement_noise"),
                ("stream", ["--process-noise", "-1"], "config.filter.constant_velocity."
                                                      "process_noise")):
            result = smoothctl(command, self.csv, out, "--filter", "cv", *flags)
            self.assertExit(result, 3)
            self.assertIn(field, result.stderr)

    def test_help_lists_every_flag_with_the_servers_default(self):
        # smoothctl's filter flags and their help come from the server's own parameter tables
        # (its build's GetCapabilities, client/filter_catalog.h): each single-filter flag's
        # default is the one the server reports, read here from `capabilities --json`.
        smooth = harness.run([ctx.ARGS.smoothctl, "smooth", "--help"]).stdout
        lines = {l.split()[0]: l for l in smooth.splitlines() if l.startswith("  --")}
        caps = json.loads(smoothctl("capabilities", "--json").stdout)
        default = {(f["name"], p["name"]): p.get("default_value", "")
                   for f in caps["filters"] for p in f.get("parameters", [])}
        for flag, filter_, param in (
                ("--min-control-points", "bspline", "auto_control_points.min_control_points"),
                ("--max-control-points", "bspline", "auto_control_points.max_control_points"),
                ("--robust-tuning", "bspline", "robust.tuning"),
                ("--robust-iterations", "bspline", "robust.max_iterations"),
                ("--order", "butterworth", "order"), ("--cutoff", "butterworth", "cutoff_hz"),
                ("--polyorder", "savitzky_golay", "polyorder"),
                ("--min-cutoff", "one_euro", "min_cutoff"), ("--beta", "one_euro", "beta"),
                ("--d-cutoff", "one_euro", "d_cutoff"),
                ("--measurement-noise", "constant_velocity", "measurement_noise"),
                ("--gap-penalty", "bspline", "gap_penalty"),
                ("--initial-estimate", "kalman", "initial_estimate")):
            self.assertTrue(default[(filter_, param)], (filter_, param))
            self.assertIn("(default: server default: %s)" % default[(filter_, param)],
                          lines[flag], flag)
        # A flag two filters read states both filters' defaults, or one when they agree.
        self.assertIn("(default: server default: kalman 0.0001, constant_velocity 500000)",
                      lines["--process-noise"])
        self.assertIn("(default: server default: 2)", lines["--penalty-order"])
        self.assertIn("(default: server default: 10,15)", lines["--sm1-band"])
        self.assertIn("--control-points N|auto|auto:sm1", smooth)
        self.assertIn("(default: off)", lines["--robust"])
        self.assertIn("chosen by criterion", lines["--lambda"])
        self.assertIn("(default: bspline)", lines["--filter"])
        for flag in ("--forward-only", "--raw-rotations"):
            self.assertIn(flag, lines)
        # --process-noise says which filter reads it as what: the server's own docs.
        self.assertIn("kalman: q added to Eest every frame", lines["--process-noise"])
        self.assertIn("constant_velocity: The acceleration's spectral density",
                      lines["--process-noise"])
        self.assertIn("  butterworth        --order --cutoff", smooth)
        stream = harness.run([ctx.ARGS.smoothctl, "stream", "--help"]).stdout
        stream_flags = {l.split()[0] for l in stream.splitlines() if l.startswith("  --")}
        self.assertTrue({"--min-cutoff", "--beta", "--d-cutoff", "--measurement-noise",
                         "--raw-rotations", "--process-noise"} <= stream_flags)
        self.assertIn("(default: kalman)", stream)
        # Offline filters are marked: the server, not the client, refuses them in a stream.
        self.assertIn("  butterworth*       --order --cutoff", stream)
        self.assertIn("  one_euro           --min-cutoff --beta --d-cutoff", stream)
        # -h is --help; every subcommand has both.
        for command in ("smooth", "stream", "study", "batch", "demo", "health", "capabilities"):
            short = harness.run([ctx.ARGS.smoothctl, command, "-h"])
            self.assertExit(short, 0)
            self.assertTrue(short.stdout.startswith("Usage: smoothctl %s" % command), command)
        # One version, CMake's project(VERSION): both binaries and GetCapabilities say it.
        for binary, name in ((ctx.ARGS.smoothctl, "smoothctl"), (ctx.ARGS.smoothd, "smoothd")):
            version = harness.run([binary, "--version"])
            self.assertExit(version, 0)
            self.assertEqual(version.stdout, "%s %s\n" % (name, caps["version"]))
        help_ = harness.run([ctx.ARGS.smoothd, "--help"])
        self.assertExit(help_, 0)
        self.assertTrue(help_.stdout.startswith("smoothd: smooths motion-capture signals"),
                        help_.stdout[:80])
