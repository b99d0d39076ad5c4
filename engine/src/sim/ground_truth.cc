#include "ngf/sim/ground_truth.h"

#include <pwd.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <limits>
#include <vector>

#include "ngf/core/random.h"
#include "ngf/core/status.h"
#include "ngf/core/warning.h"
#include "ngf/grasp/approach_views.h"
#include "ngf/io/file.h"

namespace ngf::sim {

std::string DefaultCacheDir() {
  if (const char* env = std::getenv("NGF_CACHE_DIR"); env && *env) return env;
  // Only absolute folders: a relative or empty $HOME would put the cache wherever the command
  // happens to run.
  auto absolute = [](const char* dir) { return dir != nullptr && dir[0] == '/'; };
  if (const char* xdg = std::getenv("XDG_CACHE_HOME"); absolute(xdg)) {
    return std::string(xdg) + "/ngf";
  }
  if (const char* home = std::getenv("HOME"); absolute(home)) {
    return std::string(home) + "/.cache/ngf";
  }
  std::vector<char> buf(16384);
  passwd pw;
  passwd* found = nullptr;
  if (getpwuid_r(getuid(), &pw, buf.data(), buf.size(), &found) == 0 && found != nullptr &&
      absolute(found->pw_dir)) {
    return std::string(found->pw_dir) + "/.cache/ngf";
  }
  return "";
}

absl::StatusOr<std::shared_ptr<const grasp::ObjectGraspLabels>> ObjectLabels(
    const LibraryObject& object, const GroundTruthConfig& config,
    const GroundTruthProgress& progress) {
  if (config.cache_dir.empty()) {
    return InvalidArgument(
        "no grasp label cache folder: $NGF_CACHE_DIR, $XDG_CACHE_HOME and $HOME are unset or "
        "relative and the user has no home folder; set NGF_CACHE_DIR or pass --cache DIR");
  }
  std::function<void(size_t, size_t)> cb;
  if (progress) {
    const std::string stage = "object " + object.info.name;
    cb = [&progress, stage](size_t d, size_t t) { progress(stage, d, t); };
  }
  return grasp::LoadOrComputeObjectGraspLabels(config.cache_dir + "/objects", object.info.name,
                                               *object.mesh, config.label_params, cb);
}

absl::StatusOr<std::shared_ptr<const SceneGroundTruth>> SceneGroundTruth::Build(
    const SimWorld& world, const GroundTruthConfig& config, const GroundTruthProgress& progress) {
  auto gt = std::shared_ptr<SceneGroundTruth>(new SceneGroundTruth());
  gt->config_ = config;
  for (const SceneObject& so : world.scene().objects) {
    const LibraryObject* obj = world.ObjectForGeometry(so.object_id + 1);
    if (obj == nullptr) return Internal("scene object ", so.object_id, " not loaded");
    NGF_ASSIGN_OR_RETURN(auto labels, ObjectLabels(*obj, config, progress));
    gt->objects_.push_back({labels, so.T_W_O});
    gt->object_ids_.push_back(so.object_id);
  }
  // Scene collision labels, cached by scene content.
  const uint64_t hash = grasp::SceneHash(gt->objects_);
  char name[64];
  std::snprintf(name, sizeof(name), "/scenes/scene_%016llx.ncl",
                static_cast<unsigned long long>(hash));
  const std::string path = config.cache_dir + name;
  bool loaded = false;
  if (std::filesystem::exists(path)) {
    auto c = grasp::LoadSceneCollisionLabels(path);
    if (c.ok() && c->scene_hash == hash && c->bits.size() == gt->objects_.size()) {
      gt->collisions_ = std::move(*c);
      loaded = true;
    } else {
      Warn(c.ok() ? absl::StrCat(path, ": cache is for another scene; recomputing")
                  : absl::StrCat(c.status().message(), "; recomputing"));
    }
  }
  if (!loaded) {
    if (progress) progress("scene collisions", 0, 1);
    gt->collisions_ =
        grasp::ComputeSceneCollisionLabels(gt->objects_, config.label_params.approach_corridor_m);
    NGF_RETURN_IF_ERROR(io::EnsureDirectory(config.cache_dir + "/scenes"));
    NGF_RETURN_IF_ERROR(grasp::SaveSceneCollisionLabels(path, gt->collisions_));
    if (progress) progress("scene collisions", 1, 1);
  }
  // Point graspness and the posed label-point index.
  std::vector<Vec3f> all_points;
  for (size_t i = 0; i < gt->objects_.size(); ++i) {
    const grasp::ObjectGraspLabels& l = *gt->objects_[i].labels;
    std::vector<float> g(l.num_points(), 0.0f);
    for (size_t p = 0; p < l.num_points(); ++p) {
      int feasible = 0;
      for (int flat = 0; flat < grasp::kNumGraspsPerPoint; ++flat) {
        feasible += grasp::Feasible(l, gt->collisions_, i, p, flat, config.point_mu_max);
      }
      g[p] = static_cast<float>(feasible) / grasp::kNumGraspsPerPoint;
      all_points.push_back((gt->objects_[i].T_W_O * l.points[p].cast<double>()).cast<float>());
      gt->all_graspness_.push_back(g[p]);
    }
    gt->point_graspness_.push_back(std::move(g));
  }
  gt->label_index_ = std::make_unique<geometry::PointIndex>(std::move(all_points), 0.01f);
  return std::shared_ptr<const SceneGroundTruth>(gt);
}

std::vector<float> SceneGroundTruth::ViewGraspness(size_t i, size_t p) const {
  const grasp::ObjectGraspLabels& l = *objects_[i].labels;
  std::vector<float> out(grasp::kNumApproachViews, 0.0f);
  for (int v = 0; v < grasp::kNumApproachViews; ++v) {
    int feasible = 0;
    for (int k = 0; k < grasp::kNumGraspsPerView; ++k) {
      feasible += grasp::Feasible(l, collisions_, i, p, v * grasp::kNumGraspsPerView + k,
                                  config_.view_mu_max);
    }
    out[v] = static_cast<float>(feasible) / grasp::kNumGraspsPerView;
  }
  return out;
}

absl::StatusOr<PixelGraspness> SceneGroundTruth::RenderPixelGraspness(
    const RgbdFrame& frame) const {
  NGF_RETURN_IF_ERROR(frame.Validate());
  const CameraIntrinsics& K = frame.intrinsics;
  const int W = K.width, H = K.height;
  const bool has_labels = !frame.label.empty();
  // Workspace mask: box of the object pixels in W, enlarged by the margin.
  Bounds3f box;
  std::vector<Vec3f> pts_W(static_cast<size_t>(W) * H, Vec3f::Zero());
  for (int v = 0; v < H; ++v) {
    for (int u = 0; u < W; ++u) {
      const float z = frame.depth_m.at(u, v);
      if (!(z > 0)) continue;
      const Vec3f p = (frame.T_W_C * K.Backproject(u, v, z)).cast<float>();
      pts_W[static_cast<size_t>(v) * W + u] = p;
      if (!has_labels || frame.label.at(u, v) > 0) box.Extend(p);
    }
  }
  PixelGraspness out;
  out.raw = FloatImage(W, H, 1, 0.0f);
  out.normalized = FloatImage(W, H, 1, 0.0f);
  out.mask = LabelImage(W, H, 1, 0);
  if (box.IsEmpty() || label_index_->size() == 0) return out;
  box = box.Padded(static_cast<float>(config_.workspace_margin_m));
  // Nearest label point per masked pixel (TBB over rows), then the frame's range.
  tbb::parallel_for(tbb::blocked_range<int>(0, H), [&](const tbb::blocked_range<int>& rows) {
    for (int v = rows.begin(); v != rows.end(); ++v) {
      for (int u = 0; u < W; ++u) {
        const size_t i = static_cast<size_t>(v) * W + u;
        if (!(frame.depth_m.at(u, v) > 0) || !box.Contains(pts_W[i])) continue;
        const int64_t nn = label_index_->Nearest(pts_W[i]);
        if (nn < 0) continue;
        out.raw.at(u, v) = all_graspness_[nn];
        out.mask.at(u, v) = 1;
      }
    }
  });
  float lo = std::numeric_limits<float>::max(), hi = std::numeric_limits<float>::lowest();
  for (size_t i = 0; i < out.raw.num_pixels(); ++i) {
    if (!out.mask.data()[i]) continue;
    lo = std::min(lo, out.raw.data()[i]);
    hi = std::max(hi, out.raw.data()[i]);
  }
  if (hi > lo) {
    for (size_t i = 0; i < out.raw.num_pixels(); ++i) {
      if (out.mask.data()[i]) out.normalized.data()[i] = (out.raw.data()[i] - lo) / (hi - lo);
    }
  }
  return out;
}

grasp::GraspGroup SceneGroundTruth::GroundTruthGrasps(double mu_max, size_t max_per_object,
                                                      uint64_t seed) const {
  grasp::GraspGroup out;
  const auto& views = grasp::TemplateViews();
  Rng rng(seed);
  for (size_t i = 0; i < objects_.size(); ++i) {
    const grasp::ObjectGraspLabels& l = *objects_[i].labels;
    struct Candidate {
      int tenths;
      uint64_t tie;
      uint32_t point;
      int flat;
    };
    std::vector<Candidate> cand;
    for (size_t p = 0; p < l.num_points(); ++p) {
      for (int flat = 0; flat < grasp::kNumGraspsPerPoint; ++flat) {
        if (grasp::Feasible(l, collisions_, i, p, flat, mu_max)) {
          cand.push_back(
              {l.label(p, flat).mu_tenths(), rng.NextU64(), static_cast<uint32_t>(p), flat});
        }
      }
    }
    const size_t keep = std::min(max_per_object, cand.size());
    std::partial_sort(cand.begin(), cand.begin() + keep, cand.end(),
                      [](const Candidate& a, const Candidate& b) {
                        return a.tenths != b.tenths ? a.tenths < b.tenths : a.tie < b.tie;
                      });
    const SE3& T = objects_[i].T_W_O;
    for (size_t k = 0; k < keep; ++k) {
      const Candidate& c = cand[k];
      const grasp::LabelIndex idx = grasp::UnflattenLabelIndex(c.flat);
      grasp::Grasp g;
      g.score = 1.1 - c.tenths * 0.1;
      g.width = l.label(c.point, c.flat).width_m();
      g.height = grasp::kDefaultGraspHeightM;
      g.depth = grasp::GraspDepth(idx.depth);
      g.R = T.R() * grasp::ViewpointToMatrix(-views[idx.view], grasp::InPlaneAngle(idx.angle));
      g.t = T * l.points[c.point].cast<double>();
      g.object_id = object_ids_[i];
      out.Add(g);
    }
  }
  out.SortByScore();
  return out;
}

}  // namespace ngf::sim
