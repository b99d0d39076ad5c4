// ngf bench server: ngf-server under load on loopback, beside the same calls in-process.
//
//  1. RPC overhead: PlanNext (16 cap candidates, 1280x720 camera rendered at 1/8) over gRPC and
//     Scene::PlanNext in-process on an identical scene (the same frames mapped in-process),
//     alternated in one run; overhead = RPC p50 / in-process p50 − 1. The same for Observe of a
//     1280x720 RGB-D frame (4.6 MB raw: over gRPC's default 4 MiB receive limit).
//  2. Load: --scenes N scenes × --clients M concurrent clients, each looping Observe and
//     PlanNext on its scene: p50 / p99 latency per call and calls per second.
//  --state-dir DIR: the server snapshots every scene there after each Observe (off the RPC path)
//     and the run reports the snapshots' count, time and size.
//  3. --soak S (≤ 600 s): the load loop for S seconds, scenes recycled every 6 views so memory
//     stays bounded; reports errors, the process's resident memory at the start, at every
//     recycle and at the end, and the slope of the memory over the recycles after the first
//     quarter (MB per recycle: a leak shows as a steady positive slope).
#include <atomic>
#include <fstream>
#include <thread>

#include "absl/strings/str_format.h"
#include "ngf/active/episode.h"
#include "ngf/api/proto_convert.h"
#include "ngf/bench/bench.h"
#include "ngf/client/client.h"
#include "ngf/core/status.h"
#include "ngf/core/timer.h"
#include "ngf/graspness/onnx_model.h"
#include "ngf/server/rpc_stats.h"
#include "ngf/server/server.h"
#include "ngf/sim/perception_space.h"
#include "ngf/sim/rgbd_sensor.h"
#include "ngf/sim/scene_generator.h"

