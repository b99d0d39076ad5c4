cmake_minimum_required(VERSION 3.22)
project(ngf VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

# Off by default: the build runs on any x86-64 CPU and the hot kernels pick the best ISA at run
# time (cmake/NgfKernels.cmake). On, every file is built for this machine's CPU (the binary may
# then die with SIGILL on an older one).
option(NGF_NATIVE "Compile everything with -march=native (not portable)" OFF)
set(NGF_WITH_REALSENSE AUTO CACHE STRING "Build the RealSense camera bridge (ON, OFF, AUTO)")
option(NGF_BUILD_TESTS "Build the GoogleTest suite" ON)
option(NGF_BUILD_BENCH "Build the benchmarks" ON)
# The libFuzzer targets (fuzz/; clang only): the whole tree is then instrumented with
# AddressSanitizer, UBSan and libFuzzer's coverage (scripts/fuzz.sh).
option(NGF_BUILD_FUZZ "Build the libFuzzer targets of every reader (clang)" OFF)
# Where tests and benchmarks find ../shared (object meshes). Overridable at run time by NGF_SHARED_DIR.
set(NGF_SHARED_DIR "${CMAKE_SOURCE_DIR}/../shared" CACHE PATH "Path of the shared/ data folder")

list(APPEND CMAKE_MODULE_PATH "${CMAKE_SOURCE_DIR}/cmake")

add_compile_options(-Wall -Wextra)
# No implicit FMA contraction (GCC contracts a·b + c by default whenever the target has FMA,
# also in ISO mode): results then do not depend on -march (the default baseline build, an
# NGF_NATIVE build and the -march=x86-64-v3 CI tree compute the same), and the kernels use FMA
# exactly where they say so (engine/src/core/kernel_simd.h).
add_compile_options(-ffp-contract=off)
if(NGF_NATIVE)
  add_compile_options(-march=native)
endif()
if(NGF_BUILD_FUZZ)
  add_compile_options(-fsanitize=address,undefined,fuzzer-no-link -fno-sanitize-recover=undefined
                      -fno-omit-frame-pointer -g)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(embree 3 REQUIRED)
find_package(TBB REQUIRED)
find_package(absl REQUIRED)
find_package(NgfOpenCV REQUIRED)
find_package(Threads REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(tinyxml2 REQUIRED)
find_package(Protobuf REQUIRED)
find_package(gRPC CONFIG REQUIRED)
if(NGF_BUILD_BENCH)
  find_package(benchmark REQUIRED)
endif()

# Kernel ISAs and ngf_add_kernels (the flags and NGF_KERNELS_* definitions for every directory).
set(NGF_ENGINE_SOURCE_DIR ${CMAKE_SOURCE_DIR}/engine)
include(NgfKernels)
add_subdirectory(engine)
add_subdirectory(tests/reference)  # ngf_reference: used by the tests and the benchmarks
add_subdirectory(bench)
add_subdirectory(proto)
add_subdirectory(server)
add_subdirectory(clients/cpp)
if(NGF_BUILD_FUZZ)
  add_subdirectory(fuzz)
endif()
if(NGF_BUILD_TESTS)
  find_package(GTest REQUIRED)
  enable_testing()
  add_subdirectory(tests)
endif()
