"""What an operator sees of smoothd (issue 15): the Prometheus metrics scraped over HTTP and parsed
with prometheus_client's own parser, the memory budget as flags set it and as capabilities reports
it, and the JSON log (a level on every line, the request id, gRPC's own lines). The expected
numbers come from the server's RPC log (an independent record of the same calls), from
/proc/PID/status, and from the flags given."""

import json
import re
import urllib.request

import grpc
import numpy as np
from prometheus_client.parser import text_string_to_metric_families

import cli_context as ctx
import harness
import references as ref
from cli_context import CliTestCase, smoothctl, tmp

MIB = 1 << 20
LEVELS = {"debug", "info", "warning", "error"}
HEX32 = re.compile(r"^[0-9a-f]{32}$")


def scrape(port):
    """GET /metrics: (content type, {(name, frozenset(labels)): value})."""
    with urllib.request.urlopen("http://127.0.0.1:%d/metrics" % port, timeout=10) as response:
        self_type = response.headers.get("Content-Type")
        text = response.read().decode("utf-8")
    samples = {}
    for family in text_string_to_metric_families(text):
        for sample in family.samples:
            samples[(sample.name, frozenset(sample.labels.items()))] = sample.value
    return self_type, samples


def value(samples, name, **labels):
    return samples.get((name, frozenset(labels.items())))


def capabilities_call(address, request_id=None):
    """GetCapabilities through grpcio's generic call: (the response's initial metadata, code)."""
    with grpc.insecure_channel(address) as channel:
        call = channel.unary_unary("/smoothd.v1.Smoothd/GetCapabilities",
                                   request_serializer=lambda _: b"",
                                   response_deserializer=lambda b: b)
        metadata = [("x-request-id", request_id)] if request_id else None
        _, rpc = call.with_call(None, metadata=metadata, timeout=10)
        return dict(rpc.initial_metadata()), rpc.code()


class MetricsTest(CliTestCase):

    def test_scraped_metrics_parse_and_count_what_the_log_records(self):
        server = harness.Smoothd(ctx.ARGS.smoothd, "--metrics_listen=127.0.0.1:0",
                                 "--memory_budget=512Mi")
        try:
            self.assertGreater(server.metrics_port, 0)
            # Three clips, each of one filter: 600 frames x 3 channels (a sine and noise).
            t = np.arange(600) / 120.0
            values = np.column_stack([np.sin(2 * np.pi * (k + 1) * t) for k in range(3)])
            clip = tmp("metrics", "clip.csv")
            ref.write_csv(clip, ["a", "b", "c"], values, rate=120.0)
            for flags in (("--control-points", "40"), ("--filter", "kalman"),
                          ("--filter", "moving_average", "--window", "5")):
                result = smoothctl("smooth", clip, tmp("metrics", "out.csv"), *flags,
                                   server=server.address)
                self.assertExit(result, 0)
            content_type, samples = scrape(server.metrics_port)
            # The Prometheus text format (prometheus-cpp 1.0.1 names no version; Prometheus reads
            # any text/plain as version 0.0.4).
            self.assertEqual(content_type, "text/plain; charset=utf-8")
            rpcs = [e for e in server.events() if e.get("event") == "rpc"]
            clips = [e for e in rpcs if e["method"] == "SmoothClip"]
            self.assertEqual(len(clips), 3)
            self.assertEqual(value(samples, "smoothd_calls_total", method="SmoothClip", code="OK"),
                             sum(1 for e in clips if e["status"] == "OK"))
            self.assertEqual(
                value(samples, "smoothd_call_duration_seconds_count", method="SmoothClip"),
                len(clips))
            # The histogram's sum is the calls' durations (the log's are rounded to 1 us).
            self.assertAlmostEqual(
                value(samples, "smoothd_call_duration_seconds_sum", method="SmoothClip"),
                sum(e["duration_ms"] for e in clips) / 1000.0, delta=1e-3 * len(clips))
            by_filter = {}
            for e in clips:
                by_filter.setdefault(e["filter"], [0, 0])
                by_filter[e["filter"]][0] += e["frames"]
                by_filter[e["filter"]][1] += e["frames"] * e["channels"]
            self.assertEqual(sorted(by_filter), ["bspline", "kalman", "moving_average"])
            for name, (frames, samples_smoothed) in by_filter.items():
                self.assertEqual(value(samples, "smoothd_frames_total", filter=name), frames)
                self.assertEqual(value(samples, "smoothd_samples_total", filter=name),
                                 samples_smoothed)
            self.assertEqual(value(samples, "smoothd_calls_in_flight", method="SmoothClip"), 0)
            self.assertEqual(value(samples, "smoothd_memory_budget_bytes"), 512 * MIB)
            self.assertEqual(value(samples, "smoothd_memory_reserved_bytes"), 0)
            for reason in ("memory", "concurrency", "draining", "unauthenticated"):
                self.assertEqual(value(samples, "smoothd_refusals_total", reason=reason), 0)
            version = smoothctl("--version", server=False).stdout.split()[-1]
            self.assertEqual(value(samples, "smoothd_build_info", version=version), 1)
            with open("/proc/%d/status" % server.proc.pid) as f:
                rss = next(int(l.split()[1]) * 1024 for l in f if l.startswith("VmRSS:"))
            self.assertAlmostEqual(value(samples, "process_resident_memory_bytes") / rss, 1.0,
                                   delta=0.2)
        finally:
            self.assertEqual(server.stop(), 0)

    def test_a_metrics_port_in_use_stops_the_server_with_a_clear_error(self):
        server = harness.Smoothd(ctx.ARGS.smoothd, "--metrics_listen=127.0.0.1:0")
        try:
            taken = "127.0.0.1:%d" % server.metrics_port
            result = harness.run([ctx.ARGS.smoothd, "--listen=127.0.0.1:0",
                                  "--metrics_listen=" + taken], harness.RUN_TIMEOUT_S)
            self.assertEqual(result.returncode, 1, result.stderr)
            self.assertIn("--metrics_listen = \"%s\"" % taken, result.stderr)
            result = harness.run([ctx.ARGS.smoothd, "--listen=127.0.0.1:0",
                                  "--metrics_listen=nonsense"], harness.RUN_TIMEOUT_S)
            self.assertEqual(result.returncode, 1, result.stderr)
            self.assertIn("smoothd: --metrics_listen = \"nonsense\": expected host:port",
                          result.stderr)
        finally:
            self.assertEqual(server.stop(), 0)


