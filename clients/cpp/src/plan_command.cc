// ngf plan: score candidate next views of a saved scene (Scene::PlanNext) and print the choice.
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "absl/strings/str_format.h"
#include "ngf/cli/args.h"
#include "ngf/cli/commands.h"
#include "ngf/cli/map_setup.h"
#include "ngf/core/status.h"
#include "ngf/io/json.h"
#include "ngf/planning/candidates.h"
#include "ngf/scene/scene.h"
#include "ngf/sim/perception_space.h"

namespace ngf::cli {
namespace {

constexpr const char* kUsage =
    "usage: ngf plan --load FILE.ngfscene --from-view N [--visited LIST] [--cap [--count N]]\n"
    "                [--policy graspness_inconsistency|random|close_loop|affordance|\n"
    "                          activenerf|weight_entropy] [--gain binarized_mean|eq6]\n"
    "                [--downsample F] [--model-upsample U]\n"
    "                [--render near-surface|full|dense|surface]\n"
    "                [--seed N]\n"
    "                [--graspness onnx|geometric]\n"
    "                [--graspness-model FILE] [--graspness-runtime auto|opencv] [--json]\n"
    "  Scores candidate next views of a saved scene (ngf map --save, ngf detect) with the\n"
    "  policy and prints each candidate's gain and the choice. The camera is at simulated\n"
    "  perception-space view N; candidates are the unvisited views 9-11 cm from it (N and\n"
    "  --visited count as visited), or with --cap N (default 16) poses on the sphere around\n"
    "  the workspace centre 10 cm from it. Candidates are rendered from the field at\n"
    "  1/F (default 8: 160x90) of the RealSense D435's 1280x720, by default with a few\n"
    "  samples around each mesh hit (--render full | dense: the references; surface: the\n"
    "  mesh hit refined on the field, no volume rendering, fastest); the graspness\n"
    "  network (default the shipped ONNX) runs on the rendered depth, enlarged U times (default\n"
    "  2: its 320x180 training scale); the gain is the graspness inconsistency, or the\n"
    "  baseline's (docs/PLANNING.md).\n";

FlagSpecs PlanFlags() {
  return {{"load", StringFlag()},
          {"from-view", IntFlag(0, 255)},
          {"visited", IntListFlag(0, 255, 256)},
          {"cap", BoolFlag()},
          {"count", IntFlag(0, 4096)},
          {"policy", StringFlag()},
          {"gain", StringFlag()},
          {"downsample", IntFlag(1, 32)},
          {"model-upsample", IntFlag(1, 8)},
          {"render", StringFlag()},
          {"seed", IntFlag(0, 1LL << 40)},
          {"graspness", StringFlag()},
          {"graspness-model", StringFlag()},
          {"graspness-runtime", StringFlag()},
          {"json", BoolFlag()}};
}

int Fail(const absl::Status& st) { return FailCommand("plan", st); }

absl::StatusOr<std::vector<planning::CandidateView>> Candidates(const Args& args,
                                                                const sim::PerceptionSpace& space,
                                                                int from) {
  if (args.GetBool("cap")) {
    NGF_ASSIGN_OR_RETURN(const int64_t count, args.GetInt("count", 16));
    return planning::CapCandidates(space.pose(from), {.count = static_cast<int>(count)});
  }
  if (args.Has("count")) return InvalidArgument("--count applies with --cap");
  NGF_ASSIGN_OR_RETURN(std::vector<int> visited, args.GetIntList("visited", {}));
  visited.push_back(from);
  return planning::RingCandidates(space.poses(), space.pose(from), visited);
}

absl::StatusOr<scene::PlanOptions> Options(const Args& args) {
  scene::PlanOptions o;
  NGF_ASSIGN_OR_RETURN(o.policy,
                       scene::ParsePlanPolicy(args.GetString("policy", "graspness_inconsistency")));
  NGF_ASSIGN_OR_RETURN(o.gain_form,
                       planning::ParseGainForm(args.GetString("gain", "binarized_mean")));
  auto render = scene::ParsePlanRender(args.GetString("render", "near-surface"));
  if (!render.ok()) return Annotate(render.status(), "--render");
  o.render = *render;
  NGF_ASSIGN_OR_RETURN(const int64_t ds, args.GetInt("downsample", o.downsample));
  o.downsample = static_cast<int>(ds);
  NGF_ASSIGN_OR_RETURN(const int64_t up, args.GetInt("model-upsample", o.model_upsample));
  o.model_upsample = static_cast<int>(up);
  NGF_ASSIGN_OR_RETURN(const int64_t seed, args.GetInt("seed", 0));
  o.seed = static_cast<uint64_t>(seed);
  return o;
}

void PrintPlan(const scene::PlanResult& plan, const scene::PlanOptions& options, bool json) {
  if (json) {
    io::Json j;
    j["policy"] = scene::PlanPolicyName(options.policy);
    j["gain_form"] = planning::GainFormName(options.gain_form);
    j["choice"] = plan.choice;
    j["total_ms"] = plan.total_ms;
    j["prepare_ms"] = plan.prepare_ms;
    io::Json::Array list;
    for (const scene::ScoredCandidate& c : plan.candidates) {
      io::Json e;
      e["view"] = c.view.view_index;
      e["gain"] = std::isfinite(c.gain) ? io::Json(c.gain) : io::Json();
      io::Json::Array t;
      for (double v : c.view.T_W_C.matrix().reshaped<Eigen::RowMajor>()) t.push_back(v);
      e["T_W_C"] = io::Json(std::move(t));
      e["render_ms"] = c.render_ms;
      e["model_ms"] = c.model_ms;
      list.push_back(std::move(e));
    }
    j["candidates"] = io::Json(std::move(list));
    std::cout << j.Dump(1) << "\n";
    return;
  }
  for (size_t i = 0; i < plan.candidates.size(); ++i) {
    const scene::ScoredCandidate& c = plan.candidates[i];
    std::cout << absl::StrFormat(
        "candidate %2d (view %3d): gain %.4f  render %.1f ms, model %.1f ms%s\n", i,
        c.view.view_index, c.gain, c.render_ms, c.model_ms,
        static_cast<int>(i) == plan.choice ? "  <- chosen" : "");
  }
  std::cout << absl::StrFormat(
      "%s (%s): %d candidates in %.1f ms (prepare %.1f, render %.1f, model %.1f); %s\n",
      scene::PlanPolicyName(options.policy), planning::GainFormName(options.gain_form),
      plan.candidates.size(), plan.total_ms, plan.prepare_ms, plan.render_ms, plan.model_ms,
      plan.chosen() ? absl::StrFormat("next view: candidate %d (view %d)", plan.choice,
                                      plan.chosen()->view.view_index)
                    : std::string("no candidate"));
}

}  // namespace

int RunPlanCommand(int argc, char** argv) {
  const absl::StatusOr<Args> parsed = Args::Parse(argc, argv, 2, PlanFlags());
  if (!parsed.ok()) return Fail(parsed.status());
  const Args& args = *parsed;
  if (args.GetBool("help")) {
    std::cout << kUsage;
    return 0;
  }
  if (!args.Has("load") || !args.Has("from-view")) {
    std::cerr << kUsage;
    return 2;
  }
  auto options = Options(args);
  if (!options.ok()) return Fail(options.status());
  auto space = sim::PerceptionSpace::Create();
  if (!space.ok()) return Fail(space.status());
  auto from = args.GetInt("from-view", 0);
  if (!from.ok()) return Fail(from.status());
  auto candidates = Candidates(args, *space, static_cast<int>(*from));
  if (!candidates.ok()) return Fail(candidates.status());
  auto model = GraspnessModelFromArgs(args);
  if (!model.ok()) return Fail(model.status());
  auto scene = scene::Scene::Load(args.GetString("load", ""), *model);
  if (!scene.ok()) return Fail(Annotate(scene.status(), "--load"));
  auto plan = (*scene)->PlanNext(CameraIntrinsics::RealSenseD435(), *candidates, *options);
  if (!plan.ok()) return Fail(plan.status());
  PrintPlan(*plan, *options, args.GetBool("json"));
  return 0;
}

}  // namespace ngf::cli
