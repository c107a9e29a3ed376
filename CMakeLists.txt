cmake_minimum_required(VERSION 3.25)
project(smoothd VERSION 0.1.0 DESCRIPTION "Motion-capture smoothing service" LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(SMOOTHD_BUILD_TESTS "Build the tests" ON)
option(SMOOTHD_BUILD_BENCH "Build the benchmarks" ON)

add_compile_options(-Wall -Wextra)

# ASan + UBSan over everything built here (scripts/lib/sanitize.sh: build-asan, the unit tests).
option(SMOOTHD_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
if(SMOOTHD_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer
                      -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined -fno-omit-frame-pointer
                   -fno-sanitize-recover=undefined)
endif()

# Debian's packages only; nothing is fetched at configure time.
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(absl CONFIG REQUIRED)
find_package(Protobuf REQUIRED)
find_package(gRPC CONFIG REQUIRED)

add_subdirectory(core)
add_subdirectory(proto)
add_subdirectory(server)
add_subdirectory(client)

if(SMOOTHD_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
endif()
if(SMOOTHD_BUILD_BENCH)
  find_package(benchmark REQUIRED)
  add_subdirectory(bench)
endif()

# libFuzzer targets (tests/fuzz, scripts/fuzz): clang only, in a build of their own.
option(SMOOTHD_FUZZ "Build libFuzzer targets (clang)" OFF)
if(SMOOTHD_FUZZ)
  add_subdirectory(tests/fuzz)
endif()
