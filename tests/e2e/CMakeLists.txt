# Out-of-process tests: the real binaries, and clients in other languages.

# The smoothd binary as a child process: flags, JSON log, RPCs, graceful shutdown.
add_executable(smoothd_binary_test smoothd_binary_test.cc smoothd_process.cc)
target_link_libraries(smoothd_binary_test PRIVATE smoothd_proto gRPC::grpc++ protobuf::libprotobuf
  GTest::gtest GTest::gtest_main)
target_include_directories(smoothd_binary_test PRIVATE ${PROJECT_SOURCE_DIR})
target_compile_definitions(smoothd_binary_test PRIVATE SMOOTHD_BINARY="$<TARGET_FILE:smoothd>")
add_dependencies(smoothd_binary_test smoothd)
gtest_discover_tests(smoothd_binary_test DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 60)

# A Python client (Debian's python3-grpcio, numpy, scipy) with stubs generated at test time from
# the published proto alone, checked against independent numpy/scipy references. The system
# interpreter on purpose: the packages are Debian's, not a virtualenv's.
add_test(NAME python_client
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/python_client_test.py
          --smoothd $<TARGET_FILE:smoothd> --proto-dir ${PROJECT_SOURCE_DIR}/proto)
set_tests_properties(python_client PROPERTIES TIMEOUT 120)

# The Python client package (clients/python, import name smoothd), installed as a user would
# (pip install --no-deps --no-build-isolation, into a temporary folder) and run against the real
# binary: values against scipy, every filter, errors, TLS and tokens, resume after a killed
# replica, both raw encodings, clips over the message limit, the example.
add_test(NAME python_package
  COMMAND /usr/bin/python3 -m pytest -q -p no:cacheprovider ${PROJECT_SOURCE_DIR}/clients/python/tests
          --smoothd $<TARGET_FILE:smoothd> --proto-dir ${PROJECT_SOURCE_DIR}/proto)
set_tests_properties(python_package PROPERTIES TIMEOUT 240)
