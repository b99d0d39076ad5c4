// `ngf bench episodes` (issue 13): the active grasp benchmark (paper Table 1, Fig. 4, Table 3).
//
// For each scene of the run and each policy (--policies, default every PlanPolicy and
// all_views), one episode (active/episode.h): start view 0, --steps planning steps (default
// 10) on the 9–11 cm ring, Detect and AP after every observation, 640×360 noisy frames, the
// shipped ONNX graspness model, the detector at --threshold (default the paper's 0.1); the
// planner's --gain binarized_mean|eq6, --gain-threshold T, --plan-downsample F (of the
// D435's 1280×720; default 8), --model-upsample U (default 2), --plan-render
// near-surface|full|dense|surface and the near-surface render's --band B and --front F samples
// per ray select the variant of ours (band and front also apply to activenerf and
// weight_entropy).
// Scenes: --scenes (ids or ranges) or --per-split N (default 10) first scenes of each split in
// --splits (default seen,similar,novel: 100…, 130…, 160…); --quick: scene 100, 2 steps,
// graspness_inconsistency and random.
//
// Results go to --out DIR (default episodes_out): one CSV per episode, written when the
// episode ends; a rerun skips the episodes already there (resumable), and --shard K/N runs
// only the scenes j with j mod N = K (0-based) so that N jobs of a scheduler share one DIR.
// --jobs J runs J scenes at once (default 1; each episode already uses every core). An
// unsharded run ends with the report (active/episode_report.h); after sharded runs,
// `ngf bench episodes --out DIR --merge` writes it.
#include <algorithm>
#include <atomic>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <ostream>
#include <string>
#include <thread>
#include <vector>

#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_split.h"
#include "ngf/active/episode.h"
#include "ngf/active/episode_io.h"
#include "ngf/active/episode_report.h"
#include "ngf/bench/bench.h"
#include "ngf/core/status.h"
#include "ngf/core/timer.h"
#include "ngf/graspness/onnx_model.h"
#include "ngf/io/file.h"
#include "ngf/planning/information_gain.h"
#include "ngf/sim/scene_generator.h"

