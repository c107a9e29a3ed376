# The AddressSanitizer + UndefinedBehaviorSanitizer build of the unit tests. Source it after
# common.sh, then call smoothd_sanitize_test; scripts/test does, and so can a shell:
#   source scripts/lib/common.sh; source scripts/lib/sanitize.sh; smoothd_sanitize_test
#
# gcc is enough for ASan + UBSan (clang is needed only for libFuzzer, scripts/fuzz). Any report
# fails the run: UBSan is built with -fno-sanitize-recover and halts, ASan always does, and
# LeakSanitizer reports at exit.

SMOOTHD_ASAN_BUILD=${SMOOTHD_ASAN_BUILD:-$SMOOTHD_ROOT/build-asan}

# The tests left out: the ones driven from Python or spawning many processes (slow under ASan,
# and their C++ is the same code the in-process tests run), the benchmarks (not built here), and
# tests/reliability's suites that bound the server's RSS, which ASan's shadow memory and
# quarantine (256 MB by default) inflate by design: their bounds fail with no report.
SMOOTHD_ASAN_EXCLUDE=${SMOOTHD_ASAN_EXCLUDE:-"smoothctl_cli|python_client|python_package|compare_scipy|load_|bench|BadRequestsTest|ClientCancelTest|SlowReaderTest"}

# Configures $SMOOTHD_ASAN_BUILD with -DSMOOTHD_SANITIZE=ON, builds, runs ctest; output only on
# failure (the build log's errors, or ctest's failing tests with their sanitizer reports).
smoothd_sanitize_test() {
  local log="$SMOOTHD_ASAN_BUILD/build.log"
  mkdir -p "$SMOOTHD_ASAN_BUILD"
  # RelWithDebInfo: optimized like the real build (so the tests' timings hold) with line
  # numbers in every stack.
  if ! { cmake -S "$SMOOTHD_ROOT" -B "$SMOOTHD_ASAN_BUILD" -DCMAKE_BUILD_TYPE=RelWithDebInfo \
           -DSMOOTHD_SANITIZE=ON -DSMOOTHD_BUILD_TESTS=ON -DSMOOTHD_BUILD_BENCH=OFF &&
         cmake --build "$SMOOTHD_ASAN_BUILD" -j "$(nproc)"; } >"$log" 2>&1; then
    grep -E "error|Error" "$log" | head -50 >&2 || true
    smoothd_log "sanitizer build failed; full log: $log"
    return 1
  fi
  local out="$SMOOTHD_ASAN_BUILD/ctest.log" rc=0
  (cd "$SMOOTHD_ASAN_BUILD" &&
     ASAN_OPTIONS=detect_leaks=1 \
     UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
     ctest --output-on-failure -j "$(nproc)" --timeout 600 -E "$SMOOTHD_ASAN_EXCLUDE" \
       -LE reliability) \
    >"$out" 2>&1 || rc=$?
  # A report in a test that still passed (a child process's, say) is a failure too.
  if [ $rc -ne 0 ] || grep -qE "ERROR: (AddressSanitizer|LeakSanitizer)|runtime error:" "$out"; then
    grep -E -B2 -A40 "ERROR: (AddressSanitizer|LeakSanitizer)|runtime error:" "$out" | head -200 >&2 ||
      true
    grep -E "tests passed|tests failed|\*\*\*Failed|Failed  |\(Failed\)|Timeout" "$out" >&2 || true
    smoothd_log "sanitizer tests failed; full log: $out"
    return 1
  fi
  smoothd_log "sanitizers: $(grep -E "tests passed" "$out")"
}
