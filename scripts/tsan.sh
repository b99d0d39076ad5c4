#!/usr/bin/env bash
# Builds ngf-server and the server test suite (tests/server -> server_test) with GCC's
# ThreadSanitizer and runs the concurrency and lifecycle tests: several clients and scenes at
# once, Observe racing PlanNext on one scene, deadlines on a busy scene, shutdown/restart, two
# servers sharing a state directory, auth. Any TSAN report fails the script (halt_on_error=1).
#
# Usage: scripts/tsan.sh [BUILD_DIR]          (default build-tsan, relative to the repo)
#   NGF_TSAN_FILTER   gtest filter (default: the concurrency and lifecycle tests below)
#   NGF_TSAN_JOBS     build parallelism (default 2: the TSAN build of the engine is heavy)
#   NGF_SHARED_DIR    the shared/ data folder (default ../shared relative to the repo)
#
# Debian's libtbb, libgrpc, libprotobuf and libembree3 are not built with TSAN; the few reports
# that only arise from that (synchronisation TSAN cannot see inside them) are suppressed in
# scripts/tsan.supp, each with its reason. Nothing in ngf's own code is ever suppressed.
# Ends with: RESULT tsan tests=N reports=R seconds=S
set -euo pipefail
cd "$(dirname "$0")/.."
repo="$(pwd)"
start=$(date +%s)

build_dir="${1:-build-tsan}"
jobs="${NGF_TSAN_JOBS:-2}"
export NGF_SHARED_DIR="${NGF_SHARED_DIR:-$(cd "${repo}/.." && pwd)/shared}"
# Two timing tests are left out by default (they fail on their 60 s client deadlines under
# TSAN's slowdown, with no report): ServerRestartTest.KillNineThenRestartRestoresEverySceneExactly
# drives a second, TSAN-instrumented ngf-server process through a dozen Observe / SaveScene calls;
# ServerTest.DeadlineWhileTheSceneIsBusyChangesNothing trains a scene for 3000 iterations per
# Observe. NGF_TSAN_FILTER='ServerTest.*:ServerRestartTest.*' runs them anyway.
filter="${NGF_TSAN_FILTER:-ServerTest.*:ServerRestartTest.*:ServerAuthTest.*:ServerLimitsTest.*:ServerTlsTest.*:-ServerRestartTest.KillNineThenRestartRestoresEverySceneExactly:ServerTest.DeadlineWhileTheSceneIsBusyChangesNothing}"
supp="${repo}/scripts/tsan.supp"

if [[ ! -d "${NGF_SHARED_DIR}" ]]; then
  echo "tsan.sh: NGF_SHARED_DIR=${NGF_SHARED_DIR} is not a directory" >&2
  exit 2
fi

echo "tsan.sh: configuring ${build_dir} (RelWithDebInfo, -fsanitize=thread)"
cmake -S . -B "${build_dir}" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DCMAKE_CXX_FLAGS="-fsanitize=thread -fno-omit-frame-pointer" \
  -DCMAKE_EXE_LINKER_FLAGS=-fsanitize=thread \
  -DCMAKE_SHARED_LINKER_FLAGS=-fsanitize=thread \
  -DNGF_BUILD_BENCH=OFF -DNGF_TEST_FOLDERS=server >/dev/null

echo "tsan.sh: building server_test and ngf-server (-j${jobs})"
cmake --build "${build_dir}" -j "${jobs}" --target server_test ngf-server

test_bin="${build_dir}/tests/server_test"
[[ -x "${test_bin}" ]] || test_bin="$(find "${build_dir}" -name server_test -type f -perm -u+x | head -n1)"
if [[ -z "${test_bin}" || ! -x "${test_bin}" ]]; then
  echo "tsan.sh: server_test not found under ${build_dir}" >&2
  exit 2
fi

logs="${build_dir}/tsan-logs"
rm -rf "${logs}"
mkdir -p "${logs}"
# log_path: every process (the test and any ngf-server it launches) writes its reports to its
# own file, so reports of a child process are counted too, not only what reaches our stderr.
# exitcode=66: a TSAN report is told apart from a failed test. history_size=7 (the largest):
# the older access of a race keeps its stack ("failed to restore the stack" otherwise), so a
# report whose earlier side ran inside a TBB task shows the TBB frames tsan.supp names.
# ignore_noninstrumented_modules=1: interceptors (memcpy, memmove, free, ...) called from the
# uninstrumented Debian libraries record nothing; otherwise every gRPC/protobuf slice copied
# across gRPC's threads is checked byte-range by byte-range against our later reads and each
# (suppressed) match costs a linear scan, which made one RPC take minutes.
export TSAN_OPTIONS="halt_on_error=1 second_deadlock_stack=1 history_size=7 ignore_noninstrumented_modules=1 suppressions=${supp} exitcode=66 log_path=${repo}/${logs}/tsan ${NGF_TSAN_EXTRA_OPTIONS:-}"
# The tests run pinned to one CPU (NGF_TSAN_CPUS, default: the first this process may use):
# oneTBB, Embree and OpenCV then size their pools to 1 and start no worker threads, so the
# engine's parallel_for bodies run on the calling thread and no work is handed over through
# their uninstrumented schedulers (which TSAN would report as races, and whose suppressed
# reports alone made one Observe outlast the client's 60 s deadline). Our own threads (gRPC's,
# the WorkPool, the StateStore writer, the tests' clients) still preempt each other on that CPU;
# TSAN judges happens-before, not timing, so every access they share is still checked.
cpus="${NGF_TSAN_CPUS:-$(taskset -pc $$ 2>/dev/null | sed 's/.*: *//' | cut -d, -f1 | cut -d- -f1)}"
pin=()
if [[ -n "${cpus}" && "${cpus}" != "all" ]] && command -v taskset >/dev/null; then
  pin=(taskset -c "${cpus}")
fi
echo "tsan.sh: running ${pin[*]} ${test_bin} --gtest_filter=${filter}"
echo "tsan.sh: TSAN_OPTIONS=${TSAN_OPTIONS}"
set +e
"${pin[@]}" "${test_bin}" --gtest_filter="${filter}" --gtest_brief=0 2>&1 | tee "${logs}/gtest.log"
status=${PIPESTATUS[0]}
set -e

reports=0
shopt -s nullglob
for f in "${logs}"/tsan.*; do
  n=$(grep -c '^WARNING: ThreadSanitizer' "${f}" || true)
  reports=$((reports + n))
  if [[ "${n}" -gt 0 ]]; then
    echo "tsan.sh: ${n} report(s) in ${f}:" >&2
    cat "${f}" >&2
  fi
done
tests=$(grep -cE '^\[       OK \]' "${logs}/gtest.log" || true)
failed=$(grep -cE '^\[  FAILED  \] [A-Za-z]' "${logs}/gtest.log" || true)
ran=$(sed -nE 's/^\[==========\] ([0-9]+) tests? from .* ran\..*/\1/p' "${logs}/gtest.log" | tail -n1)
seconds=$(( $(date +%s) - start ))

echo "RESULT tsan tests=${ran:-${tests}} reports=${reports} seconds=${seconds}"
if [[ "${reports}" -gt 0 ]]; then
  echo "tsan.sh: ThreadSanitizer reported ${reports} race(s) / error(s)" >&2
  exit 1
fi
if [[ "${status}" -ne 0 || -z "${ran}" ]]; then
  echo "tsan.sh: server_test failed (exit ${status}, ${failed} failed test line(s))" >&2
  exit 1
fi
