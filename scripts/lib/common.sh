# Shared by scripts/run and scripts/test: dependencies and the build. Source it, don't run it.

SMOOTHD_ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
SMOOTHD_BUILD=${SMOOTHD_BUILD:-$SMOOTHD_ROOT/build}

# Debian bookworm packages: the toolchain, the libraries, and Debian's Python with numpy, scipy
# and grpcio for the reference computations and the Python client test; pip, setuptools and
# wheel install clients/python (its stubs from protoc and grpc_python_plugin, the health
# service's from grpc-proto), pytest runs its tests, matplotlib its example.
SMOOTHD_PACKAGES=(
  g++ cmake make pkg-config
  libgrpc++-dev protobuf-compiler-grpc libprotobuf-dev protobuf-compiler grpc-proto
  libeigen3-dev libabsl-dev libgtest-dev libgmock-dev libbenchmark-dev
  python3 python3-numpy python3-scipy python3-grpcio python3-protobuf
  python3-pip python3-setuptools python3-wheel python3-pytest python3-matplotlib
  chromium openssl clang-14 libclang-rt-14-dev
)

smoothd_log() { printf 'smoothd: %s\n' "$*" >&2; }

# Installs whatever of SMOOTHD_PACKAGES (and "$@") is missing; silent when nothing is.
smoothd_install_deps() {
  local missing=() pkg
  for pkg in "${SMOOTHD_PACKAGES[@]}" "$@"; do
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

# Configures and builds into $SMOOTHD_BUILD (Release, with tests); output only on failure.
# Arguments name the targets to build (default: all).
smoothd_build() {
  local log="$SMOOTHD_BUILD/build.log" targets=()
  [ $# -gt 0 ] && targets=(--target "$@")
  mkdir -p "$SMOOTHD_BUILD"
  if ! { cmake -S "$SMOOTHD_ROOT" -B "$SMOOTHD_BUILD" -DCMAKE_BUILD_TYPE=Release \
           -DSMOOTHD_BUILD_TESTS=ON &&
         cmake --build "$SMOOTHD_BUILD" -j "$(nproc)" "${targets[@]}"; } >"$log" 2>&1; then
    grep -E "error|Error|warning" "$log" | head -50 >&2 || true
    smoothd_log "build failed; full log: $log"
    return 1
  fi
  if grep -q "warning:" "$log"; then
    grep -A3 "warning:" "$log" >&2
  fi
}
