// Every RPC of ngf.v1.Ngf end to end over loopback: a real server, the real client.
#include <thread>

#include "ngf/io/ply.h"
#include "server_fixture.h"

namespace ngf::server::testing {
namespace {

using ::ngf::api::ToProto;

TEST_F(ServerTest, HealthServesTheServerAndTheService) {
  auto all = client_->Healthy("");
  ASSERT_TRUE(all.ok()) << all.status();
  EXPECT_TRUE(*all);
  auto ngf = client_->Healthy("ngf.v1.Ngf");
  ASSERT_TRUE(ngf.ok()) << ngf.status();
  EXPECT_TRUE(*ngf);
  EXPECT_EQ(client_->Healthy("no.such.Service").status().code(), absl::StatusCode::kNotFound);
}

TEST_F(ServerTest, CreateObservePlanDetectExportRenderSaveLoadDelete) {
  v1::CreateSceneRequest create = SmallScene("table");
  ToProto(Frame(0).intrinsics, create.mutable_intrinsics());
  auto info = client_->CreateScene(create);
  ASSERT_TRUE(info.ok()) << info.status();
  EXPECT_EQ(info->scene_id(), "table");
  EXPECT_EQ(info->num_views(), 0u);
  EXPECT_EQ(info->graspness_model(), "geometric");

  // Observe: unary (raw Z16) and PNG.
  auto o1 = client_->ObserveFrame("table", Frame(0));
  ASSERT_TRUE(o1.ok()) << o1.status();
  EXPECT_EQ(o1->scene().num_views(), 1u);
  EXPECT_GT(o1->scene().mesh_triangles(), 100u);
  EXPECT_GT(o1->timings().mapping_ms(), 0);
  auto o2 = client_->ObserveFrame("table", Frame(1), client::DepthWire::kPng16);
  ASSERT_TRUE(o2.ok()) << o2.status();
  EXPECT_EQ(o2->scene().num_views(), 2u);

  // PlanNext over an explicit list and over the cap generator.
  v1::PlanNextRequest plan;
  plan.set_scene_id("table");
  for (int k = 2; k < 6; ++k) ToProto(SphereView(k), plan.mutable_list()->add_t_w_c());
  auto p = client_->PlanNext(plan);
  ASSERT_TRUE(p.ok()) << p.status();
  ASSERT_EQ(p->candidates_size(), 4);
  EXPECT_GE(p->choice(), 0);
  EXPECT_LT(p->choice(), 4);
  EXPECT_TRUE(p->candidates(p->choice()).has_gain());
  EXPECT_EQ(p->scene_version(), 2u);
  v1::PlanNextRequest cap;
  cap.set_scene_id("table");
  ToProto(SphereView(1), cap.mutable_cap()->mutable_current_t_w_c());
  cap.mutable_cap()->set_center_z(0.03);
  cap.mutable_cap()->set_count(6);
  cap.set_policy(v1::POLICY_CLOSE_LOOP);
  auto pc = client_->PlanNext(cap);
  ASSERT_TRUE(pc.ok()) << pc.status();
  EXPECT_GT(pc->candidates_size(), 0);

  // Detect, in the table and the camera frame.
  v1::DetectRequest detect;
  detect.set_scene_id("table");
  auto d = client_->Detect(detect);
  ASSERT_TRUE(d.ok()) << d.status();
  detect.set_frame(v1::GRASP_FRAME_CAMERA);
  ToProto(SphereView(0), detect.mutable_t_w_c());
  auto dc = client_->Detect(detect);
  ASSERT_TRUE(dc.ok()) << dc.status();
  ASSERT_EQ(d->grasps_size(), dc->grasps_size());
  if (d->grasps_size() > 0) {
    const SE3 T_C_W = SphereView(0).inverse();
    const auto& g = d->grasps(0);
    const Vec3d t_C = T_C_W * Vec3d(g.translation(0), g.translation(1), g.translation(2));
    for (int i = 0; i < 3; ++i) EXPECT_NEAR(dc->grasps(0).translation(i), t_C[i], 1e-5);
    for (int i = 1; i < d->grasps_size(); ++i) {
      EXPECT_GE(d->grasps(i - 1).score(), d->grasps(i).score());
    }
  }

  // ExportMesh parses as PLY with the counts it reports.
  v1::ExportMeshRequest em;
  em.set_scene_id("table");
  auto mesh = client_->ExportMesh(em);
  ASSERT_TRUE(mesh.ok()) << mesh.status();
  auto parsed = io::ParsePly(mesh->ply(), "export");
  ASSERT_TRUE(parsed.ok()) << parsed.status();
  EXPECT_EQ(parsed->vertices.size(), mesh->vertices());
  EXPECT_EQ(parsed->faces.size(), mesh->triangles());
  EXPECT_EQ(mesh->triangles(), o2->scene().mesh_triangles());

  // RenderView at 1/2 of the scene's default camera.
  v1::RenderViewRequest rv;
  rv.set_scene_id("table");
  ToProto(SphereView(0), rv.mutable_t_w_c());
  rv.set_downsample(2);
  auto r = client_->RenderView(rv);
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_EQ(r->depth().width(), Frame(0).intrinsics.width / 2);
  EXPECT_EQ(r->depth().data().size(), size_t{r->depth().width()} * r->depth().height() * 4);
  EXPECT_EQ(r->color().data().size(), size_t{r->color().width()} * r->color().height() * 3);
  int valid = 0;
  for (size_t i = 0; i < r->depth().data().size() / 4; ++i) {
    float z;
    std::memcpy(&z, r->depth().data().data() + 4 * i, 4);
    valid += z > 0.1f && z < 0.6f;
  }
  EXPECT_GT(valid, 100);

  // SaveScene with the bytes, LoadScene under a new id: the same state.
  v1::SaveSceneRequest save;
  save.set_scene_id("table");
  save.set_return_data(true);
  auto saved = client_->SaveScene(save);
  ASSERT_TRUE(saved.ok()) << saved.status();
  EXPECT_EQ(saved->bytes(), saved->data().size());
  v1::LoadSceneRequest load;
  load.set_scene_id("copy");
  load.set_data(saved->data());
  load.set_graspness(v1::GRASPNESS_GEOMETRIC);
  auto copy = client_->LoadScene(load);
  ASSERT_TRUE(copy.ok()) << copy.status();
  EXPECT_EQ(copy->num_views(), 2u);
  EXPECT_EQ(copy->mesh_triangles(), o2->scene().mesh_triangles());
  save.set_scene_id("copy");
  auto resaved = client_->SaveScene(save);
  ASSERT_TRUE(resaved.ok());
  EXPECT_TRUE(resaved->data() == saved->data());

  // SaveScene to disk needs a state dir.
  save.set_return_data(false);
  EXPECT_EQ(client_->SaveScene(save).status().code(), absl::StatusCode::kFailedPrecondition);

  auto list = client_->ListScenes();
  ASSERT_TRUE(list.ok());
  ASSERT_EQ(list->scenes_size(), 2);
  EXPECT_EQ(list->scenes(0).scene_id(), "copy");
  EXPECT_EQ(list->scenes(1).scene_id(), "table");

  ASSERT_TRUE(client_->DeleteScene("copy").ok());
  EXPECT_EQ(client_->GetScene("copy").status().code(), absl::StatusCode::kNotFound);
  EXPECT_EQ(client_->DeleteScene("copy").code(), absl::StatusCode::kNotFound);

  auto stats = client_->GetServerStats();
  ASSERT_TRUE(stats.ok());
  EXPECT_EQ(stats->scenes(), 1u);
  bool saw_observe = false;
  for (const auto& m : stats->rpcs()) {
    if (m.method() == "Observe") {
      saw_observe = true;
      EXPECT_EQ(m.calls(), 2u);
      EXPECT_GT(m.p50_ms(), 0);
      EXPECT_GE(m.max_ms(), m.p99_ms());
    }
  }
  EXPECT_TRUE(saw_observe);
}

TEST_F(ServerTest, StreamedObserveEqualsUnaryObserve) {
  ASSERT_TRUE(client_->CreateScene(SmallScene("unary")).ok());
  ASSERT_TRUE(client_->CreateScene(SmallScene("stream")).ok());
  auto req = client::MakeObserveRequest("unary", Frame(0));
  ASSERT_TRUE(req.ok());
  ASSERT_TRUE(client_->Observe(*req).ok());
  req->set_scene_id("stream");
  auto streamed = client_->ObserveStream(*req, 4096);  // many chunks
  ASSERT_TRUE(streamed.ok()) << streamed.status();
  EXPECT_EQ(streamed->scene().num_views(), 1u);
  v1::SaveSceneRequest save;
  save.set_return_data(true);
  save.set_scene_id("unary");
  auto a = client_->SaveScene(save);
  save.set_scene_id("stream");
  auto b = client_->SaveScene(save);
  ASSERT_TRUE(a.ok() && b.ok());
  EXPECT_TRUE(a->data() == b->data()) << "the streamed frame trained a different field";
}

TEST_F(ServerTest, GeneratedIdsAndRingCandidates) {
  v1::CreateSceneRequest req = SmallScene("");
  auto a = client_->CreateScene(req);
  auto b = client_->CreateScene(req);
  ASSERT_TRUE(a.ok() && b.ok());
  EXPECT_NE(a->scene_id(), b->scene_id());
  ASSERT_TRUE(client_->ObserveFrame(a->scene_id(), Frame(0)).ok());
  v1::PlanNextRequest plan;
  plan.set_scene_id(a->scene_id());
  ToProto(Frame(0).intrinsics, plan.mutable_intrinsics());
  plan.mutable_ring()->set_current_view(0);
  plan.set_policy(v1::POLICY_RANDOM);
  auto p = client_->PlanNext(plan);
  ASSERT_TRUE(p.ok()) << p.status();
  EXPECT_GT(p->candidates_size(), 0);
  for (const auto& c : p->candidates()) EXPECT_GT(c.view_index(), 0);
}

TEST_F(ServerTest, ManyClientsAndScenesAtOnceWithObserveRacingPlanNext) {
  constexpr int kScenes = 3;
  for (int s = 0; s < kScenes; ++s) {
    v1::CreateSceneRequest req = SmallScene(absl::StrCat("s", s));
    ToProto(Frame(0).intrinsics, req.mutable_intrinsics());
    ASSERT_TRUE(client_->CreateScene(req).ok());
    ASSERT_TRUE(client_->ObserveFrame(absl::StrCat("s", s), Frame(0)).ok());
  }
  std::atomic<int> failures{0};
  std::vector<std::thread> threads;
  for (int s = 0; s < kScenes; ++s) {
    threads.emplace_back([&, s] {  // a writer per scene
      auto c = ClientFor(server_->port());
      for (int k = 1; k < 3; ++k) {
        if (!c->ObserveFrame(absl::StrCat("s", s), Frame(k)).ok()) ++failures;
      }
    });
    threads.emplace_back([&, s] {  // a reader racing it
      auto c = ClientFor(server_->port());
      v1::PlanNextRequest plan;
      plan.set_scene_id(absl::StrCat("s", s));
      for (int k = 3; k < 5; ++k) ToProto(SphereView(k), plan.mutable_list()->add_t_w_c());
      uint64_t last = 0;
      for (int i = 0; i < 3; ++i) {
        auto p = c->PlanNext(plan);
        if (!p.ok() || p->scene_version() < last || p->scene_version() > 3) ++failures;
        if (p.ok()) last = p->scene_version();
      }
    });
  }
  for (auto& t : threads) t.join();
  EXPECT_EQ(failures, 0);
  for (int s = 0; s < kScenes; ++s) {
    auto info = client_->GetScene(absl::StrCat("s", s));
    ASSERT_TRUE(info.ok());
    EXPECT_EQ(info->num_views(), 3u);
  }
}

TEST_F(ServerTest, DeadlineWhileTheSceneIsBusyChangesNothing) {
  v1::CreateSceneRequest req = SmallScene("busy");
  req.mutable_options()->set_iterations(1500);  // the second Observe holds the lock for a while
  ASSERT_TRUE(client_->CreateScene(req).ok());
  ASSERT_TRUE(client_->ObserveFrame("busy", Frame(0)).ok());
  std::thread writer([&] { EXPECT_TRUE(client_->ObserveFrame("busy", Frame(1)).ok()); });
  std::this_thread::sleep_for(std::chrono::milliseconds(30));
  client::ClientOptions quick;
  quick.deadline_s = 0.005;
  quick.max_attempts = 1;
  auto c = ClientFor(server_->port(), quick);
  v1::PlanNextRequest plan;
  plan.set_scene_id("busy");
  ToProto(Frame(0).intrinsics, plan.mutable_intrinsics());
  ToProto(SphereView(3), plan.mutable_list()->add_t_w_c());
  auto p = c->PlanNext(plan);
  EXPECT_EQ(p.status().code(), absl::StatusCode::kDeadlineExceeded) << p.status();
  writer.join();
  auto info = client_->GetScene("busy");
  ASSERT_TRUE(info.ok());
  EXPECT_EQ(info->num_views(), 2u);
}

TEST_F(ServerTest, BudgetEndsPlanNextEarlyWithTheBestSoFar) {
  v1::CreateSceneRequest req = SmallScene("budget");
  ToProto(Frame(0).intrinsics, req.mutable_intrinsics());
  ASSERT_TRUE(client_->CreateScene(req).ok());
  ASSERT_TRUE(client_->ObserveFrame("budget", Frame(0)).ok());
  v1::PlanNextRequest plan;
  plan.set_scene_id("budget");
  for (int k = 1; k < 9; ++k) ToProto(SphereView(k), plan.mutable_list()->add_t_w_c());
  auto full = client_->PlanNext(plan);
  ASSERT_TRUE(full.ok()) << full.status();
  EXPECT_FALSE(full->interrupted());
  EXPECT_EQ(full->scored(), 8u);
  plan.mutable_options()->set_budget_ms(0.001);  // passes during the first candidate
  auto part = client_->PlanNext(plan);
  ASSERT_TRUE(part.ok()) << part.status();
  EXPECT_TRUE(part->interrupted());
  EXPECT_EQ(part->scored(), 1u);
  ASSERT_EQ(part->candidates_size(), 8);
  EXPECT_TRUE(part->candidates(0).has_gain());
  EXPECT_EQ(part->candidates(0).gain(), full->candidates(0).gain());
  for (int i = 1; i < 8; ++i) EXPECT_FALSE(part->candidates(i).has_gain());
  EXPECT_EQ(part->choice(), 0);
}

// options.render reaches the planner: the surface-hit render scores every candidate with gains
// of its own (not the default near-surface render's).
TEST_F(ServerTest, PlanNextTakesTheRenderOption) {
  v1::CreateSceneRequest req = SmallScene("renders");
  ToProto(Frame(0).intrinsics, req.mutable_intrinsics());
  ASSERT_TRUE(client_->CreateScene(req).ok());
  ASSERT_TRUE(client_->ObserveFrame("renders", Frame(0)).ok());
  v1::PlanNextRequest plan;
  plan.set_scene_id("renders");
  for (int k = 1; k < 5; ++k) ToProto(SphereView(k), plan.mutable_list()->add_t_w_c());
  auto near_surface = client_->PlanNext(plan);
  ASSERT_TRUE(near_surface.ok()) << near_surface.status();
  plan.mutable_options()->set_render(v1::PLAN_RENDER_SURFACE);
  auto surface = client_->PlanNext(plan);
  ASSERT_TRUE(surface.ok()) << surface.status();
  ASSERT_EQ(surface->candidates_size(), 4);
  EXPECT_EQ(surface->scored(), 4u);
  EXPECT_GE(surface->choice(), 0);
  int differ = 0;
  for (int i = 0; i < 4; ++i) {
    ASSERT_TRUE(surface->candidates(i).has_gain());
    differ += surface->candidates(i).gain() != near_surface->candidates(i).gain();
  }
  EXPECT_GT(differ, 0);
}

TEST_F(ServerTest, ShutdownRefusesNewCallsAndTheClientRetriesUntilARestart) {
  const int port = server_->port();
  server_->Shutdown();
  EXPECT_EQ(client_->ListScenes().status().code(), absl::StatusCode::kUnavailable);
  server_.reset();  // the port is free again
  client::ClientOptions o;
  o.max_attempts = 3;
  o.initial_backoff_s = 0.05;
  auto c = ClientFor(port, o);
  const auto t0 = std::chrono::steady_clock::now();
  auto refused = c->ListScenes();  // nobody listens: every attempt is UNAVAILABLE
  EXPECT_EQ(refused.status().code(), absl::StatusCode::kUnavailable);
  EXPECT_THAT(std::string(refused.status().message()), ::testing::HasSubstr("after 3 attempts"));
  EXPECT_EQ(c->retries(), 2);
  EXPECT_GE(std::chrono::steady_clock::now() - t0, std::chrono::milliseconds(100));  // backoff
  // A new server on the same port after a while: a patient client gets through.
  std::thread restart([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(300));
    ServerConfig config = TestConfig();
    config.address = absl::StrCat("127.0.0.1:", port);
    auto s = NgfServer::Start(config);
    ASSERT_TRUE(s.ok()) << s.status();
    server_ = *std::move(s);
  });
  o.max_attempts = 20;
  o.initial_backoff_s = 0.05;
  o.max_backoff_s = 0.2;
  auto patient = ClientFor(port, o);
  auto list = patient->ListScenes();
  restart.join();
  EXPECT_TRUE(list.ok()) << list.status();
}

}  // namespace
}  // namespace ngf::server::testing
