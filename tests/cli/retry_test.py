"""smoothctl smooth and batch against a busy smoothd: a call refused RESOURCE_EXHAUSTED with a
retry hint (google.rpc.RetryInfo) is sent again after the hinted delay times 1 to 1.5, one line
on stderr a retry, --retries at most; one refused without a hint (it will never fit) is not.

The server is made busy by --max_concurrent_streams=1 and a realtime `smoothctl stream` holding
that one slot (HOLD_FRAMES at RATE: a known time). Its refusal, from server/service.cc: the
message below and a RetryInfo of 0.5 s (kBusyRetryDelay); printed with one decimal, 0.5 s x
[1, 1.5] (client/retry.h's kMinJitter, kMaxJitter) is one of WAITS.
"""

import json
import os
import re
import subprocess
import time

import numpy as np

import cli_context as ctx
import harness
import references as ref
from cli_context import RATE, CliTestCase, smoothctl, tmp, tmpdir

BUSY = "server busy: max_concurrent_streams = 1 calls are under way; retry later"
WAITS = (0.5, 0.6, 0.7, 0.8)
HOLD_FRAMES = 480  # 4 s of realtime stream at 120 Hz.
RETRY_LINE = re.compile(
    r"^smoothctl (smooth|batch): (\S+): server busy \(RESOURCE_EXHAUSTED: (.*)\); "
    r"retrying in (\d+\.\d) s \(attempt (\d+) of (\d+)\)$")


def retry_lines(stderr):
    """(command, file, message, wait, attempt, attempts) of every retry line, in order."""
    out = []
    for line in stderr.splitlines():
        match = RETRY_LINE.match(line)
        if match:
            command, path, message, wait, attempt, attempts = match.groups()
            out.append((command, path, message, float(wait), int(attempt), int(attempts)))
    return out


def write_clip(path, frames, channels, seed):
    rng = np.random.default_rng(seed)
    names = ["m%02d.tx" % k for k in range(channels)]
    return ref.write_csv(path, names, rng.standard_normal((frames, channels)), rate=RATE,
                         decimals=6)


