#!/usr/bin/env bash
# The per-ISA kernel copies stay apart from the rest of ngf (DESIGN §9, docs/KERNELS.md).
#
# usage: isa_isolation_test.sh <build dir> <binary>…
#
# 1. Every symbol with external linkage that a per-ISA kernel object defines lies in that ISA's namespace (…::avx2::,
#    …::avx512::, …::generic::). A weak or global definition outside it (an inline function or
#    template instantiated there, e.g. from Eigen) could be the one copy the linker keeps for
#    the whole program, and AVX-512 code would then run on an AVX2 CPU (SIGILL).
# 2. In each binary, no function outside the avx2 / avx512 namespaces contains an AVX
#    instruction (VEX/EVEX mnemonics, ymm/zmm/k registers), and no avx2 function uses AVX-512
#    registers: the baseline code runs on any x86-64 CPU. Needs objdump and nm (binutils).
set -euo pipefail
build=$1
shift
fail=0

objects=$(find "$build" -path '*_kernels_*.dir/*' -name '*.o' | sort)
if [ -z "$objects" ]; then
  echo "isa_isolation: no kernel objects under $build"
  exit 1
fi
checked=0
for o in $objects; do
  isa=$(echo "$o" | sed -n 's/.*_kernels_\([a-z0-9]*\)\.dir.*/\1/p')
  bad=$(nm -C --defined-only "$o" | awk -v ns="::${isa}::" '$2 ~ /^[TWwVvuDRB]$/ {
          name = $0; sub(/^[0-9a-f]+ [A-Za-z] /, "", name);
          if (index(name, ns) == 0) print name }')
  if [ -n "$bad" ]; then
    echo "isa_isolation: $o defines symbols outside namespace ::${isa}::"
    echo "$bad" | head -20
    fail=1
  fi
  checked=$((checked + 1))
done
echo "isa_isolation: $checked kernel objects checked"

for bin in "$@"; do
  report=$(objdump -d --no-show-raw-insn -C "$bin" | awk '
    /^[0-9a-f]+ <.*>:$/ { fn = $0; next }
    {
      avx = ($0 ~ /\tv[a-z0-9]+[ \t]/) || ($0 ~ /%[yz]mm|%k[0-7]/)
      avx512 = ($0 ~ /%zmm|%k[0-7]|%[xy]mm(1[6-9]|2[0-9]|3[01])/)
      if (avx && fn !~ /::avx2::/ && fn !~ /::avx512::/) leak[fn] = 1
      if (avx512 && fn ~ /::avx2::/) leak512[fn] = 1
      if (avx && fn ~ /::avx2::/) n2[fn] = 1
      if (avx && fn ~ /::avx512::/) n5[fn] = 1
    }
    END {
      for (f in leak) print "LEAK " f
      for (f in leak512) print "LEAK512 " f
      a = 0; b = 0; for (f in n2) a++; for (f in n5) b++
      print "COUNT " a " " b
    }')
  if echo "$report" | grep -q '^LEAK'; then
    echo "isa_isolation: $bin has AVX code outside the kernel namespaces:"
    echo "$report" | grep '^LEAK' | head -20
    fail=1
  fi
  counts=$(echo "$report" | sed -n 's/^COUNT //p')
  echo "isa_isolation: $(basename "$bin"): AVX code only in the kernels ($counts avx2/avx512 functions)"
done
exit $fail
