"""Builds the smoothd client; the gRPC stubs are generated here, at build time, never checked in.

`build_py` runs Debian's protoc with grpc_python_plugin on the published contract
(proto/smoothd/v1/smoothd.proto, found at ../../proto from this file or at $SMOOTHD_PROTO_DIR)
into the build tree as smoothd/v1/smoothd_pb2.py and smoothd_pb2_grpc.py, and generates
grpc.health.v1's messages (from grpc-proto's health.proto, or $SMOOTHD_HEALTH_PROTO) as
smoothd/_health_pb2.py, and google.rpc.Status and RetryInfo (the details of a refusal for load)
as a descriptor set, smoothd/_rpc_status.desc, from Debian's google/rpc/status.proto and
error_details.proto (golang-github-gogo-googleapis-dev, or $SMOOTHD_GOOGLEAPIS_PROTO_DIR):
smoothd/_retry.py makes their classes in a descriptor pool of its own.
"""

import os
import shutil
import subprocess
import tempfile

from setuptools import setup
from setuptools.command.build_py import build_py

HERE = os.path.dirname(os.path.abspath(__file__))
PROTOC = os.environ.get("SMOOTHD_PROTOC", "/usr/bin/protoc")
GRPC_PLUGIN = os.environ.get("SMOOTHD_GRPC_PYTHON_PLUGIN", "/usr/bin/grpc_python_plugin")
# Debian's grpc-proto package ships the health service's contract here.
HEALTH_PROTO_CANDIDATES = [
    "/usr/share/grpc-proto/grpc/health/v1/health.proto",
    "/usr/include/grpc/health/v1/health.proto",
]
# Debian has no googleapis-common-protos; golang-github-gogo-googleapis-dev ships google/rpc's
# protos (plain proto3, importing only google/protobuf), as the server's build uses them.
GOOGLEAPIS_PROTO_DIR_CANDIDATES = ["/usr/share/gocode/src/github.com/gogo/googleapis"]
RPC_PROTOS = ["google/rpc/status.proto", "google/rpc/error_details.proto"]


def _proto_dir():
    proto_dir = os.environ.get("SMOOTHD_PROTO_DIR") or os.path.join(HERE, "..", "..", "proto")
    proto = os.path.join(proto_dir, "smoothd", "v1", "smoothd.proto")
    if not os.path.isfile(proto):
        raise SystemExit("smoothd client build: %s not found; set SMOOTHD_PROTO_DIR to the folder "
                         "holding smoothd/v1/smoothd.proto" % proto)
    return proto_dir


def _health_proto():
    for path in [os.environ.get("SMOOTHD_HEALTH_PROTO")] + HEALTH_PROTO_CANDIDATES:
        if path and os.path.isfile(path):
            return path
    raise SystemExit("smoothd client build: grpc/health/v1/health.proto not found (Debian: "
                     "apt-get install grpc-proto), or set SMOOTHD_HEALTH_PROTO")


def _googleapis_proto_dir():
    for path in [os.environ.get("SMOOTHD_GOOGLEAPIS_PROTO_DIR")] + GOOGLEAPIS_PROTO_DIR_CANDIDATES:
        if path and all(os.path.isfile(os.path.join(path, p)) for p in RPC_PROTOS):
            return path
    raise SystemExit("smoothd client build: google/rpc/status.proto and error_details.proto not "
                     "found (Debian: apt-get install golang-github-gogo-googleapis-dev), or set "
                     "SMOOTHD_GOOGLEAPIS_PROTO_DIR to the folder holding google/rpc/")


def _run(command):
    try:
        subprocess.run(command, check=True)
    except FileNotFoundError as missing:
        raise SystemExit("smoothd client build: %s (Debian: apt-get install protobuf-compiler "
                         "protobuf-compiler-grpc)" % missing)


class BuildPyWithStubs(build_py):
    """build_py, then the stubs generated from the contract into the build tree."""

    def run(self):
        super().run()
        proto_dir = _proto_dir()
        _run([PROTOC, "-I", proto_dir, "--python_out=" + self.build_lib,
              "--grpc_out=" + self.build_lib, "--plugin=protoc-gen-grpc=" + GRPC_PLUGIN,
              os.path.join(proto_dir, "smoothd", "v1", "smoothd.proto")])
        # health.proto imports nothing, so its module can live anywhere; its descriptor keeps
        # the name grpc/health/v1/health.proto, the same as grpcio-health-checking's.
        health = _health_proto()
        root = os.path.dirname(os.path.dirname(os.path.dirname(os.path.dirname(health))))
        with tempfile.TemporaryDirectory() as out:
            _run([PROTOC, "-I", root, "--python_out=" + out, health])
            shutil.copyfile(os.path.join(out, "grpc", "health", "v1", "health_pb2.py"),
                            os.path.join(self.build_lib, "smoothd", "_health_pb2.py"))
        # A descriptor set, not _pb2 modules: those would register google/rpc/status.proto in
        # protobuf's default pool, where googleapis-common-protos' (grpcio-status') differs.
        googleapis = _googleapis_proto_dir()
        _run([PROTOC, "-I", googleapis, "--include_imports",
              "--descriptor_set_out=" + os.path.join(self.build_lib, "smoothd", "_rpc_status.desc")]
             + [os.path.join(googleapis, p) for p in RPC_PROTOS])


setup(cmdclass={"build_py": BuildPyWithStubs})
