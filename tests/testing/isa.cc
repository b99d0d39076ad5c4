#include "testing/isa.h"

namespace ngf::testing {

void IsaTest::SetUp() {
  saved_ = ActiveIsa();
  const absl::Status s = SetActiveIsa(GetParam());
  ASSERT_TRUE(s.ok()) << s;
}

void IsaTest::TearDown() { (void)SetActiveIsa(saved_); }

std::string IsaParamName(const ::testing::TestParamInfo<Isa>& info) { return IsaName(info.param); }

}  // namespace ngf::testing
