cmake_minimum_required(VERSION 3.22)
project(ngf VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(NGF_NATIVE "Compile with -march=native" ON)
set(NGF_WITH_REALSENSE AUTO CACHE STRING "Build the RealSense camera bridge (ON, OFF, AUTO)")
option(NGF_BUILD_TESTS "Build the GoogleTest suite" ON)
option(NGF_BUILD_BENCH "Build the benchmarks" ON)
# Where tests and benchmarks find ../shared (object meshes). Overridable at run time by NGF_SHARED_DIR.
set(NGF_SHARED_DIR "${CMAKE_SOURCE_DIR}/../shared" CACHE PATH "Path of the shared/ data folder")

list(APPEND CMAKE_MODULE_PATH "${CMAKE_SOURCE_DIR}/cmake")

add_compile_options(-Wall -Wextra)
if(NGF_NATIVE)
  add_compile_options(-march=native)
  # GCC 12 reports false -W(maybe-)uninitialized warnings inside its own
  # avx512fintrin.h (_mm512_undefined_*) when Eigen's AVX-512 packets are
  # inlined (GCC bug 105593, fixed in GCC 13). Silence only that case.
  if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
    add_compile_options(-Wno-uninitialized -Wno-maybe-uninitialized)
  endif()
endif()

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(embree 3 REQUIRED)
find_package(TBB REQUIRED)
find_package(absl REQUIRED)
find_package(NgfOpenCV REQUIRED)
find_package(Threads REQUIRED)
if(NGF_BUILD_BENCH)
  find_package(benchmark REQUIRED)
endif()

add_subdirectory(engine)
add_subdirectory(bench)
add_subdirectory(clients/cpp)
if(NGF_BUILD_TESTS)
  find_package(GTest REQUIRED)
  enable_testing()
  add_subdirectory(tests)
endif()
