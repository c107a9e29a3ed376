# Reliability: the real smoothd binary under sustained load, faults and abuse, judged from
# outside (its exit code, its JSON log, its VmRSS). Each *_test.cc here is one test binary.
# RUN_SERIAL: they measure the server's memory and hold the machine's cores; a test running
# beside them would blur both.

add_library(smoothd_reliability_harness STATIC
  smoothd_child.cc
  load_clients.cc
  ${PROJECT_SOURCE_DIR}/tests/e2e/smoothd_process.cc)
target_include_directories(smoothd_reliability_harness PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(smoothd_reliability_harness PUBLIC smoothd_core smoothd_proto
  gRPC::grpc++ protobuf::libprotobuf absl::strings absl::str_format GTest::gtest)
target_compile_definitions(smoothd_reliability_harness PUBLIC
  SMOOTHD_BINARY="$<TARGET_FILE:smoothd>")

file(GLOB reliability_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cc)
foreach(source ${reliability_tests})
  get_filename_component(name ${source} NAME_WE)
  add_executable(${name} ${source})
  target_link_libraries(${name} PRIVATE smoothd_reliability_harness GTest::gtest_main)
  add_dependencies(${name} smoothd)
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60
    PROPERTIES TIMEOUT 150 RUN_SERIAL TRUE LABELS reliability)
endforeach()
# The overload test also runs `smoothctl batch` against a small budget.
target_compile_definitions(overload_test PRIVATE SMOOTHCTL_BINARY="$<TARGET_FILE:smoothctl>")
add_dependencies(overload_test smoothctl)
