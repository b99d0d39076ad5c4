#!/usr/bin/env bash
# README command 2: install dependencies, build, run every test with ctest.
#
# Two trees (DESIGN §9, docs/KERNELS.md):
#  1. build/                the default build (baseline x86-64, kernels for every ISA chosen at
#                           run time): the whole suite, each kernel test once per ISA this CPU
#                           can run, plus the ISA-isolation check of the binaries.
#  2. build-x86-64-v3/      GCC with -march=x86-64-v3 on every file (the code an AVX2 robot
#                           computer gets from NGF_NATIVE, and the compiler's AVX2 code
#                           generation everywhere, not only in the kernels): the kernel suites
#                           (core, field, render, mapping), with AVX-512 kernels left out so the
#                           refusal of an uncompiled ISA is exercised. Skipped on a CPU without
#                           AVX2 (it could not run them).
# Then the libFuzzer targets (fuzz/, scripts/fuzz.sh) are built with clang + ASan + UBSan in
# build-fuzz/ and each runs NGF_FUZZ_SECONDS (default 10) on its seeds: the readers stay
# fuzzable and their seeds stay valid. Long runs: scripts/fuzz.sh 600.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
bash scripts/build.sh
(cd build && ctest --output-on-failure -j "$(nproc)" --timeout 900)

if grep -qw avx2 /proc/cpuinfo && grep -qw fma /proc/cpuinfo; then
  echo "run_tests: second tree, -march=x86-64-v3 everywhere (kernel suites)"
  cmake -S . -B build-x86-64-v3 -G Ninja -DCMAKE_BUILD_TYPE=Release \
    -DCMAKE_CXX_FLAGS="-march=x86-64-v3" -DNGF_KERNEL_ISAS="generic;avx2" \
    -DNGF_TEST_FOLDERS="engine/core;engine/field;engine/render;engine/mapping;engine/graspness" \
    >/dev/null
  cmake --build build-x86-64-v3 -j "$(nproc)" --target engine_core_test engine_field_test \
    engine_render_test engine_mapping_test engine_graspness_test
  (cd build-x86-64-v3 && ctest --output-on-failure -j "$(nproc)" --timeout 900)
else
  echo "run_tests: this CPU has no AVX2 + FMA: the -march=x86-64-v3 tree is skipped"
fi

echo "run_tests: fuzz targets, ${NGF_FUZZ_SECONDS:-10} s each (scripts/fuzz.sh)"
bash scripts/fuzz.sh "${NGF_FUZZ_SECONDS:-10}"
