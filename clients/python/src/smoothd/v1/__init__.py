"""smoothd.v1: the stubs generated from proto/smoothd/v1/smoothd.proto when the package is built.

`smoothd_pb2` (the messages) and `smoothd_pb2_grpc` (SmoothdStub) are written here by setup.py's
build_py with protoc and grpc_python_plugin; they are never checked in or edited.
"""
