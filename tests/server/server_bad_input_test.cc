// Bad input for every field: the right gRPC code, a message naming the field, the scene
// unchanged and the server still serving.
#include "ngf/server/server_flags.h"
#include "server_fixture.h"

namespace ngf::server::testing {
namespace {

using ::ngf::api::ToProto;
using ::testing::HasSubstr;

class BadInputTest : public ServerTest {
 protected:
  void SetUp() override {
    ServerConfig c = TestConfig();
    c.max_image_pixels = 640 * 360;
    c.max_receive_bytes = 16 << 20;
    StartServer(c);
    v1::CreateSceneRequest req = SmallScene("s");
    ToProto(Frame(0).intrinsics, req.mutable_intrinsics());
    ASSERT_TRUE(client_->CreateScene(req).ok());
    ASSERT_TRUE(client_->ObserveFrame("s", Frame(0)).ok());
    auto saved = Snapshot();
    ASSERT_TRUE(saved.ok());
    before_ = *saved;
  }
  absl::StatusOr<std::string> Snapshot() {
    v1::SaveSceneRequest save;
    save.set_scene_id("s");
    save.set_return_data(true);
    auto r = client_->SaveScene(save);
    if (!r.ok()) return r.status();
    return r->data();
  }
  v1::ObserveRequest Good() {
    auto r = client::MakeObserveRequest("s", Frame(1));
    EXPECT_TRUE(r.ok());
    return *r;
  }
  // The call failed with `code` naming `field`, and nothing changed.
  void ExpectRefused(const absl::Status& st, absl::StatusCode code, const std::string& field) {
    EXPECT_EQ(st.code(), code) << st;
    EXPECT_THAT(std::string(st.message()), HasSubstr(field));
    auto now = Snapshot();
    ASSERT_TRUE(now.ok()) << now.status();
    EXPECT_TRUE(*now == before_) << "the scene changed after a refused call";
    auto healthy = client_->Healthy();
    ASSERT_TRUE(healthy.ok());
    EXPECT_TRUE(*healthy);
  }
  std::string before_;
};

TEST_F(BadInputTest, ObserveFields) {
  v1::ObserveRequest r = Good();
  r.set_scene_id("nope");
  ExpectRefused(client_->Observe(r).status(), absl::StatusCode::kNotFound, "nope");

  r = Good();
  r.clear_intrinsics();
  ExpectRefused(client_->Observe(r).status(), absl::StatusCode::kInvalidArgument,
                "observe.intrinsics");
  r = Good();
  r.mutable_intrinsics()->set_fx(-3);
  ExpectRefused(client_->Observe(r).status(), absl::StatusCode::kInvalidArgument,
                "observe.intrinsics");
  r = Good();
  r.mutable_intrinsics()->set_width(1280);
  r.mutable_intrinsics()->set_height(720);
  ExpectRefused(client_->Observe(r).status(), absl::StatusCode::kResourceExhausted,
                "observe.intrinsics");

  r = Good();
  r.mutable_t_w_c()->set_matrix(3, std::nan(""));
  ExpectRefused(client_->Observe(r).status(), absl::StatusCode::kInvalidArgument, "observe.T_W_C");
  r = Good();
  r.mutable_t_w_c()->set_matrix(0, 2.0);  // scaled: not rigid
  ExpectRefused(client_->Observe(r).status(), absl::StatusCode::kInvalidArgument, "observe.T_W_C");
  r = Good();
  r.mutable_t_w_c()->mutable_matrix()->RemoveLast();
  ExpectRefused(client_->Observe(r).status(), absl::StatusCode::kInvalidArgument, "observe.T_W_C");

  r = Good();
  r.mutable_depth()->mutable_data()->resize(r.depth().data().size() - 2);
  ExpectRefused(client_->Observe(r).status(), absl::StatusCode::kInvalidArgument, "observe.depth");
  r = Good();
  r.mutable_depth()->set_width(r.depth().width() - 1);
  ExpectRefused(client_->Observe(r).status(), absl::StatusCode::kInvalidArgument, "observe.depth");
  r = Good();
  r.mutable_depth()->set_encoding(static_cast<v1::DepthEncoding>(7));
  ExpectRefused(client_->Observe(r).status(), absl::StatusCode::kInvalidArgument,
                "observe.depth: encoding 7");
  r = Good();
  r.mutable_depth()->set_encoding(v1::DEPTH_PNG16);  // raw bytes labelled PNG
  ExpectRefused(client_->Observe(r).status(), absl::StatusCode::kInvalidArgument, "observe.depth");
  r = Good();
  r.mutable_depth()->set_depth_scale_m(-1);
  ExpectRefused(client_->Observe(r).status(), absl::StatusCode::kInvalidArgument, "depth_scale_m");

  auto png = client::MakeObserveRequest("s", Frame(1), client::DepthWire::kPng16);
  ASSERT_TRUE(png.ok());
  r = *png;
  (*r.mutable_depth()->mutable_data())[40] ^= 0x5A;  // corrupt PNG
  (*r.mutable_depth()->mutable_data())[41] ^= 0x5A;
  ExpectRefused(client_->Observe(r).status(), absl::StatusCode::kInvalidArgument, "observe.depth");
  r = *png;
  r.mutable_color()->mutable_data()->resize(30);  // truncated colour PNG
  ExpectRefused(client_->Observe(r).status(), absl::StatusCode::kInvalidArgument, "observe.color");
  r = Good();
  r.mutable_color()->set_encoding(v1::COLOR_JPEG);  // raw bytes labelled JPEG
  ExpectRefused(client_->Observe(r).status(), absl::StatusCode::kInvalidArgument, "observe.color");
  r = Good();
  r.mutable_color()->mutable_data()->resize(11);
  ExpectRefused(client_->Observe(r).status(), absl::StatusCode::kInvalidArgument, "observe.color");

  // Over the 16 MiB receive limit: refused by gRPC before the handler runs.
  r = Good();
  r.mutable_color()->mutable_data()->resize(17 << 20);
  EXPECT_EQ(client_->Observe(r).status().code(), absl::StatusCode::kResourceExhausted);
  ExpectRefused(absl::ResourceExhaustedError("observe"), absl::StatusCode::kResourceExhausted,
                "observe");
}

TEST_F(BadInputTest, ObserveStreamChunks) {
  v1::ObserveRequest r = Good();
  // No header in the first chunk.
  v1::ObserveRequest no_header = r;
  no_header.clear_intrinsics();
  ExpectRefused(client_->ObserveStream(no_header, 4096).status(),
                absl::StatusCode::kInvalidArgument, "observe.intrinsics");
  r.mutable_depth()->mutable_data()->append("xx");
  ExpectRefused(client_->ObserveStream(r, 4096).status(), absl::StatusCode::kInvalidArgument,
                "observe.depth");
}

TEST_F(BadInputTest, SceneLifecycleFields) {
  v1::CreateSceneRequest c = SmallScene("../escape");
  ExpectRefused(client_->CreateScene(c).status(), absl::StatusCode::kInvalidArgument,
                "create_scene.scene_id");
  c = SmallScene("s");
  ExpectRefused(client_->CreateScene(c).status(), absl::StatusCode::kAlreadyExists, "'s'");
  c = SmallScene("t");
  c.mutable_bounds()->set_max_x(-1);
  ExpectRefused(client_->CreateScene(c).status(), absl::StatusCode::kInvalidArgument,
                "create_scene.bounds");
  c = SmallScene("t");
  c.mutable_options()->set_mesh_voxel_m(1);
  ExpectRefused(client_->CreateScene(c).status(), absl::StatusCode::kInvalidArgument,
                "mesh_voxel_m");
  c = SmallScene("t");
  c.mutable_options()->set_graspness(static_cast<v1::GraspnessSource>(9));
  ExpectRefused(client_->CreateScene(c).status(), absl::StatusCode::kInvalidArgument, "graspness");

  v1::LoadSceneRequest load;
  load.set_scene_id("t");
  load.set_data(before_.substr(0, before_.size() / 2));
  load.set_graspness(v1::GRASPNESS_GEOMETRIC);
  ExpectRefused(client_->LoadScene(load).status(), absl::StatusCode::kInvalidArgument,
                "load_scene.data");
  load.set_data(before_);
  load.set_graspness(v1::GRASPNESS_ONNX);  // the saved scene's model is the geometric one
  ExpectRefused(client_->LoadScene(load).status(), absl::StatusCode::kInvalidArgument,
                "load_scene.data");
  load.set_state_file("s");
  ExpectRefused(client_->LoadScene(load).status(), absl::StatusCode::kFailedPrecondition,
                "state-dir");
  ExpectRefused(client_->GetScene("../s").status(), absl::StatusCode::kNotFound, "../s");
}

TEST_F(BadInputTest, PlanNextFields) {
  v1::PlanNextRequest p;
  p.set_scene_id("s");
  ToProto(SphereView(2), p.mutable_list()->add_t_w_c());
  ToProto(SphereView(3), p.mutable_list()->add_t_w_c());
  p.mutable_list()->mutable_t_w_c(1)->set_matrix(5, 3.0);
  ExpectRefused(client_->PlanNext(p).status(), absl::StatusCode::kInvalidArgument,
                "plan_next.list.T_W_C[1]");
  p.mutable_list()->mutable_t_w_c(1)->set_matrix(5, 1.0);
  v1::PlanNextRequest q = p;
  q.set_policy(static_cast<v1::Policy>(99));
  ExpectRefused(client_->PlanNext(q).status(), absl::StatusCode::kInvalidArgument,
                "plan_next.policy");
  q = p;
  q.mutable_options()->set_downsample(500);
  ExpectRefused(client_->PlanNext(q).status(), absl::StatusCode::kInvalidArgument,
                "plan_next.options");
  q = p;
  q.mutable_options()->set_render(static_cast<v1::PlanRender>(42));
  ExpectRefused(client_->PlanNext(q).status(), absl::StatusCode::kInvalidArgument,
                "plan_next.options.render");
  q = p;
  q.mutable_options()->set_budget_ms(-1);
  ExpectRefused(client_->PlanNext(q).status(), absl::StatusCode::kInvalidArgument, "budget_ms");
  q = p;
  q.clear_list();
  ExpectRefused(client_->PlanNext(q).status(), absl::StatusCode::kInvalidArgument,
                "plan_next.candidates");
  q = p;
  q.mutable_ring()->set_current_view(256);
  ExpectRefused(client_->PlanNext(q).status(), absl::StatusCode::kInvalidArgument,
                "plan_next.ring.current_view");
  q = p;
  q.mutable_cap()->set_count(5);
  ExpectRefused(client_->PlanNext(q).status(), absl::StatusCode::kInvalidArgument,
                "plan_next.cap.current_T_W_C");
  q = p;
  q.mutable_intrinsics()->set_width(0);
  ExpectRefused(client_->PlanNext(q).status(), absl::StatusCode::kInvalidArgument,
                "plan_next.intrinsics");
}

TEST_F(BadInputTest, DetectRenderExportFields) {
  v1::DetectRequest d;
  d.set_scene_id("s");
  d.mutable_options()->set_graspness_threshold(2);
  ExpectRefused(client_->Detect(d).status(), absl::StatusCode::kInvalidArgument, "detect.options");
  d = v1::DetectRequest();
  d.set_scene_id("s");
  d.set_frame(v1::GRASP_FRAME_CAMERA);
  ExpectRefused(client_->Detect(d).status(), absl::StatusCode::kInvalidArgument, "detect.T_W_C");

  v1::RenderViewRequest r;
  r.set_scene_id("s");
  ExpectRefused(client_->RenderView(r).status(), absl::StatusCode::kInvalidArgument,
                "render_view.T_W_C");
  ToProto(SphereView(1), r.mutable_t_w_c());
  r.set_downsample(99);
  ExpectRefused(client_->RenderView(r).status(), absl::StatusCode::kInvalidArgument,
                "render_view.downsample");

  v1::ExportMeshRequest e;
  e.set_scene_id("s");
  e.set_coloring(static_cast<v1::MeshColoring>(5));
  ExpectRefused(client_->ExportMesh(e).status(), absl::StatusCode::kInvalidArgument,
                "export_mesh.coloring");

  // Before the first Observe: FAILED_PRECONDITION.
  ASSERT_TRUE(client_->CreateScene(SmallScene("empty")).ok());
  d = v1::DetectRequest();
  d.set_scene_id("empty");
  EXPECT_EQ(client_->Detect(d).status().code(), absl::StatusCode::kFailedPrecondition);
  e.set_scene_id("empty");
  e.set_coloring(v1::MESH_COLORING_GRASPNESS);
  EXPECT_EQ(client_->ExportMesh(e).status().code(), absl::StatusCode::kFailedPrecondition);
}

TEST(ServerLimitsTest, SceneLimitAndPerSceneBytes) {
  ServerConfig c = TestConfig();
  c.max_scenes = 1;
  auto server = NgfServer::Start(c);
  ASSERT_TRUE(server.ok());
  auto client = ClientFor((*server)->port());
  ASSERT_TRUE(client->CreateScene(SmallScene("a")).ok());
  auto b = client->CreateScene(SmallScene("b"));
  EXPECT_EQ(b.status().code(), absl::StatusCode::kResourceExhausted);
  EXPECT_THAT(std::string(b.status().message()), HasSubstr("max-scenes"));

  c.max_scenes = 4;
  c.max_scene_bytes = 1 << 20;  // smaller than any field
  auto tight = NgfServer::Start(c);
  ASSERT_TRUE(tight.ok());
  auto tc = ClientFor((*tight)->port());
  auto big = tc->CreateScene(SmallScene("a"));
  EXPECT_EQ(big.status().code(), absl::StatusCode::kResourceExhausted);
  EXPECT_THAT(std::string(big.status().message()), HasSubstr("max-scene-bytes"));
  // A saved state of that scene (small: its planes are still their seed) is refused by the tight
  // server before the field is allocated.
  v1::SaveSceneRequest save;
  save.set_scene_id("a");
  save.set_return_data(true);
  auto saved = client->SaveScene(save);
  ASSERT_TRUE(saved.ok()) << saved.status();
  EXPECT_LT(saved->data().size(), size_t{1} << 20);
  v1::LoadSceneRequest load;
  load.set_scene_id("a");
  load.set_data(saved->data());
  load.set_graspness(v1::GRASPNESS_GEOMETRIC);  // SmallScene's
  auto loaded = tc->LoadScene(load);
  EXPECT_EQ(loaded.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(std::string(loaded.status().message()), HasSubstr("over the limit of"));
}

TEST(ServerConfigTest, FlagsAreCheckedAndNamed) {
  EXPECT_TRUE(ParseServerFlags({"--address", "127.0.0.1:0", "--workers=3"}).ok());
  auto bad = ParseServerFlags({"--workers", "zero"});
  EXPECT_THAT(std::string(bad.status().message()), HasSubstr("--workers"));
  bad = ParseServerFlags({"--workers", "0"});
  EXPECT_THAT(std::string(bad.status().message()), HasSubstr("workers"));
  bad = ParseServerFlags({"--max-receive-bytes", "1000"});
  EXPECT_THAT(std::string(bad.status().message()), HasSubstr("max_receive_bytes"));
  bad = ParseServerFlags({"--tls-cert", "a.pem"});
  EXPECT_THAT(std::string(bad.status().message()), HasSubstr("tls"));
  bad = ParseServerFlags({"--frobnicate", "1"});
  EXPECT_THAT(std::string(bad.status().message()), HasSubstr("--frobnicate"));
  bad = ParseServerFlags({"--token-file", "/nonexistent/token"});
  EXPECT_THAT(std::string(bad.status().message()), HasSubstr("/nonexistent/token"));
  bad = ParseServerFlags({"--state-dir"});
  EXPECT_THAT(std::string(bad.status().message()), HasSubstr("needs a value"));
}

}  // namespace
}  // namespace ngf::server::testing
