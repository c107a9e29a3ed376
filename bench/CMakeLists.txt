# Benchmarks: built with the project, run by hand (docs/performance.md); CI runs each once in a
# quick smoke mode (tests/CMakeLists.txt).
add_executable(core_bench core_bench.cc)
target_link_libraries(core_bench PRIVATE smoothd_core benchmark::benchmark)
