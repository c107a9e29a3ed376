"""Processes for the smoothctl end-to-end tests: real smoothd servers on free loopback ports and
smoothctl runs, every wait bounded and every child killed at the end.

smoothd is started on 127.0.0.1:0 and its port read from its JSON "listening" stderr line (as
tests/e2e/smoothd_process.h does). Each child gets PR_SET_PDEATHSIG = SIGKILL, so it dies with
the test even when ctest kills the test at its TIMEOUT.
"""

import ctypes
import json
import os
import signal
import socket
import subprocess
import threading
import time

# Bounds on waits, far above what a healthy run takes: they only keep a broken binary from
# hanging the suite.
START_TIMEOUT_S = 10.0
RUN_TIMEOUT_S = 60.0
EXIT_TIMEOUT_S = 10.0

_PR_SET_PDEATHSIG = 1
_libc = ctypes.CDLL("libc.so.6", use_errno=True)


def _die_with_parent():
    _libc.prctl(_PR_SET_PDEATHSIG, signal.SIGKILL)


class Smoothd:
    """One smoothd child process; its stderr (the JSON event log) read by a thread."""

    def __init__(self, binary, *flags, env=None):
        """env: variables added to the server's environment."""
        self.lines = []
        self._changed = threading.Condition()
        self._eof = False
        self.proc = subprocess.Popen(
            [binary, "--listen=127.0.0.1:0", "--drain_timeout=5s", *flags],
            stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
            text=True, preexec_fn=_die_with_parent,
            env=None if env is None else {**os.environ, **env})
        self._reader = threading.Thread(target=self._read, daemon=True)
        self._reader.start()
        listening = self.wait_for(lambda e: e.get("event") == "listening", START_TIMEOUT_S)
        if listening is None:
            self.kill()
            raise RuntimeError("smoothd logged no 'listening' line within %g s; stderr:\n%s"
                               % (START_TIMEOUT_S, "\n".join(self.lines)))
        self.port = int(listening["port"])
        self.metrics_port = int(listening.get("metrics_port", 0))
        self.address = "127.0.0.1:%d" % self.port

    def _read(self):
        for line in self.proc.stderr:
            with self._changed:
                self.lines.append(line.rstrip("\n"))
                self._changed.notify_all()
        with self._changed:
            self._eof = True
            self._changed.notify_all()

    def events(self):
        """The log lines that are JSON objects, parsed."""
        with self._changed:
            lines = list(self.lines)
        out = []
        for line in lines:
            try:
                event = json.loads(line)
            except ValueError:
                continue
            if isinstance(event, dict):
                out.append(event)
        return out

    def ok_calls(self, method="SmoothClip"):
        return sum(1 for e in self.events()
                   if e.get("event") == "rpc" and e.get("method") == method
                   and e.get("status") == "OK")

    def cpu_ticks(self):
        """User + system CPU time so far, in clock ticks (/proc/PID/stat fields 14 and 15)."""
        try:
            with open("/proc/%d/stat" % self.proc.pid) as f:
                fields = f.read().rsplit(")", 1)[1].split()
        except OSError:
            return 0
        return int(fields[11]) + int(fields[12])

    def wait_for(self, match, timeout_s):
        """The first logged event for which match(event) holds, or None after timeout_s."""
        deadline = time.monotonic() + timeout_s
        while True:
            for event in self.events():
                if match(event):
                    return event
            with self._changed:
                left = deadline - time.monotonic()
                if self._eof or left <= 0:
                    return None
                self._changed.wait(min(left, 0.05))

    def kill(self):
        """SIGKILL (a replica dying), and reaped."""
        if self.proc.poll() is None:
            self.proc.kill()
        self.proc.wait(EXIT_TIMEOUT_S)
        self._reader.join(EXIT_TIMEOUT_S)

    def stop(self):
        """SIGTERM (graceful drain), SIGKILL if it has not exited in time; the exit code."""
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGTERM)
            try:
                self.proc.wait(EXIT_TIMEOUT_S)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()
        self._reader.join(EXIT_TIMEOUT_S)
        return self.proc.returncode


def run(command, timeout_s=RUN_TIMEOUT_S, env=None):
    """Runs a command to completion (killed at the timeout); CompletedProcess with text output."""
    return subprocess.run(command, stdin=subprocess.DEVNULL, capture_output=True, text=True,
                          timeout=timeout_s, env=env, preexec_fn=_die_with_parent)


def start(command, **kwargs):
    """A background child (a batch to interrupt, a browser); the caller ends it."""
    return subprocess.Popen(command, stdin=subprocess.DEVNULL, preexec_fn=_die_with_parent,
                            **kwargs)


def closed_port():
    """A loopback port nothing listens on (bound, then released)."""
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]