class RetryTest(CliTestCase):

    def setUp(self):
        self.server = harness.Smoothd(ctx.ARGS.smoothd, "--max_concurrent_streams=1")
        self.holder = None

    def tearDown(self):
        if self.holder is not None and self.holder.poll() is None:
            self.holder.kill()
            self.holder.wait()
        self.server.stop()

    def hold_the_only_slot(self):
        """Starts the realtime stream and returns once a probe (smooth, --retries 0) is refused
        BUSY; a probe that got in first may have made the stream refused itself: then again."""
        hold = tmp("retry", "hold.csv")
        write_clip(hold, HOLD_FRAMES, 4, seed=1)
        probe = tmp("retry", "probe.csv")
        write_clip(probe, 4, 1, seed=2)
        for _ in range(3):
            self.holder = harness.start(
                [ctx.ARGS.smoothctl, "stream", hold, tmp("retry", "hold-out.csv"), "--realtime",
                 "--filter", "kalman", "--server", self.server.address],
                stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
            deadline = time.monotonic() + 5
            while time.monotonic() < deadline and self.holder.poll() is None:
                result = smoothctl("smooth", probe, tmp("retry", "probe-out.csv"), "--filter",
                                   "none", "--retries", "0", server=self.server.address)
                if result.returncode == 3 and BUSY in result.stderr:
                    return
                time.sleep(0.02)
            self.holder.kill()
            self.holder.wait()
        self.fail("no stream held the server's one slot")

    def assertHolderFinished(self):
        _, stderr = self.holder.communicate(timeout=harness.RUN_TIMEOUT_S)
        self.assertEqual(self.holder.returncode, 0, stderr)

    def test_smooth_retries_a_busy_server_after_the_hint_then_succeeds(self):
        clip = tmp("retry", "clip.csv")
        values = write_clip(clip, 200, 3, seed=3)
        self.hold_the_only_slot()
        # --retries 1: one retry, then the usual error and exit code 3.
        out1 = tmp("retry", "out1.csv")
        result = smoothctl("smooth", clip, out1, "--filter", "none", "--retries", "1",
                           server=self.server.address)
        self.assertExit(result, 3)
        lines = retry_lines(result.stderr)
        self.assertEqual([(l[0], l[1], l[2], l[4], l[5]) for l in lines],
                         [("smooth", clip, BUSY, 2, 2)], result.stderr)
        self.assertIn("smoothctl smooth: SmoothClip: %s (server %s)" % (BUSY, self.server.address),
                      result.stderr)
        self.assertFalse(os.path.exists(out1))
        # Enough retries to outlast the stream: refused while it holds the slot, then served.
        out = tmp("retry", "out.csv")
        started = time.monotonic()
        result = smoothctl("smooth", clip, out, "--filter", "none", "--retries", "20",
                           server=self.server.address)
        elapsed = time.monotonic() - started
        self.assertExit(result, 0)
        lines = retry_lines(result.stderr)
        self.assertGreaterEqual(len(lines), 1, result.stderr)
        self.assertEqual([l[4] for l in lines], list(range(2, len(lines) + 2)))
        for command, path, message, wait, _, attempts in lines:
            self.assertEqual((command, path, message, attempts), ("smooth", clip, BUSY, 21))
            self.assertIn(wait, WAITS)
        # It slept what it printed (to the printed 0.05 s) before each retry.
        self.assertGreaterEqual(elapsed, sum(l[3] for l in lines) - 0.05 * len(lines))
        # Filter none: the clip as read, written back.
        self.assertClose(ref.Csv(out).values, values, 1e-15, "filter none after retries")
        self.assertHolderFinished()

    def test_batch_retries_every_refused_clip_and_writes_them_all(self):
        in_dir, out_dir = tmpdir("retry_batch", "in"), tmpdir("retry_batch", "out")
        clips = {}
        for k in range(6):
            name = "c%d.csv" % k
            clips[name] = write_clip(os.path.join(in_dir, name), 300, 4, seed=10 + k)
        self.hold_the_only_slot()
        result = smoothctl("batch", in_dir, out_dir, "--filter", "none", "--concurrency", "3",
                           "--retries", "50", "--json", server=self.server.address)
        self.assertExit(result, 0)
        files = {e["file"]: e for e in json.loads(result.stdout)["files"]}
        self.assertEqual(sorted(files), sorted(clips))
        lines = retry_lines(result.stderr)
        for name, values in clips.items():
            entry = files[name]
            self.assertEqual(entry["status"], "ok", entry)
            self.assertClose(ref.Csv(os.path.join(out_dir, name)).values, values, 1e-15, name)
            # The summary's attempts: the clip's retry lines and the one that succeeded.
            mine = [l for l in lines if l[1] == name]
            self.assertEqual(entry["attempts"], len(mine) + 1, entry)
            self.assertEqual([l[4] for l in mine], list(range(2, len(mine) + 2)))
        # The three workers took c0, c1, c2 first (in order), while the stream held the slot:
        # each was refused at least once. The others may have come after the stream ended.
        for name in ("c0.csv", "c1.csv", "c2.csv"):
            self.assertGreaterEqual(files[name]["attempts"], 2, result.stderr)
        for command, _, message, wait, _, attempts in lines:
            self.assertEqual((command, message, attempts), ("batch", BUSY, 51))
            self.assertIn(wait, WAITS)
        self.assertHolderFinished()

    def test_a_refusal_without_a_retry_hint_is_not_retried(self):
        # Over --max_clip_samples the clip will never fit: RESOURCE_EXHAUSTED, no RetryInfo.
        server = harness.Smoothd(ctx.ARGS.smoothd, "--max_clip_samples=100")
        try:
            clip = tmp("retry", "large.csv")
            write_clip(clip, 60, 2, seed=4)  # 120 samples.
            result = smoothctl("smooth", clip, tmp("retry", "large-out.csv"), "--filter", "none",
                               server=server.address)
            self.assertExit(result, 3)
            # The server's message for a clip over the limit; nothing else is printed.
            self.assertEqual(result.stderr,
                             "smoothctl smooth: SmoothClip: header.frame_count = 60: 60 frames x 2 "
                             "channels exceed the server's limit of 100 samples a clip (server "
                             "%s)\n" % server.address)
            def smooth_clip(e):
                return e.get("event") == "rpc" and e.get("method") == "SmoothClip"
            self.assertIsNotNone(server.wait_for(smooth_clip, harness.START_TIMEOUT_S))
            calls = [e for e in server.events() if smooth_clip(e)]
            self.assertEqual([e.get("status") for e in calls], ["RESOURCE_EXHAUSTED"])
        finally:
            server.stop()
