#!/usr/bin/env bash
# Runs the ISA-sensitive tests on an emulated older CPU (QEMU user mode, Debian's qemu-user):
# the default build must start and pick the right kernels on any x86-64 CPU, without SIGILL.
#
# usage: emulated_cpu_test.sh <qemu cpu model> <expected kernel isa> <ngf> <engine_field_test>
#            [<engine_graspness_test>]
#   Nehalem: SSE4.2, no AVX          -> the generic kernels only
#   Haswell: AVX2 + FMA, no AVX-512  -> avx2 (and generic)
# Exit 77 (ctest: skipped) when qemu-x86_64 is missing or the host is not x86-64.
set -euo pipefail
cpu=$1 expect=$2 ngf=$3 field_test=$4 graspness_test=${5:-}
if ! command -v qemu-x86_64 >/dev/null || [ "$(uname -m)" != "x86_64" ]; then
  echo "emulated_cpu: qemu-x86_64 not available, skipped"
  exit 77
fi
run() { qemu-x86_64 -cpu "$cpu" "$@" 2> >(grep -v "TCG doesn't support" >&2); }
version=$(run "$ngf" --version)
echo "$version"
echo "$version" | grep -q "kernel isa: $expect " || {
  echo "emulated_cpu: on $cpu the active kernel ISA is not $expect"
  exit 1
}
# The kernel tests of every ISA this CPU has (the instances of the others are not created).
run "$field_test" --gtest_brief=1 \
  --gtest_filter='Sizes/*:Isa/FastGradientTest*:Isa/FoldedBranchTest*:Isa/SparseAdamIsaTest*:Isa/FieldGradientsTest*'
# The graspness network's convolution kernels against OpenCV DNN.
if [ -n "$graspness_test" ]; then
  run "$graspness_test" --gtest_brief=1 --gtest_filter='Isa/UnetRuntimeTest*'
fi
