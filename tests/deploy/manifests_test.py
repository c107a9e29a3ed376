#!/usr/bin/python3
"""The deployment files agree with each other and with the server (issue 15, item 7).

    /usr/bin/python3 tests/deploy/manifests_test.py [-v]

Reads docker/compose.yaml and docker/k8s/*.yaml with PyYAML (Debian's python3-yaml) and pins
what must stay consistent when one of them is edited:
- the image tag is the project's version (CMakeLists.txt project(VERSION)), never latest,
  in deployment.yaml, kustomization.yaml and compose.yaml;
- the metrics port of --metrics_listen is the container port named "metrics", the
  prometheus.io/port annotation, the Service's metrics port and the ServiceMonitor's;
- a memory limit is set (and, in Kubernetes, requested whole), and no --memory_budget asks for
  more than it (unset: 70% of the cgroup limit, which is that limit);
- --max_connection_age is set and finite, and its grace given;
- termination outlasts the drain: terminationGracePeriodSeconds > preStop + --drain_timeout;
- the probes, the Service and --listen name the one gRPC port; kustomization.yaml lists every
  manifest but the ServiceMonitor, and the HPA targets the Deployment.
Without PyYAML it exits 77 (ctest's SKIP_RETURN_CODE), except under CI=true, where it fails.
"""

import os
import re
import sys
import unittest

try:
    import yaml
except ImportError:  # Reported in main(): a skip locally, a failure under CI.
    yaml = None

REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
K8S = os.path.join(REPO, "docker", "k8s")
COMPOSE = os.path.join(REPO, "docker", "compose.yaml")
SKIP = 77

# --memory_budget's units (server/memory_budget.h, ParseByteSize): SI powers of 1000, IEC of
# 1024, a trailing B optional.
BYTE_UNITS = {"": 1, "k": 10**3, "K": 10**3, "M": 10**6, "G": 10**9, "T": 10**12,
              "Ki": 2**10, "Mi": 2**20, "Gi": 2**30, "Ti": 2**40}
# Kubernetes quantities (k8s.io/apimachinery resource.Quantity), the suffixes memory uses.
K8S_UNITS = {"": 1, "k": 10**3, "M": 10**6, "G": 10**9, "T": 10**12,
             "Ki": 2**10, "Mi": 2**20, "Gi": 2**30, "Ti": 2**40}
# Docker's memory units (compose deploy.resources.limits.memory): b, k, m, g are powers of 1024.
DOCKER_UNITS = {"": 1, "b": 1, "k": 2**10, "m": 2**20, "g": 2**30}


def load(path):
    with open(path) as f:
        return yaml.safe_load(f)


def project_version():
    with open(os.path.join(REPO, "CMakeLists.txt")) as f:
        match = re.search(r"project\(\s*smoothd\s+VERSION\s+([0-9][0-9.]*)", f.read())
    assert match, "no project(smoothd VERSION ...) in CMakeLists.txt"
    return match.group(1)


def quantity(text, units):
    match = re.fullmatch(r"([0-9]+(?:\.[0-9]+)?)\s*([A-Za-z]*)", str(text).strip())
    assert match and match.group(2) in units, "not a memory size: %r" % text
    return float(match.group(1)) * units[match.group(2)]


def byte_size(text):
    """--memory_budget's value as bytes, or as a share ("70%") returned as (share, None)."""
    text = text.strip()
    if text.endswith("%"):
        return float(text[:-1]) / 100, None
    if text.endswith("B"):
        text = text[:-1]
    return None, quantity(text, BYTE_UNITS)


def seconds(text):
    """An absl duration ("25s", "5m", "1h30m", "inf") in seconds."""
    if text in ("inf", "+inf"):
        return float("inf")
    parts = re.findall(r"([0-9]+(?:\.[0-9]+)?)(h|ms|m|s)", text)
    assert parts and "".join(a + b for a, b in parts) == text, "not a duration: %r" % text
    scale = {"h": 3600, "m": 60, "s": 1, "ms": 0.001}
    return sum(float(a) * scale[b] for a, b in parts)


