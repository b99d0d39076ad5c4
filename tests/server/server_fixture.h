// Test support for the server suite: an in-process ngf-server on a loopback port, a client for
// it, and small frames of the sphere scene.
#ifndef NGF_TESTS_SERVER_SERVER_FIXTURE_H_
#define NGF_TESTS_SERVER_SERVER_FIXTURE_H_

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <string>

#include "absl/strings/str_cat.h"
#include "ngf/api/proto_convert.h"
#include "ngf/client/client.h"
#include "ngf/server/server.h"
#include "testing/sphere_scene.h"
#include "testing/test_paths.h"

namespace ngf::server::testing {

inline SE3 SphereView(int k) {
  const double a = k * 2.1 + 0.3;
  return LookAt(Vec3d(0.25 * std::cos(a), 0.25 * std::sin(a), 0.25), Vec3d(0, 0, 0.03));
}

// A scene small enough for a test: the sphere's box, few iterations, a fixed seed.
inline v1::CreateSceneRequest SmallScene(const std::string& id) {
  v1::CreateSceneRequest req;
  req.set_scene_id(id);
  v1::Bounds* b = req.mutable_bounds();
  b->set_min_x(-0.15);
  b->set_min_y(-0.15);
  b->set_min_z(-0.01);
  b->set_max_x(0.15);
  b->set_max_y(0.15);
  b->set_max_z(0.15);
  v1::SceneOptions* o = req.mutable_options();
  o->set_iterations_first(40);
  o->set_iterations(8);
  o->set_rays(400);
  o->set_seed(11);
  o->set_graspness(v1::GRASPNESS_GEOMETRIC);
  return req;
}

inline ServerConfig TestConfig() {
  ServerConfig c;
  c.address = "127.0.0.1:0";
  c.workers = 2;
  c.log_requests = false;
  c.shutdown_grace_s = 2;
  return c;
}

inline std::unique_ptr<client::NgfClient> ClientFor(int port, client::ClientOptions o = {}) {
  o.address = absl::StrCat("127.0.0.1:", port);
  if (o.deadline_s == client::ClientOptions().deadline_s) o.deadline_s = 60;
  auto c = client::NgfClient::Connect(o);
  EXPECT_TRUE(c.ok()) << c.status();
  return *std::move(c);
}

class ServerTest : public ::testing::Test {
 protected:
  void StartServer(ServerConfig config = TestConfig()) {
    auto s = NgfServer::Start(config);
    ASSERT_TRUE(s.ok()) << s.status();
    server_ = *std::move(s);
    client_ = ClientFor(server_->port());
  }
  void SetUp() override { StartServer(); }
  RgbdFrame Frame(int k) const { return sphere_.Render(SphereView(k), 8); }

  ::ngf::testing::SphereScene sphere_;
  std::unique_ptr<NgfServer> server_;
  std::unique_ptr<client::NgfClient> client_;
};

}  // namespace ngf::server::testing

#endif  // NGF_TESTS_SERVER_SERVER_FIXTURE_H_
