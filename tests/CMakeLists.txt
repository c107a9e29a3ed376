include(GoogleTest)

# Every tests/<folder>/*_test.cc is one test binary; its tests are registered with ctest.
function(smoothd_add_tests folder)
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${folder}/*_test.cc)
  foreach(source ${sources})
    get_filename_component(name ${source} NAME_WE)
    add_executable(${name} ${source})
    target_link_libraries(${name} PRIVATE ${ARGN} GTest::gtest GTest::gtest_main)
    target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR})
    target_compile_definitions(${name} PRIVATE SMOOTHD_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300)
  endforeach()
endfunction()

smoothd_add_tests(core smoothd_core)
foreach(layer signal linalg spline penalized filters)
  smoothd_add_tests(core/${layer} smoothd_core)
endforeach()
add_subdirectory(core)
smoothd_add_tests(server smoothd_server_lib)
add_subdirectory(e2e)
smoothd_add_tests(client smoothd_client_lib)

# Benchmarks are not pass/fail tests: CI runs each once, on small sizes, to keep them working.
if(SMOOTHD_BUILD_BENCH)
  add_test(NAME core_bench_smoke
    COMMAND core_bench --benchmark_min_time=0
      "--benchmark_filter=^BM_(BSplineFitEvaluate|Copy)/(1000|10000)/|^BM_BandSolve[A-Za-z]*/1000/|^BM_(MovingAverage|Kalman)/1000000/")
  add_test(NAME filters_bench_smoke
    COMMAND filters_bench --benchmark_min_time=0 --benchmark_filter=/12000)
  add_test(NAME rotation_bench_smoke
    COMMAND rotation_bench --benchmark_min_time=0 --benchmark_filter=/12000)
  add_test(NAME compare_scipy_quick
    COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/bench/compare_scipy.py --quick
      $<TARGET_FILE:bspline_file_bench>)
  add_test(NAME load_clip_smoke
    COMMAND smoothd_load --spawn=$<TARGET_FILE:smoothd> --quick --rpc=clip --filter=bspline --compare)
  add_test(NAME load_stream_smoke
    COMMAND smoothd_load --spawn=$<TARGET_FILE:smoothd> --quick --rpc=stream --filter=kalman
      --compare --mode=pipelined)
  # The transport floor stays a floor: filter none may not cost more than 2.5x the B-spline
  # (which fits as the chunks arrive) on the same path, side by side in one run, at a size
  # where a data path that strides through memory or copies the clip again shows (100,000 x
  # 132: 106 MB each way). Measured here: 1.2-1.5x at this commit, 1.9-2.2x before the
  # unwrapping went in frame order, 5.9x in the regression issue 13 found. A ratio, never an
  # absolute time; run alone, as memory bandwidth shared with other tests skews it.
  add_test(NAME load_clip_ratio
    COMMAND smoothd_load --spawn=$<TARGET_FILE:smoothd> --rpc=clip --filter=bspline --compare
      --frames=100000 --channels=132 --count=2 --warmup=0s --max_none_ratio=2.5)
  # The Python client's path, the same way (bench/python_client_bench.py --check).
  add_test(NAME python_client_bench_check
    COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/bench/python_client_bench.py --check
      --smoothd $<TARGET_FILE:smoothd> --proto-dir ${PROJECT_SOURCE_DIR}/proto
      --frames 20000 --channels 32)
  # The HTML report opened in headless Chromium on a 1-minute clip (bench/report_open.py).
  add_test(NAME report_open_quick
    COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/bench/report_open.py --quick
      --smoothd $<TARGET_FILE:smoothd> --smoothctl $<TARGET_FILE:smoothctl>)
  set_tests_properties(report_open_quick PROPERTIES TIMEOUT 180)
  set_tests_properties(core_bench_smoke filters_bench_smoke rotation_bench_smoke
    compare_scipy_quick load_clip_smoke
    load_stream_smoke load_clip_ratio python_client_bench_check PROPERTIES TIMEOUT 120)
  set_tests_properties(load_clip_ratio python_client_bench_check PROPERTIES RUN_SERIAL TRUE)
endif()
add_subdirectory(cli)
smoothd_add_tests(security smoothd_server_lib)
add_subdirectory(reliability)
# The deployment files agree with each other and with the server (image tag, metrics port,
# memory limit and budget, connection age): tests/deploy/manifests_test.py, with Debian's PyYAML.
add_test(NAME deploy_manifests
  COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/tests/deploy/manifests_test.py)
set_tests_properties(deploy_manifests PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 60)