def flags(args):
    """--name=value arguments as a dict (a later one wins, as for absl flags)."""
    out = {}
    for arg in args:
        match = re.fullmatch(r"--([a-z_]+)=(.*)", str(arg))
        if match:
            out[match.group(1)] = match.group(2)
    return out


def port_of(listen):
    return int(listen.rsplit(":", 1)[1])


class Kubernetes(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.deployment = load(os.path.join(K8S, "deployment.yaml"))
        cls.service = load(os.path.join(K8S, "service.yaml"))
        cls.hpa = load(os.path.join(K8S, "hpa.yaml"))
        cls.kustomization = load(os.path.join(K8S, "kustomization.yaml"))
        monitor = os.path.join(K8S, "servicemonitor.yaml")
        cls.monitor = load(monitor) if os.path.exists(monitor) else None
        cls.pod = cls.deployment["spec"]["template"]
        (cls.container,) = [c for c in cls.pod["spec"]["containers"] if c["name"] == "smoothd"]
        cls.flags = flags(cls.container.get("args", []))
        cls.ports = {p["name"]: p["containerPort"] for p in cls.container["ports"]}

    def test_image_tag_is_the_project_version(self):
        version = project_version()
        image = self.container["image"]
        self.assertEqual(image.rsplit(":", 1), ["smoothd", version])
        (entry,) = [i for i in self.kustomization["images"] if i["name"] == "smoothd"]
        self.assertEqual(str(entry["newTag"]), version)
        # A tag that is never moved: a node's cached copy is right.
        self.assertIn(self.container["imagePullPolicy"], ("IfNotPresent", "Always"))

    def test_metrics_port_agrees_everywhere(self):
        self.assertIn("metrics_listen", self.flags, "--metrics_listen is not set")
        port = port_of(self.flags["metrics_listen"])
        self.assertEqual(self.ports.get("metrics"), port)
        annotations = self.pod["metadata"].get("annotations", {})
        self.assertEqual(annotations.get("prometheus.io/scrape"), "true")
        self.assertEqual(annotations.get("prometheus.io/port"), str(port))
        self.assertEqual(annotations.get("prometheus.io/path"), "/metrics")
        (service_port,) = [p for p in self.service["spec"]["ports"] if p["name"] == "metrics"]
        self.assertIn(service_port["targetPort"], ("metrics", port))
        self.assertEqual(service_port["port"], port)
        if self.monitor is not None:
            endpoints = self.monitor["spec"]["endpoints"]
            self.assertEqual([e["port"] for e in endpoints], ["metrics"])
            self.assertEqual([e.get("path", "/metrics") for e in endpoints], ["/metrics"])
            self.assertEqual(self.monitor["spec"]["selector"]["matchLabels"],
                             self.service["metadata"]["labels"])

    def test_memory_limit_is_set_requested_and_holds_the_budget(self):
        resources = self.container["resources"]
        limit = quantity(resources["limits"]["memory"], K8S_UNITS)
        # The budget is a share of the limit; a request below it lets the node overcommit and
        # OOM-kill the pod while it is inside its budget.
        self.assertEqual(quantity(resources["requests"]["memory"], K8S_UNITS), limit)
        budget = self.flags.get("memory_budget", "")
        if budget:
            share, absolute = byte_size(budget)
            if share is not None:
                self.assertLessEqual(share, 1.0)
            else:
                self.assertLess(absolute, limit, "--memory_budget is above the memory limit")

    def test_max_connection_age_is_set(self):
        self.assertIn("max_connection_age", self.flags)
        age = seconds(self.flags["max_connection_age"])
        self.assertTrue(0 < age < float("inf"), "max_connection_age = %s" % age)
        self.assertIn("max_connection_age_grace", self.flags)
        seconds(self.flags["max_connection_age_grace"])  # Parses (inf allowed).

    def test_termination_outlasts_prestop_and_drain(self):
        drain = seconds(self.flags.get("drain_timeout", "30s"))
        sleep = 0.0
        command = self.container.get("lifecycle", {}).get("preStop", {}).get("exec", {})
        if command.get("command", [""])[0].endswith("sleep"):
            sleep = float(command["command"][1])
        self.assertGreater(self.pod["spec"]["terminationGracePeriodSeconds"], sleep + drain)

    def test_one_grpc_port(self):
        port = self.ports["grpc"]
        self.assertEqual(port_of(self.flags.get("listen", "0.0.0.0:50051")), port)
        for probe in ("startupProbe", "readinessProbe", "livenessProbe"):
            self.assertEqual(self.container[probe]["grpc"]["port"], port, probe)
        (service_port,) = [p for p in self.service["spec"]["ports"] if p["name"] == "grpc"]
        self.assertIn(service_port["targetPort"], ("grpc", port))

    def test_kustomization_and_hpa_cover_the_deployment(self):
        manifests = sorted(f for f in os.listdir(K8S)
                           if f.endswith(".yaml") and f not in ("kustomization.yaml",
                                                                "servicemonitor.yaml"))
        self.assertEqual(sorted(self.kustomization["resources"]), manifests)
        target = self.hpa["spec"]["scaleTargetRef"]
        self.assertEqual((target["kind"], target["name"]),
                         ("Deployment", self.deployment["metadata"]["name"]))
        self.assertNotIn("replicas", self.deployment["spec"], "the HPA owns the replica count")


class Compose(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.compose = load(COMPOSE)
        cls.smoothd = cls.compose["services"]["smoothd"]
        cls.flags = flags(cls.smoothd.get("command", []))

    def test_image_tag_is_the_project_version(self):
        version = project_version()
        for name, service in self.compose["services"].items():
            if "image" in service:
                self.assertEqual(service["image"].rsplit(":", 1), ["smoothd", version], name)

    def test_metrics_port_is_exposed(self):
        self.assertIn("metrics_listen", self.flags, "--metrics_listen is not set")
        port = port_of(self.flags["metrics_listen"])
        self.assertIn(str(port), [str(p) for p in self.smoothd.get("expose", [])])

    def test_memory_limit_is_set_and_holds_the_budget(self):
        limit = quantity(str(self.smoothd["deploy"]["resources"]["limits"]["memory"]).lower(),
                         DOCKER_UNITS)
        budget = self.flags.get("memory_budget", "")
        if budget:
            share, absolute = byte_size(budget)
            if share is not None:
                self.assertLessEqual(share, 1.0)
            else:
                self.assertLess(absolute, limit, "--memory_budget is above the memory limit")

    def test_max_connection_age_is_set(self):
        age = seconds(self.flags.get("max_connection_age", "inf"))
        self.assertTrue(0 < age < float("inf"), "max_connection_age = %s" % age)

    def test_stop_grace_outlasts_the_drain(self):
        drain = seconds(self.flags.get("drain_timeout", "30s"))
        self.assertGreater(seconds(self.smoothd["stop_grace_period"]), drain)


class Parsers(unittest.TestCase):
    """The test's own readers, on values whose meaning is documented (a reader that read
    everything as 0 would pass every comparison above)."""

    def test_quantities(self):
        self.assertEqual(quantity("2Gi", K8S_UNITS), 2 * 2**30)
        self.assertEqual(quantity("1500M", K8S_UNITS), 1.5e9)
        self.assertEqual(quantity("2g", DOCKER_UNITS), 2 * 2**30)  # docker run --memory: binary
        self.assertEqual(byte_size("800Mi"), (None, 800 * 2**20))
        self.assertEqual(byte_size("1.5GiB"), (None, 1.5 * 2**30))
        self.assertEqual(byte_size("2G"), (None, 2e9))
        self.assertEqual(byte_size("70%"), (0.7, None))

    def test_durations(self):
        self.assertEqual(seconds("5m"), 300)
        self.assertEqual(seconds("1h30m"), 5400)
        self.assertEqual(seconds("inf"), float("inf"))
        with self.assertRaises(AssertionError):
            seconds("5 minutes")


def main():
    if yaml is None:
        print("manifests_test: PyYAML (Debian's python3-yaml) is not installed", file=sys.stderr)
        return 1 if os.environ.get("CI") == "true" else SKIP
    program = unittest.main(exit=False)
    return 0 if program.result.wasSuccessful() else 1


if __name__ == "__main__":
    sys.exit(main())
