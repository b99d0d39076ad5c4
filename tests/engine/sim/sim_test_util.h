// Shared fixtures for the sim tests: one object library per test binary.
#ifndef NGF_TESTS_ENGINE_SIM_SIM_TEST_UTIL_H_
#define NGF_TESTS_ENGINE_SIM_SIM_TEST_UTIL_H_

#include <gtest/gtest.h>

#include <memory>

#include "ngf/sim/object_library.h"
#include "testing/test_paths.h"

namespace ngf::sim {

inline std::shared_ptr<ObjectLibrary> SharedLibrary() {
  static std::shared_ptr<ObjectLibrary> lib = [] {
    auto l = ObjectLibrary::Load(testing::ObjectsDir());
    EXPECT_TRUE(l.ok()) << l.status();
    return l.ok() ? *l : nullptr;
  }();
  return lib;
}

}  // namespace ngf::sim

#endif  // NGF_TESTS_ENGINE_SIM_SIM_TEST_UTIL_H_
