# Shared by scripts/run and scripts/test: dependencies and the build. Source it, don't run it.

SMOOTHD_ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
SMOOTHD_BUILD=${SMOOTHD_BUILD:-$SMOOTHD_ROOT/build}

# Debian bookworm packages. What building and running smoothd and smoothctl needs (scripts/run):
# the toolchain, the libraries (prometheus-cpp for the metrics), grpc-proto (the health service's
# proto), golang-github-gogo-googleapis-dev (google/rpc/status.proto and error_details.proto:
# the retry hint of a refusal) and help2man (the man pages, written at build time).
SMOOTHD_PACKAGES=(
  g++ cmake make pkg-config
  libgrpc++-dev protobuf-compiler-grpc libprotobuf-dev protobuf-compiler grpc-proto
  libeigen3-dev libabsl-dev help2man golang-github-gogo-googleapis-dev prometheus-cpp-dev
)
# What the tests add (scripts/test): GoogleTest and Google Benchmark; Debian's Python with numpy,
# scipy and grpcio for the reference computations and the Python client test; pip, setuptools
# and wheel install clients/python (its stubs from protoc and grpc_python_plugin, the health
# service's from grpc-proto), pytest runs its tests, matplotlib its example, prometheus-client
# parses the scraped metrics (tests/cli/operations_test.py), yaml reads the deployment
# manifests (tests/deploy); openssl makes the
# security tests' certificates; Chromium renders the study report and, driven through
# chromium-driver by python3-selenium, the HTML report (tests/cli/report_test.py); dpkg-dev
# (dpkg-shlibdeps), file and debootstrap make and check the Debian packages
# (packaging/test-packages.sh). scripts/fuzz installs clang-14 and libclang-rt-14-dev itself.
SMOOTHD_TEST_PACKAGES=(
  libgtest-dev libgmock-dev libbenchmark-dev
  python3 python3-numpy python3-scipy python3-grpcio python3-protobuf
  python3-pip python3-setuptools python3-wheel python3-pytest python3-matplotlib
  python3-prometheus-client python3-yaml
  openssl chromium chromium-driver python3-selenium dpkg-dev file debootstrap
)

smoothd_log() { printf 'smoothd: %s\n' "$*" >&2; }

# Installs whatever of SMOOTHD_PACKAGES (and "$@") is missing; silent when nothing is.
smoothd_install_deps() {
  smoothd_install_packages "${SMOOTHD_PACKAGES[@]}" "$@"
}

# Installs whatever of the packages named is missing; silent when nothing is.
smoothd_install_packages() {
  local missing=() pkg
  for pkg in "$@"; do
    dpkg-query -W -f='${Status}' "$pkg" 2>/dev/null | grep -q "install ok installed" ||
      missing+=("$pkg")
  done
  [ ${#missing[@]} -eq 0 ] && return 0
  local sudo=""
  if [ "$(id -u)" -ne 0 ]; then
    command -v sudo >/dev/null || { smoothd_log "need root (or sudo) to install: ${missing[*]}"; return 1; }
    sudo=sudo
  fi
  smoothd_log "installing ${missing[*]}"
  local log
  log=$(mktemp)
  if ! { $sudo apt-get update -qq &&
         DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends \
           "${missing[@]}"; } >"$log" 2>&1; then
    cat "$log" >&2
    rm -f "$log"
    smoothd_log "apt-get failed"
    return 1
  fi
  rm -f "$log"
}

# Configures and builds into $SMOOTHD_BUILD (Release); output only on failure. Arguments name
# the targets to build (default: all). SMOOTHD_CMAKE_OPTIONS (an array) adds cmake options:
# scripts/test turns the tests and benchmarks on. Without it, a build folder configured before
# keeps its options (scripts/run and scripts/test share build/), and a new one gets neither:
# they need SMOOTHD_TEST_PACKAGES, which running does not.
smoothd_build() {
  local log="$SMOOTHD_BUILD/build.log" targets=()
  local options=(${SMOOTHD_CMAKE_OPTIONS[@]+"${SMOOTHD_CMAKE_OPTIONS[@]}"})
  [ $# -gt 0 ] && targets=(--target "$@")
  if [ ${#options[@]} -eq 0 ] && [ ! -f "$SMOOTHD_BUILD/CMakeCache.txt" ]; then
    options=(-DSMOOTHD_BUILD_TESTS=OFF -DSMOOTHD_BUILD_BENCH=OFF)
  fi
  mkdir -p "$SMOOTHD_BUILD"
  if ! { cmake -S "$SMOOTHD_ROOT" -B "$SMOOTHD_BUILD" -DCMAKE_BUILD_TYPE=Release \
           ${options[@]+"${options[@]}"} &&
         cmake --build "$SMOOTHD_BUILD" -j "$(nproc)" "${targets[@]}"; } >"$log" 2>&1; then
    grep -E "error|Error|warning" "$log" | head -50 >&2 || true
    smoothd_log "build failed; full log: $log"
    return 1
  fi
  if grep -q "warning:" "$log"; then
    grep -A3 "warning:" "$log" >&2
  fi
}
