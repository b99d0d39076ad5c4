// Choosing a per-ISA kernel table at run time (ngf/core/cpu.h). A module's kernel sources
// define `const T name` in namespace <module>::generic, ::avx2 and ::avx512 (those compiled into
// the build: NGF_KERNELS_AVX2 / NGF_KERNELS_AVX512); its dispatch source declares them with
// NGF_DECLARE_KERNEL_TABLE and returns NGF_ACTIVE_KERNEL_TABLE(name). Not for kernel sources.
#ifndef NGF_SRC_CORE_KERNEL_DISPATCH_H_
#define NGF_SRC_CORE_KERNEL_DISPATCH_H_

#include "ngf/core/cpu.h"

#ifdef NGF_KERNELS_AVX2
#define NGF_KERNEL_TABLE_AVX2(name) (&avx2::name)
#else
#define NGF_KERNEL_TABLE_AVX2(name) static_cast<decltype(&generic::name)>(nullptr)
#endif
#ifdef NGF_KERNELS_AVX512
#define NGF_KERNEL_TABLE_AVX512(name) (&avx512::name)
#else
#define NGF_KERNEL_TABLE_AVX512(name) static_cast<decltype(&generic::name)>(nullptr)
#endif

// Declares the per-ISA tables `name` of type `Type` in the current namespace's generic, avx2 and
// avx512 sub-namespaces (declared even when not compiled; only compiled ones are referenced).
#define NGF_DECLARE_KERNEL_TABLE(Type, name) \
  namespace generic {                        \
  extern const Type name;                    \
  }                                          \
  namespace avx2 {                           \
  extern const Type name;                    \
  }                                          \
  namespace avx512 {                         \
  extern const Type name;                    \
  }

// The table of the active ISA.
#define NGF_ACTIVE_KERNEL_TABLE(name)                                  \
  (::ngf::internal::PickKernelTable(::ngf::ActiveIsa(), generic::name, \
                                    NGF_KERNEL_TABLE_AVX2(name), NGF_KERNEL_TABLE_AVX512(name)))

namespace ngf::internal {

// The table for `isa` (SetActiveIsa only admits runnable, hence compiled, ISAs; a missing one
// falls back to the next lower).
template <typename T>
const T& PickKernelTable(Isa isa, const T& generic, const T* avx2, const T* avx512) {
  if (isa == Isa::kAvx512 && avx512 != nullptr) return *avx512;
  if (isa != Isa::kGeneric && avx2 != nullptr) return *avx2;
  return generic;
}

}  // namespace ngf::internal

#endif  // NGF_SRC_CORE_KERNEL_DISPATCH_H_