class MemoryBudgetFlagTest(CliTestCase):

    def test_capabilities_report_the_budget_given(self):
        server = harness.Smoothd(ctx.ARGS.smoothd, "--memory_budget=300Mi", "--memory_wait=750ms")
        try:
            result = smoothctl("capabilities", server=server.address)
            self.assertExit(result, 0)
            self.assertIn("memory: budget 300.0 MiB (--memory_budget), 0.0 MiB reserved by the "
                          "calls in flight, a call waits up to 0.75 s for room", result.stdout)
            caps = json.loads(smoothctl("capabilities", "--json", server=server.address).stdout)
            self.assertEqual(int(caps["limits"]["memory_budget_bytes"]), 300 * MIB)
            self.assertEqual(caps["limits"]["memory_budget_source"], "--memory_budget")
            self.assertEqual(float(caps["limits"]["memory_wait_seconds"]), 0.75)
        finally:
            self.assertEqual(server.stop(), 0)

    def test_the_default_is_70_percent_of_the_memory_the_process_may_use(self):
        # server/memory_budget.h: the cgroup's limit when there is one, else physical memory.
        with open("/proc/meminfo") as f:
            physical = next(int(l.split()[1]) * 1024 for l in f if l.startswith("MemTotal:"))
        for flag, share in ((), 0.7), (("--memory_budget=25%",), 0.25):
            server = harness.Smoothd(ctx.ARGS.smoothd, *flag)
            try:
                listening = server.wait_for(lambda e: e.get("event") == "listening", 1)
                source = listening["memory_budget_source"]
                m = re.fullmatch(r"(\d+(?:\.\d+)?)% of (the cgroup limit|physical memory) (\d+)",
                                 source)
                self.assertIsNotNone(m, source)
                self.assertEqual(float(m.group(1)), share * 100)
                available = int(m.group(3))
                if m.group(2) == "physical memory":
                    # sysconf's pages x page size is MemTotal, to the page.
                    self.assertAlmostEqual(available / physical, 1.0, delta=0.01)
                self.assertEqual(listening["memory_budget"], int(share * available))
            finally:
                self.assertEqual(server.stop(), 0)

    def test_bad_values_are_refused_by_name(self):
        for flag, message in (
                ("--memory_budget=lots", "smoothd: --memory_budget = \"lots\": "),
                ("--memory_budget=150%", "smoothd: --memory_budget = \"150%\": a share must be "
                                         "above 0% and at most 100%"),
                ("--memory_wait=-1s", "--memory_wait and --max_connection_age_grace must be >= 0"),
                ("--max_connection_age=0s", "--max_connection_age > 0")):
            result = harness.run([ctx.ARGS.smoothd, "--listen=127.0.0.1:0", flag],
                                 harness.RUN_TIMEOUT_S)
            self.assertEqual(result.returncode, 2, flag + "\n" + result.stderr)
            self.assertIn(message, result.stderr)


class LogTest(CliTestCase):

    def test_every_line_has_a_level_and_every_call_a_request_id(self):
        server = harness.Smoothd(ctx.ARGS.smoothd)
        try:
            metadata, code = capabilities_call(server.address, "pipeline-7/clip-42")
            self.assertEqual(code, grpc.StatusCode.OK)
            self.assertEqual(metadata.get("x-request-id"), "pipeline-7/clip-42")
            metadata, _ = capabilities_call(server.address)
            generated = metadata.get("x-request-id", "")
            self.assertRegex(generated, HEX32)
            logged = server.wait_for(lambda e: e.get("request_id") == generated, 10)
            self.assertIsNotNone(logged)
            self.assertEqual(logged["level"], "info")
            self.assertEqual(logged["method"], "GetCapabilities")
            self.assertIsNotNone(
                server.wait_for(lambda e: e.get("request_id") == "pipeline-7/clip-42", 10))
        finally:
            self.assertEqual(server.stop(), 0)
        for line in server.lines:
            event = json.loads(line)  # Every line is JSON.
            self.assertIn(event["level"], LEVELS, line)

    def test_grpc_own_log_lines_join_the_json_stream(self):
        # GRPC_TRACE=api with GRPC_VERBOSITY=debug makes gRPC log every API call (gpr_log).
        server = harness.Smoothd(ctx.ARGS.smoothd, env={"GRPC_VERBOSITY": "debug",
                                                        "GRPC_TRACE": "api"})
        try:
            self.assertExit(smoothctl("health", server=server.address), 0)
        finally:
            self.assertEqual(server.stop(), 0)
        grpc_lines = [e for e in map(json.loads, server.lines) if e.get("event") == "grpc"]
        self.assertGreater(len(grpc_lines), 0)
        for e in grpc_lines:
            self.assertIn(e["level"], LEVELS)
            self.assertTrue(e["message"])
            self.assertTrue(e["file"].endswith((".cc", ".h", ".c")), e)
            self.assertGreater(e["line"], 0)
