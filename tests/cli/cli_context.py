"""What the smoothctl end-to-end tests share: the binaries, the server most tests talk to, a
temporary directory, the shared data, and assertions on smoothctl's runs and tables.

Set by run_cli_tests.py before any test runs.
"""

import os
import unittest

import harness
import references as ref

ARGS = None  # --smoothd, --smoothctl, --source-dir.
SERVER = None  # The smoothd most tests talk to (harness.Smoothd).
TMP = None  # A temporary directory for every file the tests write.

CHROMIUM = "/usr/bin/chromium"
RATE = 120.0  # CMU's capture rate; AMC files do not say it (client/formats/amc_format.h).
# The paper's Section 3.2 clip, CMU 11_01, channel root.RZ: its SM10 and SM20 (Tables 4, 5).
PAPER_SM10, PAPER_SM20 = "216.45", "258.55"


def under_ci():
    return os.environ.get("CI") == "true"


def shared(relative):
    """A shared data file, read in place; SkipTest when missing (a failure under CI)."""
    root = os.environ.get("SMOOTHD_SHARED") or os.path.join(ARGS.source_dir, "..", "shared")
    path = os.path.join(root, relative)
    if not os.path.exists(path):
        if under_ci():
            raise AssertionError("missing shared data under CI: %s" % path)
        raise unittest.SkipTest("shared data not found: %s (set SMOOTHD_SHARED)" % path)
    return path


def tmp(*parts):
    path = os.path.join(TMP, *parts)
    os.makedirs(os.path.dirname(path), exist_ok=True)
    return path


def tmpdir(*parts):
    path = os.path.join(TMP, *parts)
    os.makedirs(path, exist_ok=True)
    return path


def smoothctl(*args, server=None, timeout_s=harness.RUN_TIMEOUT_S):
    """Runs smoothctl ARGS --server SERVER (the main server unless given; None-able)."""
    command = [ARGS.smoothctl, *args]
    if server is not False:
        command += ["--server", server or SERVER.address]
    return harness.run(command, timeout_s)


def amc_paths():
    return shared("data/cmu/11_01.amc"), shared("data/cmu/11.asf")


class CliTestCase(unittest.TestCase):

    def assertExit(self, result, code):
        self.assertEqual(result.returncode, code,
                         "exit %d, expected %d\nstdout:\n%s\nstderr:\n%s"
                         % (result.returncode, code, result.stdout[-3000:], result.stderr[-3000:]))

    def assertClose(self, actual, reference, rel, what=""):
        err = ref.rel_err(actual, reference)
        self.assertLessEqual(err, rel, "%s: relative error %.3g above %.3g" % (what, err, rel))

    def assertPrinted(self, cell, value, what=""):
        """A table cell printed with %.2f equals value (a reference) to its rounding."""
        self.assertLessEqual(abs(float(cell.rstrip("*")) - value), 0.005 + 1e-9,
                             "%s: printed %s, reference %.6f" % (what, cell, value))
