# Kernel ISAs (DESIGN §9, engine/include/ngf/core/cpu.h): the hot kernel sources are compiled
# once per ISA with per-file flags and chosen at run time; everything else is built for the
# baseline of the target architecture.
#
#   NGF_KERNEL_ISAS   the ISAs compiled (x86-64: generic;avx2;avx512; elsewhere: generic)
#   ngf_add_kernels(<target> <sources…>)
#       compiles the sources once per ISA into object libraries added to <target>, each with
#       NGF_ISA_NS=<isa> (the namespace that keeps the copies' symbols apart) and the ISA's
#       flags; they see the engine's include directories and nothing else.

if(CMAKE_SYSTEM_PROCESSOR MATCHES "^(x86_64|AMD64|amd64)$")
  set(NGF_KERNEL_ISAS_DEFAULT "generic;avx2;avx512")
else()
  set(NGF_KERNEL_ISAS_DEFAULT "generic")
endif()
set(NGF_KERNEL_ISAS "${NGF_KERNEL_ISAS_DEFAULT}" CACHE STRING
    "Kernel ISAs to compile (subset of generic;avx2;avx512; generic is always built)")
if(NOT "generic" IN_LIST NGF_KERNEL_ISAS)
  list(PREPEND NGF_KERNEL_ISAS generic)
endif()

# Per-ISA flags. The generic copy uses the build's own flags (baseline x86-64 = SSE2 unless
# NGF_NATIVE or CMAKE_CXX_FLAGS say otherwise). -ffp-contract=off: FMA only where the kernels
# ask for it, so every ISA's results are deterministic.
set(NGF_ISA_FLAGS_generic "")
set(NGF_ISA_FLAGS_avx2 -march=x86-64-v3 -mtune=generic)
set(NGF_ISA_FLAGS_avx512 -march=x86-64-v4 -mtune=generic -mprefer-vector-width=512)

foreach(isa ${NGF_KERNEL_ISAS})
  if(NOT isa MATCHES "^(generic|avx2|avx512)$")
    message(FATAL_ERROR "NGF_KERNEL_ISAS: unknown ISA '${isa}' (choose from generic;avx2;avx512)")
  endif()
  if(NOT isa STREQUAL "generic")
    string(TOUPPER ${isa} ISA)
    add_compile_definitions(NGF_KERNELS_${ISA}=1)
  endif()
endforeach()

function(ngf_add_kernels target)
  foreach(isa ${NGF_KERNEL_ISAS})
    set(lib ${target}_kernels_${isa})
    add_library(${lib} OBJECT ${ARGN})
    target_compile_definitions(${lib} PRIVATE NGF_ISA_NS=${isa})
    target_compile_options(${lib} PRIVATE ${NGF_ISA_FLAGS_${isa}} -ffp-contract=off)
    target_include_directories(${lib} PRIVATE ${NGF_ENGINE_SOURCE_DIR}/src
                                              ${NGF_ENGINE_SOURCE_DIR}/include)
    target_sources(${target} PRIVATE $<TARGET_OBJECTS:${lib}>)
  endforeach()
endfunction()