namespace ngf::bench {
namespace {

using server::Quantile;

double ResidentMb() {
  std::ifstream statm("/proc/self/statm");
  long pages = 0, resident = 0;
  statm >> pages >> resident;
  return resident * (sysconf(_SC_PAGESIZE) / 1e6);
}

struct Fixture {
  std::unique_ptr<server::NgfServer> server;
  std::unique_ptr<client::NgfClient> client;
  std::vector<RgbdFrame> frames;  // 1280x720 views of scene 100
  CameraIntrinsics K;
};

absl::StatusOr<Fixture> SetUp(const BenchOptions& options, int views) {
  Fixture f;
  server::ServerConfig c;
  c.address = "127.0.0.1:0";
  c.log_requests = false;
  c.workers = 2;
  c.state_dir = StringFlag(options, "state-dir", "");
  NGF_ASSIGN_OR_RETURN(f.server, server::NgfServer::Start(c));
  client::ClientOptions o;
  o.address = absl::StrCat("127.0.0.1:", f.server->port());
  o.stream_above_bytes = int64_t{1} << 30;  // unary Observe: the receive limit is what is shown
  NGF_ASSIGN_OR_RETURN(f.client, client::NgfClient::Connect(o));
  NGF_ASSIGN_OR_RETURN(auto library, sim::ObjectLibrary::Load(options.objects_dir));
  NGF_ASSIGN_OR_RETURN(const sim::SimScene scene, sim::GenerateScene(*library, 100, 0));
  NGF_ASSIGN_OR_RETURN(auto world, sim::SimWorld::Create(library, scene));
  NGF_ASSIGN_OR_RETURN(const sim::PerceptionSpace space, sim::PerceptionSpace::Create());
  sim::SensorConfig sensor;  // the D435 at 1280x720
  f.K = sensor.intrinsics;
  const sim::RgbdSensor camera(sensor);
  for (int v = 0; v < views; ++v) {
    NGF_ASSIGN_OR_RETURN(RgbdFrame frame, camera.Render(*world, space.pose(v * 3), v));
    frame.label = LabelImage();
    f.frames.push_back(std::move(frame));
  }
  return f;
}

v1::PlanNextRequest PlanRequest(const std::string& id, const SE3& current, int candidates) {
  v1::PlanNextRequest p;
  p.set_scene_id(id);
  api::ToProto(current, p.mutable_cap()->mutable_current_t_w_c());
  p.mutable_cap()->set_center_z(0.02);
  p.mutable_cap()->set_count(static_cast<uint32_t>(candidates));
  return p;
}

absl::Status CreateScene(client::NgfClient& c, const std::string& id, const CameraIntrinsics& K) {
  (void)c.DeleteScene(id);
  v1::CreateSceneRequest req;
  req.set_scene_id(id);
  api::ToProto(K, req.mutable_intrinsics());
  return c.CreateScene(req).status();
}

std::string Ms(double v) { return Fixed(v, 1); }

// Phase 1: the same PlanNext and Observe over gRPC and in-process, alternated.
absl::Status RpcOverhead(Fixture& f, int repeats, int candidates, std::ostream& out) {
  NGF_RETURN_IF_ERROR(CreateScene(*f.client, "overhead", f.K));
  for (int v = 0; v < 3; ++v)
    NGF_RETURN_IF_ERROR(f.client->ObserveFrame("overhead", f.frames[v]).status());
  // The in-process twin: the same frames into the same default scene (mapping is
  // deterministic, so both hold the same field and mesh).
  NGF_ASSIGN_OR_RETURN(std::shared_ptr<const graspness::GraspnessModel> model,
                       graspness::OnnxGraspnessModel::Load(graspness::DefaultGraspnessModelPath()));
  NGF_ASSIGN_OR_RETURN(auto local, scene::Scene::Create(scene::SceneConfig{}, model));
  for (int v = 0; v < 3; ++v) NGF_RETURN_IF_ERROR(local->Observe(f.frames[v]).status());
  const v1::PlanNextRequest req = PlanRequest("overhead", f.frames[2].T_W_C, candidates);
  NGF_ASSIGN_OR_RETURN(const auto cands, planning::CapCandidates(f.frames[2].T_W_C, [&] {
                         planning::CapOptions o;
                         o.center_W = Vec3d(0, 0, 0.02);
                         o.count = candidates;
                         return o;
                       }()));
  std::vector<double> rpc, inproc;
  for (int i = 0; i < repeats; ++i) {
    Timer a;
    NGF_ASSIGN_OR_RETURN(const v1::PlanNextReply r, f.client->PlanNext(req));
    rpc.push_back(a.ElapsedMs());
    Timer b;
    NGF_ASSIGN_OR_RETURN(const scene::PlanResult p, local->PlanNext(f.K, cands));
    inproc.push_back(b.ElapsedMs());
    if (r.choice() != p.choice) {
      return absl::InternalError(absl::StrCat(
          "the served and the local scene chose differently: ", r.choice(), " vs ", p.choice));
    }
  }
  // Observe: the first frame into a fresh scene, served and in-process, alternated.
  std::vector<double> obs_rpc, obs_inproc;
  for (int i = 0; i < std::max(2, repeats / 4); ++i) {
    NGF_RETURN_IF_ERROR(CreateScene(*f.client, "observe-fresh", f.K));
    Timer a;
    NGF_RETURN_IF_ERROR(f.client->ObserveFrame("observe-fresh", f.frames[0]).status());
    obs_rpc.push_back(a.ElapsedMs());
    NGF_ASSIGN_OR_RETURN(auto fresh, scene::Scene::Create(scene::SceneConfig{}, model));
    Timer b;
    NGF_RETURN_IF_ERROR(fresh->Observe(f.frames[0]).status());
    obs_inproc.push_back(b.ElapsedMs());
  }
  (void)f.client->DeleteScene("observe-fresh");
  const double p_rpc = Quantile(rpc, 0.5), p_in = Quantile(inproc, 0.5);
  const double o_rpc = Quantile(obs_rpc, 0.5), o_in = Quantile(obs_inproc, 0.5);
  out << absl::StrFormat(
      "  PlanNext (%d candidates): RPC p50 %.1f ms, in-process p50 %.1f ms -> overhead %+.1f %%\n"
      "  Observe (first view, 1280x720 RGB-D, %.1f MB raw): RPC p50 %.1f ms, in-process p50 %.1f "
      "ms -> "
      "overhead %+.1f %%\n",
      candidates, p_rpc, p_in, 100 * (p_rpc / p_in - 1), f.frames[0].depth_m.num_pixels() * 5 / 1e6,
      o_rpc, o_in, 100 * (o_rpc / o_in - 1));
  PrintResult(out, "server_overhead",
              {{"plan_rpc_p50_ms", Ms(p_rpc)},
               {"plan_inproc_p50_ms", Ms(p_in)},
               {"plan_overhead_pct", Fixed(100 * (p_rpc / p_in - 1), 1)},
               {"observe_rpc_p50_ms", Ms(o_rpc)},
               {"observe_inproc_p50_ms", Ms(o_in)},
               {"observe_overhead_pct", Fixed(100 * (o_rpc / o_in - 1), 1)},
               {"repeats", std::to_string(repeats)}});
  return absl::OkStatus();
}

struct LoadResult {
  std::vector<double> observe_ms, plan_ms;
  std::vector<double> rss_at_recycle_mb;  // the process's resident memory at each scene recycle
  std::atomic<int> errors{0};
  std::string first_error;
  std::mutex mu;
};

// One client's loop on its scene until `until` (or `rounds` rounds).
void ClientLoop(Fixture& f, int client_index, const std::string& scene, int rounds,
                std::chrono::steady_clock::time_point until, int candidates, LoadResult* r) {
  client::ClientOptions o = f.client->options();
  auto c = client::NgfClient::Connect(o);
  if (!c.ok()) return;
  int views = 0;
  for (int i = 0; (rounds > 0 ? i < rounds : std::chrono::steady_clock::now() < until); ++i) {
    const RgbdFrame& frame = f.frames[(client_index + i) % f.frames.size()];
    absl::Status st;
    if (views >= 6) {  // recycle: bounded memory in the soak
      st = CreateScene(**c, scene, f.K);
      views = 0;
      std::lock_guard<std::mutex> lock(r->mu);
      r->rss_at_recycle_mb.push_back(ResidentMb());
    }
    Timer a;
    if (st.ok()) st = (*c)->ObserveFrame(scene, frame).status();
    const double obs = a.ElapsedMs();
    if (st.ok()) ++views;
    Timer b;
    if (st.ok()) st = (*c)->PlanNext(PlanRequest(scene, frame.T_W_C, candidates)).status();
    const double plan = b.ElapsedMs();
    std::lock_guard<std::mutex> lock(r->mu);
    if (!st.ok()) {
      if (r->errors++ == 0) r->first_error = std::string(st.message());
      continue;
    }
    r->observe_ms.push_back(obs);
    r->plan_ms.push_back(plan);
  }
}

// Least-squares slope of the resident memory over the recycles after the first quarter (the
// allocator's warm-up): MB per recycle, ≈ 0 without a leak. 0 with fewer than 4 samples.
double RssSlopePerRecycle(const std::vector<double>& rss) {
  const size_t from = rss.size() / 4, n = rss.size() - from;
  if (n < 4) return 0;
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  for (size_t i = from; i < rss.size(); ++i) {
    const double x = static_cast<double>(i);
    sx += x;
    sy += rss[i];
    sxx += x * x;
    sxy += x * rss[i];
  }
  return (n * sxy - sx * sy) / (n * sxx - sx * sx);
}

absl::Status Load(Fixture& f, int scenes, int clients, int rounds, double soak_s, int candidates,
                  std::ostream& out) {
  for (int s = 0; s < scenes; ++s) {
    NGF_RETURN_IF_ERROR(CreateScene(*f.client, absl::StrCat("load-", s), f.K));
  }
  LoadResult r;
  const double rss0 = ResidentMb();
  const auto until = std::chrono::steady_clock::now() +
                     std::chrono::milliseconds(static_cast<int64_t>(soak_s * 1e3));
  Timer wall;
  std::vector<std::thread> threads;
  for (int c = 0; c < clients; ++c) {
    threads.emplace_back([&, c] {
      ClientLoop(f, c, absl::StrCat("load-", c % scenes), soak_s > 0 ? 0 : rounds, until,
                 candidates, &r);
    });
  }
  for (auto& t : threads) t.join();
  const double seconds = wall.ElapsedSeconds();
  const double rss1 = ResidentMb();
  const size_t calls = r.observe_ms.size() + r.plan_ms.size();
  out << absl::StrFormat(
      "  %s: %d scenes x %d clients, %.1f s: Observe p50 %.1f / p99 %.1f ms, PlanNext p50 %.1f / "
      "p99 %.1f ms, %.2f calls/s, %d errors%s; resident memory %.0f -> %.0f MB\n",
      soak_s > 0 ? "soak" : "load", scenes, clients, seconds, Quantile(r.observe_ms, 0.5),
      Quantile(r.observe_ms, 0.99), Quantile(r.plan_ms, 0.5), Quantile(r.plan_ms, 0.99),
      calls / seconds, r.errors.load(), r.errors ? " (first: " + r.first_error + ")" : "", rss0,
      rss1);
  PrintResult(out, soak_s > 0 ? "server_soak" : "server_load",
              {{"scenes", std::to_string(scenes)},
               {"clients", std::to_string(clients)},
               {"seconds", Fixed(seconds, 1)},
               {"observe_p50_ms", Ms(Quantile(r.observe_ms, 0.5))},
               {"observe_p99_ms", Ms(Quantile(r.observe_ms, 0.99))},
               {"plan_p50_ms", Ms(Quantile(r.plan_ms, 0.5))},
               {"plan_p99_ms", Ms(Quantile(r.plan_ms, 0.99))},
               {"calls_per_s", Fixed(calls / seconds, 2)},
               {"errors", std::to_string(r.errors.load())},
               {"rss_start_mb", Fixed(rss0, 0)},
               {"rss_end_mb", Fixed(rss1, 0)},
               {"recycles", std::to_string(r.rss_at_recycle_mb.size())},
               {"rss_first_recycle_mb",
                Fixed(r.rss_at_recycle_mb.empty() ? 0 : r.rss_at_recycle_mb.front(), 0)},
               {"rss_last_recycle_mb",
                Fixed(r.rss_at_recycle_mb.empty() ? 0 : r.rss_at_recycle_mb.back(), 0)},
               {"rss_slope_mb_per_recycle", Fixed(RssSlopePerRecycle(r.rss_at_recycle_mb), 2)}});
  return r.errors == 0
             ? absl::OkStatus()
             : absl::InternalError(absl::StrCat(r.errors.load(), " calls failed: ", r.first_error));
}

}  // namespace

absl::Status RunServerBench(const BenchOptions& options, std::ostream& out) {
  NGF_ASSIGN_OR_RETURN(const int scenes, NumberFlag(options, "scenes", 2, 1, 64));
  NGF_ASSIGN_OR_RETURN(const int clients, NumberFlag(options, "clients", 2, 1, 64));
  NGF_ASSIGN_OR_RETURN(const int rounds,
                       NumberFlag(options, "rounds", options.quick ? 2 : 4, 1, 1000));
  NGF_ASSIGN_OR_RETURN(const int repeats,
                       NumberFlag(options, "repeats", options.quick ? 4 : 12, 2, 1000));
  NGF_ASSIGN_OR_RETURN(const int candidates, NumberFlag(options, "candidates", 16, 1, 256));
  NGF_ASSIGN_OR_RETURN(const double soak, NumberFlag(options, "soak", 0.0, 0.0, 600.0));
  NGF_ASSIGN_OR_RETURN(Fixture f, SetUp(options, 8));
  out << "ngf bench server: loopback, workers 2, frames 1280x720 (scene 100)\n";
  if (soak == 0) NGF_RETURN_IF_ERROR(RpcOverhead(f, repeats, candidates, out));
  NGF_RETURN_IF_ERROR(Load(f, scenes, clients, rounds, soak, candidates, out));
  NGF_ASSIGN_OR_RETURN(const v1::ServerStats stats, f.client->GetServerStats());
  if (stats.snapshots() > 0) {
    out << absl::StrFormat(
        "  snapshots: %llu written, mean %.1f ms, last %.1f MB (%.1f ms under the reader lock), "
        "%llu errors\n",
        static_cast<unsigned long long>(stats.snapshots()), stats.snapshot_mean_ms(),
        stats.snapshot_last_bytes() / 1e6, stats.snapshot_last_serialize_ms(),
        static_cast<unsigned long long>(stats.snapshot_errors()));
    PrintResult(out, "server_snapshots",
                {{"written", std::to_string(stats.snapshots())},
                 {"mean_ms", Fixed(stats.snapshot_mean_ms(), 1)},
                 {"last_mb", Fixed(stats.snapshot_last_bytes() / 1e6, 1)},
                 {"last_locked_ms", Fixed(stats.snapshot_last_serialize_ms(), 1)},
                 {"errors", std::to_string(stats.snapshot_errors())}});
  }
  for (const v1::RpcStats& m : stats.rpcs()) {
    out << absl::StrFormat("  server: %-14s %5llu calls %3llu errors p50 %8.1f ms p99 %8.1f ms\n",
                           m.method(), static_cast<unsigned long long>(m.calls()),
                           static_cast<unsigned long long>(m.errors()), m.p50_ms(), m.p99_ms());
  }
  return absl::OkStatus();
}

}  // namespace ngf::bench
