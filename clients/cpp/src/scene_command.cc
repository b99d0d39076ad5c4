// ngf scene <verb> --server HOST:PORT: the server's RPCs from the command line.
#include <iostream>

#include "absl/strings/numbers.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_split.h"
#include "ngf/api/proto_convert.h"
#include "ngf/cli/args.h"
#include "ngf/cli/commands.h"
#include "ngf/cli/remote.h"
#include "ngf/core/status.h"
#include "ngf/grasp/grasp.h"
#include "ngf/io/file.h"
#include "ngf/io/image_io.h"

namespace ngf::cli {
namespace {

constexpr const char* kUsage =
    "usage: ngf scene <verb> [ID] --server HOST:PORT [--token-file F] [--tls-ca F] [--json]\n"
    "  list                      the server's scenes\n"
    "  info ID                   one scene\n"
    "  create ID [--bounds x0,y0,z0,x1,y1,z1] [--graspness onnx|geometric|none]\n"
    "            [--intrinsics w,h,fx,fy,cx,cy]\n"
    "  observe ID --depth D.png [--color C.png] --intrinsics w,h,fx,fy,cx,cy\n"
    "             --pose 16 values (T_W_C, row-major)   (depth PNG: uint16 millimetres)\n"
    "  plan ID --pose T_W_C [--count N] [--policy NAME]  candidates on the cap around the\n"
    "          [--render near-surface|surface|dense|full] table centre, best first\n"
    "  detect ID [--out grasps.npy]   grasps in the table frame (graspnetAPI rows)\n"
    "  export ID --out mesh.ply [--appearance]\n"
    "  save ID [--out FILE]      FILE: the state here; without: the server's --state-dir\n"
    "  load ID (--file FILE | --state-file NAME)\n"
    "  delete ID [--keep-state]\n"
    "  stats                     per-RPC latency (p50 / p99) and snapshot figures\n"
    "  health                    grpc.health.v1 of the server\n";

FlagSpecs SceneCommandFlags() {
  return MergeFlags({RemoteFlags(),
                     {{"bounds", StringFlag()},
                      {"graspness", StringFlag()},
                      {"intrinsics", StringFlag()},
                      {"depth", StringFlag()},
                      {"color", StringFlag()},
                      {"pose", StringFlag()},
                      {"count", IntFlag(1, 4096)},
                      {"policy", StringFlag()},
                      {"render", StringFlag()},
                      {"out", StringFlag()},
                      {"appearance", BoolFlag()},
                      {"file", StringFlag()},
                      {"state-file", StringFlag()},
                      {"keep-state", BoolFlag()},
                      {"json", BoolFlag()}}});
}

absl::StatusOr<std::vector<double>> Numbers(const Args& args, const std::string& flag,
                                            size_t count) {
  std::vector<double> out;
  for (absl::string_view part : absl::StrSplit(args.GetString(flag, ""), ',')) {
    double v = 0;
    if (!absl::SimpleAtod(part, &v) || !std::isfinite(v)) {
      return absl::InvalidArgumentError(
          absl::StrCat("--", flag, ": '", io::EscapeForMessage(part), "' is not a finite number"));
    }
    out.push_back(v);
  }
  if (out.size() != count) {
    return absl::InvalidArgumentError(
        absl::StrCat("--", flag, ": needs ", count, " comma-separated values, got ", out.size()));
  }
  return out;
}

absl::Status IntrinsicsFlag(const Args& args, v1::Intrinsics* k) {
  NGF_ASSIGN_OR_RETURN(const std::vector<double> v, Numbers(args, "intrinsics", 6));
  if (v[0] < 1 || v[1] < 1 || v[0] > 8192 || v[1] > 8192) {
    return absl::InvalidArgumentError("--intrinsics: width and height must be in [1, 8192]");
  }
  k->set_width(static_cast<uint32_t>(v[0]));
  k->set_height(static_cast<uint32_t>(v[1]));
  k->set_fx(v[2]);
  k->set_fy(v[3]);
  k->set_cx(v[4]);
  k->set_cy(v[5]);
  return absl::OkStatus();
}

absl::Status PoseFlag(const Args& args, v1::Transform* t) {
  NGF_ASSIGN_OR_RETURN(const std::vector<double> v, Numbers(args, "pose", 16));
  for (double x : v) t->add_matrix(x);
  return api::FromProto(*t, "--pose").status();
}

void PrintInfo(const v1::SceneInfo& s) {
  std::cout << absl::StrFormat("%-24s views %3u  mesh %7u tris  %8.1f MB  model %-9s saved %lld\n",
                               s.scene_id(), s.num_views(), s.mesh_triangles(),
                               s.memory_bytes() / 1e6,
                               s.graspness_model().empty() ? "none" : s.graspness_model(),
                               static_cast<long long>(s.saved_views()));
}

absl::Status Create(client::NgfClient& c, const Args& args, const std::string& id) {
  v1::CreateSceneRequest req;
  req.set_scene_id(id);
  if (args.Has("bounds")) {
    NGF_ASSIGN_OR_RETURN(const std::vector<double> b, Numbers(args, "bounds", 6));
    v1::Bounds* p = req.mutable_bounds();
    p->set_min_x(b[0]);
    p->set_min_y(b[1]);
    p->set_min_z(b[2]);
    p->set_max_x(b[3]);
    p->set_max_y(b[4]);
    p->set_max_z(b[5]);
  }
  if (args.Has("intrinsics")) NGF_RETURN_IF_ERROR(IntrinsicsFlag(args, req.mutable_intrinsics()));
  const std::string g = args.GetString("graspness", "onnx");
  if (g == "onnx") {
    req.mutable_options()->set_graspness(v1::GRASPNESS_ONNX);
  } else if (g == "geometric") {
    req.mutable_options()->set_graspness(v1::GRASPNESS_GEOMETRIC);
  } else if (g == "none") {
    req.mutable_options()->set_graspness(v1::GRASPNESS_NONE);
  } else {
    return absl::InvalidArgumentError(
        absl::StrCat("--graspness must be onnx, geometric or none, got '", g, "'"));
  }
  NGF_ASSIGN_OR_RETURN(const v1::SceneInfo info, c.CreateScene(req));
  PrintInfo(info);
  return absl::OkStatus();
}

absl::Status Observe(client::NgfClient& c, const Args& args, const std::string& id) {
  RgbdFrame f;
  v1::Intrinsics k;
  NGF_RETURN_IF_ERROR(IntrinsicsFlag(args, &k));
  NGF_ASSIGN_OR_RETURN(f.intrinsics, api::FromProto(k, "--intrinsics"));
  v1::Transform t;
  NGF_RETURN_IF_ERROR(PoseFlag(args, &t));
  NGF_ASSIGN_OR_RETURN(f.T_W_C, api::FromProto(t, "--pose"));
  if (!args.Has("depth")) return absl::InvalidArgumentError("observe needs --depth FILE.png");
  NGF_ASSIGN_OR_RETURN(f.depth_m, io::ReadDepthPng(args.GetString("depth", "")));
  if (args.Has("color")) {
    NGF_ASSIGN_OR_RETURN(f.rgb, io::ReadColorPng(args.GetString("color", "")));
  }
  NGF_ASSIGN_OR_RETURN(const v1::ObserveReply r, c.ObserveFrame(id, f));
  std::cout << absl::StrFormat("observed: %u views, mesh %u tris, server %.1f ms (mapping %.1f)\n",
                               r.scene().num_views(), r.scene().mesh_triangles(),
                               r.timings().total_ms(), r.timings().mapping_ms());
  return absl::OkStatus();
}

absl::Status Plan(client::NgfClient& c, const Args& args, const std::string& id) {
  v1::PlanNextRequest req;
  req.set_scene_id(id);
  NGF_RETURN_IF_ERROR(PoseFlag(args, req.mutable_cap()->mutable_current_t_w_c()));
  NGF_ASSIGN_OR_RETURN(const int64_t count, args.GetInt("count", 16));
  req.mutable_cap()->set_count(static_cast<uint32_t>(count));
  req.mutable_cap()->set_center_z(0.02);
  NGF_ASSIGN_OR_RETURN(const v1::Policy policy,
                       PolicyFromName(args.GetString("policy", "graspness_inconsistency")));
  req.set_policy(policy);
  NGF_ASSIGN_OR_RETURN(const v1::PlanRender render,
                       PlanRenderFromName(args.GetString("render", "near-surface")));
  req.mutable_options()->set_render(render);
  if (args.Has("intrinsics")) NGF_RETURN_IF_ERROR(IntrinsicsFlag(args, req.mutable_intrinsics()));
  NGF_ASSIGN_OR_RETURN(const v1::PlanNextReply r, c.PlanNext(req));
  for (int i = 0; i < r.candidates_size(); ++i) {
    const auto& m = r.candidates(i).t_w_c().matrix();
    std::cout << absl::StrFormat("%s candidate %2d at (%+.3f, %+.3f, %+.3f): gain %s\n",
                                 i == r.choice() ? "*" : " ", i, m[3], m[7], m[11],
                                 r.candidates(i).has_gain()
                                     ? absl::StrFormat("%.5f", r.candidates(i).gain())
                                     : std::string("none"));
  }
  std::cout << absl::StrFormat("choice %d, %.1f ms on the server\n", r.choice(), r.total_ms());
  return absl::OkStatus();
}

absl::Status Detect(client::NgfClient& c, const Args& args, const std::string& id) {
  v1::DetectRequest req;
  req.set_scene_id(id);
  NGF_ASSIGN_OR_RETURN(const v1::DetectReply r, c.Detect(req));
  std::vector<grasp::Grasp> grasps;
  for (int i = 0; i < r.grasps_size(); ++i) {
    NGF_ASSIGN_OR_RETURN(grasp::Grasp g, api::FromProto(r.grasps(i), "detect reply"));
    grasps.push_back(g);
  }
  std::cout << absl::StrFormat("%d grasps from %u seeds in %.1f ms", r.grasps_size(), r.seeds(),
                               r.total_ms());
  if (!grasps.empty()) std::cout << absl::StrFormat(", best score %.3f", grasps[0].score);
  std::cout << "\n";
  if (args.Has("out")) {
    NGF_RETURN_IF_ERROR(grasp::WriteGraspNpy(args.GetString("out", ""), grasp::GraspGroup(grasps)));
  }
  return absl::OkStatus();
}

absl::Status RunVerb(client::NgfClient& c, const Args& args, const std::string& verb,
                     const std::string& id) {
  if (verb == "list") {
    NGF_ASSIGN_OR_RETURN(const v1::ListScenesReply r, c.ListScenes());
    for (const auto& s : r.scenes()) PrintInfo(s);
    return absl::OkStatus();
  }
  if (verb == "stats") {
    NGF_ASSIGN_OR_RETURN(const v1::ServerStats s, c.GetServerStats());
    for (const auto& m : s.rpcs()) {
      std::cout << absl::StrFormat(
          "%-16s calls %6llu errors %4llu  p50 %8.2f ms  p99 %8.2f ms  max %8.2f ms\n", m.method(),
          static_cast<unsigned long long>(m.calls()), static_cast<unsigned long long>(m.errors()),
          m.p50_ms(), m.p99_ms(), m.max_ms());
    }
    std::cout << absl::StrFormat(
        "scenes %u (%.1f MB), snapshots %llu (mean %.1f ms, last %.1f MB, %llu errors), up %.0f "
        "s\n",
        s.scenes(), s.scene_bytes() / 1e6, static_cast<unsigned long long>(s.snapshots()),
        s.snapshot_mean_ms(), s.snapshot_last_bytes() / 1e6,
        static_cast<unsigned long long>(s.snapshot_errors()), s.uptime_s());
    return absl::OkStatus();
  }
  if (verb == "health") {
    NGF_ASSIGN_OR_RETURN(const bool ok, c.Healthy());
    std::cout << (ok ? "SERVING\n" : "NOT_SERVING\n");
    return ok ? absl::OkStatus() : absl::UnavailableError("the server is not serving");
  }
  if (id.empty())
    return absl::InvalidArgumentError(absl::StrCat("scene ", verb, " needs a scene ID"));
  if (verb == "info") {
    NGF_ASSIGN_OR_RETURN(const v1::SceneInfo s, c.GetScene(id));
    PrintInfo(s);
    return absl::OkStatus();
  }
  if (verb == "create") return Create(c, args, id);
  if (verb == "observe") return Observe(c, args, id);
  if (verb == "plan") return Plan(c, args, id);
  if (verb == "detect") return Detect(c, args, id);
  if (verb == "delete") return c.DeleteScene(id, args.GetBool("keep-state"));
  if (verb == "export") {
    if (!args.Has("out")) return absl::InvalidArgumentError("export needs --out FILE.ply");
    v1::ExportMeshRequest req;
    req.set_scene_id(id);
    req.set_coloring(args.GetBool("appearance") ? v1::MESH_COLORING_APPEARANCE
                                                : v1::MESH_COLORING_GRASPNESS);
    NGF_ASSIGN_OR_RETURN(const v1::ExportMeshReply r, c.ExportMesh(req));
    NGF_RETURN_IF_ERROR(io::WriteFileAtomic(args.GetString("out", ""), r.ply()));
    std::cout << absl::StrFormat("%u vertices, %u triangles\n", r.vertices(), r.triangles());
    return absl::OkStatus();
  }
  if (verb == "save") {
    v1::SaveSceneRequest req;
    req.set_scene_id(id);
    req.set_return_data(args.Has("out"));
    NGF_ASSIGN_OR_RETURN(const v1::SaveSceneReply r, c.SaveScene(req));
    if (args.Has("out"))
      NGF_RETURN_IF_ERROR(io::WriteFileAtomic(args.GetString("out", ""), r.data()));
    std::cout << absl::StrFormat("saved %.1f MB in %.1f ms (%llu views)\n", r.bytes() / 1e6,
                                 r.save_ms(), static_cast<unsigned long long>(r.scene_version()));
    return absl::OkStatus();
  }
  if (verb == "load") {
    v1::LoadSceneRequest req;
    req.set_scene_id(id);
    if (args.Has("file") == args.Has("state-file")) {
      return absl::InvalidArgumentError("load needs one of --file FILE or --state-file NAME");
    }
    if (args.Has("file")) {
      NGF_ASSIGN_OR_RETURN(*req.mutable_data(), io::ReadFile(args.GetString("file", "")));
    } else {
      req.set_state_file(args.GetString("state-file", ""));
    }
    NGF_ASSIGN_OR_RETURN(const v1::SceneInfo s, c.LoadScene(req));
    PrintInfo(s);
    return absl::OkStatus();
  }
  return absl::InvalidArgumentError(absl::StrCat("unknown scene verb '", verb, "'"));
}

}  // namespace

int RunSceneCommand(int argc, char** argv) {
  for (int i = 2; i < argc; ++i) {
    if (std::string(argv[i]) == "--help") {
      std::cout << kUsage;
      return 0;
    }
  }
  auto args = Args::Parse(argc, argv, 2, SceneCommandFlags(), 2);
  if (!args.ok()) return FailCommand("scene", args.status());
  if (args->positional().empty()) {
    std::cerr << kUsage;
    return 2;
  }
  const std::string verb = args->positional()[0];
  const std::string id = args->positional().size() > 1 ? args->positional()[1] : "";
  auto c = ClientFromArgs(*args);
  if (!c.ok()) return FailCommand("scene", c.status());
  const absl::Status st = RunVerb(**c, *args, verb, id);
  if (!st.ok()) return FailCommand(absl::StrCat("scene ", verb), st);
  return 0;
}

}  // namespace ngf::cli
