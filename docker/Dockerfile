# smoothd and smoothctl in one small image: a Debian build stage that compiles and unit-tests,
# and a slim runtime stage with only the shared libraries the two binaries link.
#
#   docker build -f docker/Dockerfile -t smoothd .        (from the repository root)
#   docker run --rm -p 50051:50051 smoothd
#
# Both base images are arguments so that a locally made Debian image can stand in for
# Docker Hub's (docker/test-image.sh does that). See docs/deploy.md.
ARG BUILD_IMAGE=debian:bookworm
ARG BASE_IMAGE=debian:bookworm-slim

FROM ${BUILD_IMAGE} AS build
# scripts/lib/common.sh's SMOOTHD_PACKAGES (help2man writes the man pages at build time), and of
# its SMOOTHD_TEST_PACKAGES GoogleTest, Google Benchmark and openssl (the security tests'
# certificates): not Python or Chromium (the tests that need them are excluded below). The
# benchmarks are built as scripts/test builds them, since ctest runs them once in a smoke mode.
RUN apt-get update \
 && DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends \
      g++ cmake make pkg-config \
      libgrpc++-dev protobuf-compiler-grpc libprotobuf-dev protobuf-compiler grpc-proto \
      libeigen3-dev libabsl-dev help2man golang-github-gogo-googleapis-dev prometheus-cpp-dev \
      libgtest-dev libgmock-dev libbenchmark-dev openssl \
 && rm -rf /var/lib/apt/lists/*
WORKDIR /src
COPY . .
RUN cmake -S . -B /build -DCMAKE_BUILD_TYPE=Release -DSMOOTHD_BUILD_TESTS=ON \
 && cmake --build /build -j "$(nproc)"
# The tests that need nothing but this tree and loopback. Excluded: the shared data set
# (../shared is outside the build context), the tests driven by Python (the Python client,
# smoothctl end to end, the scipy comparison: no Python here) and the reliability suite (label
# "reliability": a minute of soak and faults, run by scripts/test). Any other test that wants
# shared data skips itself, since CI is unset and SMOOTHD_SHARED names nothing.
ARG CTEST_EXCLUDE="python_client|python_package|deploy_manifests|smoothctl_cli|compare_scipy|PaperClip|PaperChannel|RoundTripTest[.]|Cmu0101|SyntheticSinusoidal|OneEuroReference|Shared"
RUN cd /build \
 && env -u CI SMOOTHD_SHARED=/nonexistent \
      ctest --output-on-failure -j "$(nproc)" --timeout 300 -E "${CTEST_EXCLUDE}" -LE reliability \
 && strip --strip-unneeded /build/server/smoothd /build/client/smoothctl

FROM ${BASE_IMAGE} AS runtime
# What `ldd` lists for the two binaries, by Debian package (libc6, libgcc-s1 and libstdc++6 are
# in the base already, or come as dependencies).
RUN apt-get update \
 && DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends \
      libgrpc++1.51 libgrpc29 libprotobuf32 libabsl20220623 libc-ares2 libre2-9 libssl3 \
      libprometheus-cpp-core1.0 libprometheus-cpp-pull1.0 libcivetweb1 zlib1g libstdc++6 \
 && rm -rf /var/lib/apt/lists/* /var/cache/apt/*.bin /var/cache/apt/archives/*.deb \
 && groupadd --system --gid 10001 smoothd \
 && useradd --system --uid 10001 --gid 10001 --no-create-home --home-dir /nonexistent \
      --shell /usr/sbin/nologin smoothd
COPY --from=build /build/server/smoothd /build/client/smoothctl /usr/local/bin/
USER 10001:10001
EXPOSE 50051
# smoothd drains on SIGTERM: health NOT_SERVING, new calls refused, calls under way get
# --drain_timeout (default 30s), then exit 0. Give the container that long to stop
# (docker stop -t 35, compose stop_grace_period, Kubernetes terminationGracePeriodSeconds).
STOPSIGNAL SIGTERM
HEALTHCHECK --interval=10s --timeout=3s --start-period=5s --retries=3 \
  CMD ["/usr/local/bin/smoothctl", "health", "--server", "127.0.0.1:50051", "--timeout", "2s"]
ENTRYPOINT ["/usr/local/bin/smoothd", "--listen=0.0.0.0:50051"]
CMD []