namespace ngf::bench {
namespace {

absl::StatusOr<std::vector<int>> RunScenes(const BenchOptions& o) {
  if (o.quick) return std::vector<int>{100};
  std::vector<int> ids;
  if (o.extra.count("scenes")) {
    NGF_ASSIGN_OR_RETURN(ids, ParseTestScenes(StringFlag(o, "scenes", ""), "scenes"));
  } else {
    NGF_ASSIGN_OR_RETURN(const int per_split, NumberFlag<int>(o, "per-split", 10, 1, 30));
    for (absl::string_view split :
         absl::StrSplit(StringFlag(o, "splits", "seen,similar,novel"), ',')) {
      int first = 0;
      if (split == "seen") {
        first = 100;
      } else if (split == "similar") {
        first = 130;
      } else if (split == "novel") {
        first = 160;
      } else {
        return InvalidArgument("--splits: seen, similar or novel, got '", split, "'");
      }
      for (int i = 0; i < per_split; ++i) ids.push_back(first + i);
    }
  }
  std::sort(ids.begin(), ids.end());
  ids.erase(std::unique(ids.begin(), ids.end()), ids.end());
  return ids;
}

absl::StatusOr<std::vector<active::EpisodePolicy>> RunPolicies(const BenchOptions& o) {
  if (o.quick && !o.extra.count("policies")) {
    return std::vector<active::EpisodePolicy>{
        {.all_views = false, .plan = scene::PlanPolicy::kGraspnessInconsistency},
        {.all_views = false, .plan = scene::PlanPolicy::kRandom}};
  }
  if (!o.extra.count("policies")) return active::AllEpisodePolicies();
  std::vector<active::EpisodePolicy> out;
  for (absl::string_view name : absl::StrSplit(StringFlag(o, "policies", ""), ',')) {
    auto p = active::ParseEpisodePolicy(std::string(name));
    if (!p.ok()) return Annotate(p.status(), "--policies");
    out.push_back(*p);
  }
  return out;
}

absl::StatusOr<active::EpisodeConfig> RunConfig(const BenchOptions& o) {
  active::EpisodeConfig c;
  NGF_ASSIGN_OR_RETURN(c.steps, NumberFlag<int>(o, "steps", o.quick ? 2 : 10, 0, 1000));
  NGF_ASSIGN_OR_RETURN(c.all_views_count,
                       NumberFlag<int>(o, "all-views", o.quick ? 8 : 64, 1, 256));
  NGF_ASSIGN_OR_RETURN(const int seed, NumberFlag<int>(o, "seed", 0, 0, 1 << 30));
  c.seed = static_cast<uint64_t>(seed);
  NGF_ASSIGN_OR_RETURN(const double threshold,
                       NumberFlag<double>(o, "threshold", c.detection.seeds.threshold, 0.0, 1.0));
  c.detection.seeds.threshold = static_cast<float>(threshold);
  c.plan.detection = c.detection;
  if (o.extra.count("gain")) {
    auto form = planning::ParseGainForm(StringFlag(o, "gain", ""));
    if (!form.ok()) return Annotate(form.status(), "--gain");
    c.plan.gain_form = *form;
  }
  NGF_ASSIGN_OR_RETURN(
      const double gain_threshold,
      NumberFlag<double>(o, "gain-threshold", c.plan.graspness_threshold, 0.0, 0.99));
  c.plan.graspness_threshold = static_cast<float>(gain_threshold);
  if (o.extra.count("plan-render")) {
    auto render = scene::ParsePlanRender(StringFlag(o, "plan-render", ""));
    if (!render.ok()) return Annotate(render.status(), "--plan-render");
    c.plan.render = *render;
  }
  NGF_ASSIGN_OR_RETURN(c.plan.model_upsample,
                       NumberFlag<int>(o, "model-upsample", c.plan.model_upsample, 1, 8));
  NGF_ASSIGN_OR_RETURN(c.plan.downsample,
                       NumberFlag<int>(o, "plan-downsample", c.plan.downsample, 1, 32));
  NGF_ASSIGN_OR_RETURN(c.plan.band_samples, NumberFlag<int>(o, "band", c.plan.band_samples, 2, 62));
  NGF_ASSIGN_OR_RETURN(c.plan.front_samples,
                       NumberFlag<int>(o, "front", c.plan.front_samples, 0, 62));
  NGF_ASSIGN_OR_RETURN(c.contacts, ContactsFlag(o));
  NGF_RETURN_IF_ERROR(c.Validate());
  return c;
}

// The settings that decide the results (a resumed or sharded run must match them).
std::string RunKey(const active::EpisodeConfig& c) {
  return absl::StrFormat(
      "episodes v1: steps=%d start=%d all_views=%d seed=%d threshold=%g contacts=%s sensor=%dx%d "
      "model=onnx gain=%s gain_threshold=%g plan_downsample=%d plan_render=%s model_upsample=%d "
      "band=%d front=%d",
      c.steps, c.start_view, c.all_views_count, static_cast<int>(c.seed),
      c.detection.seeds.threshold, eval::ContactModelName(c.contacts), c.sensor.intrinsics.width,
      c.sensor.intrinsics.height, planning::GainFormName(c.plan.gain_form),
      c.plan.graspness_threshold, c.plan.downsample, scene::PlanRenderName(c.plan.render),
      c.plan.model_upsample, c.plan.band_samples, c.plan.front_samples);
}

absl::Status Report(const std::string& dir, std::ostream& out) {
  NGF_ASSIGN_OR_RETURN(const std::vector<active::EpisodeResult> episodes,
                       active::ReadEpisodeDir(dir));
  if (episodes.empty()) return NotFound("no episode files under ", dir, "/episodes");
  NGF_RETURN_IF_ERROR(active::WriteEpisodeReport(dir, episodes));
  const std::vector<active::StepSummary> steps = active::SummariseSteps(episodes);
  out << "\n" << active::Table1Markdown(steps) << "\n";
  out << active::RuntimeMarkdown(active::SummariseRuntime(episodes)) << "\n";
  int last = 0;
  for (const auto& s : steps) last = std::max(last, s.step);
  for (const auto& s : steps) {
    if (s.step != last) continue;
    PrintResult(out, "episodes",
                {{"split", s.split},
                 {"policy", s.policy},
                 {"step", std::to_string(s.step)},
                 {"scenes", std::to_string(s.episodes)},
                 {"AP", Fixed(s.ap, 2)},
                 {"AP0.8", Fixed(s.ap08, 2)},
                 {"AP0.4", Fixed(s.ap04, 2)},
                 {"active_AP", Fixed(s.active_ap, 2)}});
  }
  out << "episodes: " << episodes.size() << " episodes; tables in " << dir
      << "/{table1.md,runtime.md,curves.csv,episodes.csv,summary.json}\n";
  return absl::OkStatus();
}

// The episodes of one scene that are not on disk yet, one after another.
absl::Status RunScene(int id, const std::vector<active::EpisodePolicy>& policies,
                      const active::EpisodeConfig& config, const std::string& dir,
                      const std::shared_ptr<sim::ObjectLibrary>& library,
                      const std::shared_ptr<const graspness::GraspnessModel>& model,
                      std::mutex& out_mu, std::ostream& out) {
  std::vector<active::EpisodePolicy> todo;
  for (const auto& p : policies) {
    if (!std::filesystem::exists(active::EpisodeFilePath(dir, id, p.name()))) todo.push_back(p);
  }
  if (todo.empty()) {
    std::lock_guard<std::mutex> lock(out_mu);
    out << absl::StrFormat("episodes: scene %d done already\n", id);
    return absl::OkStatus();
  }
  NGF_ASSIGN_OR_RETURN(const active::EpisodeWorld world,
                       active::EpisodeWorld::Create(library, id, model, config.contacts));
  for (const active::EpisodePolicy& p : todo) {
    Timer t;
    NGF_ASSIGN_OR_RETURN(const active::EpisodeResult r, active::RunEpisode(world, p, config));
    NGF_RETURN_IF_ERROR(active::WriteEpisodeFile(dir, r));
    const active::EpisodeStep& last = r.steps.back();
    std::lock_guard<std::mutex> lock(out_mu);
    out << absl::StrFormat("episodes: scene %d %-24s %d views, step %d AP %.2f (%.1f s)\n", id,
                           p.name(), last.views, last.step, 100 * last.score.graspnet.ap,
                           t.ElapsedSeconds());
    out.flush();
  }
  return absl::OkStatus();
}

}  // namespace

absl::Status RunEpisodesBench(const BenchOptions& options, std::ostream& out) {
  const std::string dir = StringFlag(options, "out", "episodes_out");
  if (options.extra.count("merge")) return Report(dir, out);
  NGF_ASSIGN_OR_RETURN(const std::vector<int> scenes, RunScenes(options));
  NGF_ASSIGN_OR_RETURN(const std::vector<active::EpisodePolicy> policies, RunPolicies(options));
  NGF_ASSIGN_OR_RETURN(const active::EpisodeConfig config, RunConfig(options));
  active::Shard shard;
  if (options.extra.count("shard")) {
    NGF_ASSIGN_OR_RETURN(shard, active::ParseShard(StringFlag(options, "shard", "")));
  }
  NGF_ASSIGN_OR_RETURN(const int jobs, NumberFlag<int>(options, "jobs", 1, 1, 64));
  NGF_RETURN_IF_ERROR(Annotate(active::CheckOrWriteRunKey(dir, RunKey(config)), "--out"));
  std::vector<int> mine;
  for (size_t j = 0; j < scenes.size(); ++j) {
    if (shard.Has(static_cast<int>(j))) mine.push_back(scenes[j]);
  }
  out << absl::StrFormat("episodes: %d scenes (shard %d/%d: %d), %d policies, %d steps, into %s\n",
                         scenes.size(), shard.index, shard.count, mine.size(), policies.size(),
                         config.steps, dir);
  NGF_ASSIGN_OR_RETURN(auto library, sim::ObjectLibrary::Load(options.objects_dir));
  NGF_ASSIGN_OR_RETURN(std::shared_ptr<const graspness::GraspnessModel> model,
                       graspness::OnnxGraspnessModel::Load(graspness::DefaultGraspnessModelPath()));
  // Objects are loaded before the workers start (no library lock inside TBB tasks later).
  for (int id : mine) {
    NGF_ASSIGN_OR_RETURN(const sim::SimScene s, sim::GenerateScene(*library, id, 0));
    for (const sim::SceneObject& o : s.objects)
      NGF_RETURN_IF_ERROR(library->Get(o.object_id).status());
  }
  std::mutex out_mu;
  std::atomic<size_t> next{0};
  std::vector<absl::Status> errors(mine.size());
  auto worker = [&]() {
    for (size_t i = next++; i < mine.size(); i = next++) {
      errors[i] = RunScene(mine[i], policies, config, dir, library, model, out_mu, out);
    }
  };
  std::vector<std::thread> threads;
  for (int t = 1; t < std::min<int>(jobs, static_cast<int>(mine.size())); ++t) {
    threads.emplace_back(worker);
  }
  worker();
  for (std::thread& t : threads) t.join();
  for (size_t i = 0; i < mine.size(); ++i) {
    if (!errors[i].ok()) return Annotate(errors[i], absl::StrCat("scene ", mine[i]));
  }
  if (shard.count > 1) {
    out << "episodes: shard done; after every shard: ngf bench episodes --out " << dir
        << " --merge\n";
    return absl::OkStatus();
  }
  return Report(dir, out);
}

}  // namespace ngf::bench
