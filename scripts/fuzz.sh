#!/usr/bin/env bash
# Builds the libFuzzer targets (fuzz/) with clang-14 + AddressSanitizer + UBSan in ./build-fuzz
# and runs each for a while on its seed corpus. A crash, a sanitizer report, a leak, a timeout or
# an out-of-memory stops the script with the reproducer under build-fuzz/artifacts/<target>/.
#
# Usage: scripts/fuzz.sh [seconds per target, default 60] [target ...]
#   targets: ply obj sdf npy json xml png graspnet scene_state label_cache episode_csv request flags
#            (default: all)
#   NGF_FUZZ_JOBS=N runs N targets at once (default: the number of cores).
# The corpus grows in build-fuzz/corpus/<target>/ and is kept between runs (seeds are rewritten
# by ngf_fuzz_seeds each time). Reproduce a finding with build-fuzz/fuzz/<target>_fuzzer <file>.
set -euo pipefail
cd "$(dirname "$0")/.."

seconds="${1:-60}"
shift || true
all_targets=(ply obj sdf npy json xml png graspnet scene_state label_cache episode_csv request flags)
# Run only when named: onnx feeds OpenCV DNN's ONNX importer, which allocates what a corrupt file
# declares (a mutated shape constant asks it for 8 GB within seconds; docs/HARDENING.md), so
# it cannot gate CI on ngf's own code.
extra_targets=(onnx)
targets=("$@")
if [[ ${#targets[@]} -eq 0 ]]; then targets=("${all_targets[@]}"); fi
for t in "${targets[@]}"; do
  if [[ ! " ${all_targets[*]} ${extra_targets[*]} " =~ " ${t} " ]]; then
    echo "fuzz.sh: unknown target '${t}' (targets: ${all_targets[*]} ${extra_targets[*]})" >&2
    exit 2
  fi
done
if ! [[ "${seconds}" =~ ^[0-9]+$ ]] || [[ "${seconds}" -lt 1 ]]; then
  echo "fuzz.sh: seconds must be a positive integer, got '${seconds}'" >&2
  exit 2
fi
command -v clang++-14 >/dev/null || {
  echo "fuzz.sh: clang++-14 not found (scripts/setup.sh installs clang-14 and libclang-rt-14-dev)" >&2
  exit 2
}

CC=clang-14 CXX=clang++-14 cmake -S . -B build-fuzz -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DNGF_BUILD_FUZZ=ON -DNGF_BUILD_TESTS=OFF -DNGF_BUILD_BENCH=OFF >/dev/null
cmake --build build-fuzz -j "$(nproc)" --target ngf_fuzzers

seeds=build-fuzz/seeds
rm -rf "${seeds}"
build-fuzz/fuzz/ngf_fuzz_seeds "${seeds}"

export ASAN_OPTIONS="detect_leaks=1:abort_on_error=1:allocator_may_return_null=1"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1"
jobs="${NGF_FUZZ_JOBS:-$(nproc)}"
logs=build-fuzz/logs
mkdir -p "${logs}"

run_one() {
  local t="$1"
  local corpus="build-fuzz/corpus/${t}" artifacts="build-fuzz/artifacts/${t}"
  mkdir -p "${corpus}" "${artifacts}"
  # -max_len: big enough for the scene-state seeds (~470 KB); -rss_limit_mb: a reader
  # that allocates from an unchecked count is a finding; -timeout: so is one that hangs.
  if build-fuzz/fuzz/"${t}"_fuzzer "${corpus}" "${seeds}/${t}" -max_total_time="${seconds}" \
    -max_len=1048576 -rss_limit_mb=2048 -malloc_limit_mb=2048 -timeout=10 \
    -print_final_stats=1 -artifact_prefix="${artifacts}/" >"${logs}/${t}.log" 2>&1; then
    echo "fuzz.sh: ${t}: $(grep -E '^stat::number_of_executed_units' "${logs}/${t}.log" |
      awk '{print $2}') inputs in ${seconds} s, corpus $(ls "${corpus}" | wc -l) files, no finding"
  else
    echo "fuzz.sh: ${t}: FINDING (log ${logs}/${t}.log, reproducer in ${artifacts}/)" >&2
    tail -n 40 "${logs}/${t}.log" >&2
    return 1
  fi
}

status=0
pids=()
names=()
for t in "${targets[@]}"; do
  run_one "${t}" &
  pids+=($!)
  names+=("${t}")
  if [[ ${#pids[@]} -ge ${jobs} ]]; then
    wait "${pids[0]}" || status=1
    pids=("${pids[@]:1}")
    names=("${names[@]:1}")
  fi
done
for p in "${pids[@]}"; do wait "${p}" || status=1; done
exit "${status}"
