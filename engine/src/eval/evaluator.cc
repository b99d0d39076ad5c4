#include "ngf/eval/evaluator.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <utility>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "ngf/core/status.h"
#include "ngf/grasp/gripper.h"

namespace ngf::eval {
namespace {

using grasp::Grasp;
using grasp::GraspGroup;

// Column index of `mu` in `list` (within 1e-9), or −1.
int FindColumn(absl::Span<const double> list, double mu) {
  for (size_t j = 0; j < list.size(); ++j) {
    if (std::abs(list[j] - mu) <= 1e-9) return static_cast<int>(j);
  }
  return -1;
}

std::vector<double> ColumnMeans(absl::Span<const double> table, int top_k, size_t num_mu) {
  std::vector<double> means(num_mu, 0.0);
  if (top_k <= 0) return means;
  for (int k = 0; k < top_k; ++k) {
    for (size_t j = 0; j < num_mu; ++j) means[j] += table[static_cast<size_t>(k) * num_mu + j];
  }
  for (double& m : means) m /= top_k;
  return means;
}

double Mean(absl::Span<const double> v) {
  if (v.empty()) return 0.0;
  return std::accumulate(v.begin(), v.end(), 0.0) / static_cast<double>(v.size());
}

void FinishTable(FrameEvaluation* out) {
  out->ap_per_mu = ColumnMeans(out->precision, out->top_k, out->num_mu());
  out->ap = Mean(out->precision);
}

// Index of the object owning the model point nearest to each query (exact,
// brute force over the model points; ties to the lower point index).
std::vector<int> AssignToObjects(const EvalScene& scene, absl::Span<const Vec3d> queries) {
  const std::vector<Vec3d>& points = scene.scene_points_W();
  const size_t num_points = scene.num_model_points();
  const std::vector<int>& owner = scene.point_owner();
  std::vector<int> assigned(queries.size(), -1);
  tbb::parallel_for(tbb::blocked_range<size_t>(0, queries.size(), 8),
                    [&](const tbb::blocked_range<size_t>& r) {
                      for (size_t q = r.begin(); q != r.end(); ++q) {
                        const Vec3d& t = queries[q];
                        double best = std::numeric_limits<double>::infinity();
                        size_t best_i = 0;
                        for (size_t i = 0; i < num_points; ++i) {
                          const double d = (points[i] - t).squaredNorm();
                          if (d < best) {
                            best = d;
                            best_i = i;
                          }
                        }
                        assigned[q] = owner[best_i];
                      }
                    });
  return assigned;
}

// Scene points (W) inside object `obj`'s model bbox ± margin in the crop frame.
std::vector<Vec3d> CropScene(const EvalScene& scene, size_t obj, double margin) {
  const Bounds3d& b = scene.object_bounds_E(obj);
  const Vec3d lo = b.min.array() - margin;
  const Vec3d hi = b.max.array() + margin;
  const std::vector<Vec3d>& pe = scene.scene_points_E();
  const std::vector<Vec3d>& pw = scene.scene_points_W();
  std::vector<Vec3d> out;
  for (size_t i = 0; i < pe.size(); ++i) {
    const Vec3d& p = pe[i];
    if (p.x() > lo.x() && p.x() < hi.x() && p.y() > lo.y() && p.y() < hi.y() && p.z() > lo.z() &&
        p.z() < hi.z()) {
      out.push_back(pw[i]);
    }
  }
  return out;
}

// Stable sort of `idx` (into `group`) by score, highest first.
void SortByScoreDesc(const GraspGroup& group, std::vector<size_t>* idx) {
  std::stable_sort(idx->begin(), idx->end(),
                   [&](size_t a, size_t b) { return group[a].score > group[b].score; });
}

// 6. Force closure of the records that passed the gripper check, on `object`
// with the configured contact model (object frame).
void ScoreForceClosure(const EvalObject& object, const EvalConfig& config, GraspRecord* records,
                       size_t count) {
  const SE3 T_O_W = object.T_W_O.inverse();
  std::vector<GraspRecord*> tested;
  std::vector<Vec3d> centers, axes;
  std::vector<double> widths;
  for (size_t k = 0; k < count; ++k) {
    if (records[k].collided || records[k].empty) continue;
    const Grasp& g = records[k].grasp;
    tested.push_back(&records[k]);
    centers.push_back(T_O_W * g.fingertip_center());
    axes.push_back((T_O_W.R() * g.closing()).normalized());
    widths.push_back(g.width);
  }
  if (tested.empty()) return;
  std::vector<double> required(tested.size());
  std::vector<uint8_t> found(tested.size());
  if (config.contacts == ContactModel::kGraspNet) {
    std::vector<SdfJawContacts> contacts;
    object.sdf->CloseFingers(centers, axes, widths, &contacts);
    for (size_t n = 0; n < tested.size(); ++n) {
      found[n] = contacts[n].found;
      required[n] = DexNetRequiredFriction(contacts[n]);
    }
  } else {
    std::vector<Vec3f> centers_f, axes_f;
    std::vector<float> openings;
    for (size_t n = 0; n < tested.size(); ++n) {
      centers_f.push_back(centers[n].cast<float>());
      axes_f.push_back(axes[n].cast<float>());
      openings.push_back(static_cast<float>(widths[n]));
    }
    std::vector<grasp::JawContacts> contacts;
    object.surface().CloseJaws(centers_f, axes_f, openings, &contacts);
    for (size_t n = 0; n < tested.size(); ++n) {
      found[n] = contacts[n].found;
      required[n] = contacts[n].found ? grasp::RequiredFriction(contacts[n])
                                      : std::numeric_limits<double>::infinity();
    }
  }
  for (size_t n = 0; n < tested.size(); ++n) {
    GraspRecord& r = *tested[n];
    r.contacts_found = found[n];
    if (!found[n]) continue;
    r.required_friction = required[n];
    r.friction = grasp::ScanFriction(r.required_friction, config.friction_coefficients);
  }
}

}  // namespace

EvalConfig EvalConfig::ActiveProtocol() {
  EvalConfig c;
  c.max_grasps_per_object = 5;
  return c;
}

absl::Status EvalConfig::Validate() const {
  if (max_grasps_per_object < 1) {
    return InvalidArgument("EvalConfig.max_grasps_per_object must be >= 1, got ",
                           max_grasps_per_object);
  }
  if (top_k < 1) return InvalidArgument("EvalConfig.top_k must be >= 1, got ", top_k);
  if (!(max_width_m > 0) || !std::isfinite(max_width_m)) {
    return InvalidArgument("EvalConfig.max_width_m must be > 0, got ", max_width_m);
  }
  if (!(crop_margin_m >= 0) || !std::isfinite(crop_margin_m)) {
    return InvalidArgument("EvalConfig.crop_margin_m must be >= 0, got ", crop_margin_m);
  }
  if (!(nms.translation_thresh_m >= 0) || !(nms.rotation_thresh_rad >= 0)) {
    return InvalidArgument("EvalConfig.nms thresholds must be >= 0, got ", nms.translation_thresh_m,
                           " m and ", nms.rotation_thresh_rad, " rad");
  }
  if (friction_coefficients.empty()) {
    return InvalidArgument("EvalConfig.friction_coefficients is empty");
  }
  for (size_t j = 0; j < friction_coefficients.size(); ++j) {
    const double mu = friction_coefficients[j];
    if (!std::isfinite(mu) || !(mu > 0)) {
      return InvalidArgument("EvalConfig.friction_coefficients[", j,
                             "] must be finite and > 0, got ", mu);
    }
    if (j > 0 && !(mu > friction_coefficients[j - 1])) {
      return InvalidArgument("EvalConfig.friction_coefficients must be strictly ascending: [", j,
                             "] = ", mu, " after ", friction_coefficients[j - 1]);
    }
  }
  return absl::OkStatus();
}

double FrameEvaluation::ApAt(double mu) const {
  const int j = FindColumn(friction_coefficients, mu);
  return j < 0 || static_cast<size_t>(j) >= ap_per_mu.size()
             ? std::numeric_limits<double>::quiet_NaN()
             : ap_per_mu[j];
}

double ApSummary::ApAt(double mu) const {
  const int j = FindColumn(friction_coefficients, mu);
  return j < 0 || static_cast<size_t>(j) >= ap_per_mu.size()
             ? std::numeric_limits<double>::quiet_NaN()
             : ap_per_mu[j];
}

std::vector<double> PrecisionTable(absl::Span<const double> friction_sorted, int top_k,
                                   absl::Span<const double> friction_coefficients) {
  const size_t m = friction_coefficients.size();
  std::vector<double> table(static_cast<size_t>(std::max(top_k, 0)) * m, 0.0);
  std::vector<int> successes(m, 0);
  for (int k = 1; k <= top_k; ++k) {
    if (static_cast<size_t>(k) <= friction_sorted.size()) {
      const double f = friction_sorted[k - 1];
      for (size_t j = 0; j < m; ++j) successes[j] += (f > 0 && f <= friction_coefficients[j]);
    }
    // Denominator k even past the last grasp (graspnetAPI issue #20).
    for (size_t j = 0; j < m; ++j) {
      table[static_cast<size_t>(k - 1) * m + j] = static_cast<double>(successes[j]) / k;
    }
  }
  return table;
}

const char* ContactModelName(ContactModel model) {
  return model == ContactModel::kGraspNet ? "graspnet" : "mesh";
}

absl::StatusOr<ContactModel> ParseContactModel(const std::string& name) {
  if (name == "mesh") return ContactModel::kMesh;
  if (name == "graspnet") return ContactModel::kGraspNet;
  return InvalidArgument("contact model must be mesh or graspnet, got '", name, "'");
}

absl::StatusOr<FrameEvaluation> EvaluateGrasps(const EvalScene& scene, const GraspGroup& grasps_W,
                                               const EvalConfig& config) {
  NGF_RETURN_IF_ERROR(config.Validate());
  if (config.contacts == ContactModel::kGraspNet) {
    for (size_t o = 0; o < scene.num_objects(); ++o) {
      if (scene.objects()[o].sdf == nullptr) {
        return FailedPrecondition("the graspnet contact model needs each object's SDF; object ", o,
                                  " (id ", scene.objects()[o].object_id,
                                  ") has none (build the scene with an SDF loader)");
      }
    }
  }
  for (size_t i = 0; i < grasps_W.size(); ++i) {
    NGF_RETURN_IF_ERROR(grasp::ValidateGrasp(grasps_W[i], i));
  }
  FrameEvaluation out;
  out.top_k = config.top_k;
  out.friction_coefficients = config.friction_coefficients;
  out.counts.input = grasps_W.size();
  if (grasps_W.empty()) {
    out.precision.assign(static_cast<size_t>(out.top_k) * out.num_mu(), 0.0);
    FinishTable(&out);
    return out;
  }
  if (scene.num_objects() == 0 || scene.num_model_points() == 0) {
    return FailedPrecondition("cannot evaluate ", grasps_W.size(),
                              " grasps: the evaluation scene has no objects (or no model points)");
  }

  // 1. Clip widths.
  GraspGroup grasps = grasps_W;
  grasps.ClipWidths(0.0, config.max_width_m);

  // 2. NMS (indices into `grasps`, score order).
  const std::vector<size_t> kept = grasp::PoseNmsIndices(grasps, config.nms);
  out.counts.after_nms = kept.size();

  // 3. Assign to the object of the nearest model point.
  std::vector<Vec3d> translations;
  translations.reserve(kept.size());
  for (size_t i : kept) translations.push_back(grasps[i].t);
  const std::vector<int> assigned = AssignToObjects(scene, translations);

  // 4. Per-object cap and the global min_score.
  const size_t num_objects = scene.num_objects();
  std::vector<std::vector<size_t>> per_object(num_objects);
  for (size_t q = 0; q < kept.size(); ++q) per_object[assigned[q]].push_back(kept[q]);
  std::vector<double> pooled;
  for (auto& list : per_object) {
    SortByScoreDesc(grasps, &list);
    if (list.size() > static_cast<size_t>(config.max_grasps_per_object)) {
      list.resize(config.max_grasps_per_object);
    }
    for (size_t i : list) pooled.push_back(grasps[i].score);
  }
  std::sort(pooled.begin(), pooled.end(), std::greater<double>());
  const double min_score = pooled[std::min(static_cast<size_t>(config.top_k), pooled.size()) - 1];

  // Evaluated grasps, object order, each object's in score order.
  std::vector<GraspRecord> records;
  std::vector<size_t> object_begin(num_objects + 1, 0);
  for (size_t o = 0; o < num_objects; ++o) {
    object_begin[o] = records.size();
    for (size_t i : per_object[o]) {
      if (!(grasps[i].score >= min_score)) continue;
      GraspRecord r;
      r.grasp = grasps[i];
      r.input_index = i;
      r.object_index = static_cast<int>(o);
      r.object_id = scene.objects()[o].object_id;
      records.push_back(std::move(r));
    }
  }
  object_begin[num_objects] = records.size();
  out.counts.evaluated = records.size();

  for (size_t o = 0; o < num_objects; ++o) {
    const size_t begin = object_begin[o], end = object_begin[o + 1];
    if (begin == end) continue;
    // 5. Collision / empty check against the cropped scene points.
    const std::vector<Vec3d> cropped = CropScene(scene, o, config.crop_margin_m);
    tbb::parallel_for(tbb::blocked_range<size_t>(begin, end, 1),
                      [&](const tbb::blocked_range<size_t>& r) {
                        for (size_t k = r.begin(); k != r.end(); ++k) {
                          const grasp::GripperCheckResult c =
                              grasp::CheckGripperPoints(records[k].grasp, cropped);
                          records[k].collided = c.collides;
                          records[k].num_inner_points = c.num_inner_points;
                          records[k].empty = c.num_inner_points < grasp::kMinInnerPoints;
                        }
                      });
    ScoreForceClosure(scene.objects()[o], config, &records[begin], end - begin);
  }

  // 7. Scene-level ranking and precision@k.
  std::stable_sort(records.begin(), records.end(), [](const GraspRecord& a, const GraspRecord& b) {
    return a.grasp.score > b.grasp.score;
  });
  std::vector<double> friction;
  friction.reserve(records.size());
  for (const GraspRecord& r : records) {
    friction.push_back(r.friction);
    out.counts.collided += r.collided;
    out.counts.empty += r.empty;
    out.counts.force_closure += r.friction > 0;
  }
  out.precision = PrecisionTable(friction, config.top_k, config.friction_coefficients);
  FinishTable(&out);
  out.grasps = std::move(records);
  return out;
}

absl::StatusOr<ApSummary> AggregateAp(absl::Span<const FrameEvaluation> frames) {
  ApSummary s;
  s.num_frames = frames.size();
  if (frames.empty()) return s;
  s.top_k = frames[0].top_k;
  s.friction_coefficients = frames[0].friction_coefficients;
  const size_t size = static_cast<size_t>(s.top_k) * s.friction_coefficients.size();
  s.precision.assign(size, 0.0);
  for (size_t f = 0; f < frames.size(); ++f) {
    const FrameEvaluation& e = frames[f];
    if (e.top_k != s.top_k || e.friction_coefficients != s.friction_coefficients ||
        e.precision.size() != size) {
      return InvalidArgument("AggregateAp: frame ", f, " has top_k ", e.top_k, " and ",
                             e.friction_coefficients.size(),
                             " friction coefficients, unlike frame 0 (top_k ", s.top_k, ", ",
                             s.friction_coefficients.size(), ")");
    }
    for (size_t i = 0; i < size; ++i) s.precision[i] += e.precision[i];
  }
  for (double& p : s.precision) p /= static_cast<double>(frames.size());
  s.ap_per_mu = ColumnMeans(s.precision, s.top_k, s.friction_coefficients.size());
  s.ap = Mean(s.precision);
  return s;
}

io::Json FrameEvaluationToJson(const FrameEvaluation& eval, const EvalJsonOptions& options) {
  io::Json j;
  j["ap"] = eval.ap;
  j["ap_0.4"] = eval.ap_04();
  j["ap_0.8"] = eval.ap_08();
  j["top_k"] = eval.top_k;
  io::Json::Array mus, aps;
  for (double mu : eval.friction_coefficients) mus.push_back(mu);
  for (double a : eval.ap_per_mu) aps.push_back(a);
  j["friction_coefficients"] = io::Json(std::move(mus));
  j["ap_per_mu"] = io::Json(std::move(aps));
  io::Json counts;
  counts["input"] = static_cast<uint64_t>(eval.counts.input);
  counts["after_nms"] = static_cast<uint64_t>(eval.counts.after_nms);
  counts["evaluated"] = static_cast<uint64_t>(eval.counts.evaluated);
  counts["collided"] = static_cast<uint64_t>(eval.counts.collided);
  counts["empty"] = static_cast<uint64_t>(eval.counts.empty);
  counts["force_closure"] = static_cast<uint64_t>(eval.counts.force_closure);
  j["counts"] = std::move(counts);
  if (options.include_precision) {
    io::Json::Array rows;
    for (int k = 1; k <= eval.top_k; ++k) {
      io::Json::Array row;
      for (size_t m = 0; m < eval.num_mu(); ++m) row.push_back(eval.Precision(k, m));
      rows.push_back(io::Json(std::move(row)));
    }
    j["precision"] = io::Json(std::move(rows));
  }
  if (options.include_grasps) {
    io::Json::Array list;
    for (size_t i = 0; i < eval.grasps.size() && i < options.max_grasps; ++i) {
      const GraspRecord& r = eval.grasps[i];
      const grasp::Grasp out = r.grasp.Transformed(options.T_out_W);
      io::Json g;
      g["rank"] = static_cast<uint64_t>(i + 1);
      g["input_index"] = static_cast<uint64_t>(r.input_index);
      g["object_index"] = r.object_index;
      g["object_id"] = r.object_id;
      g["score"] = r.grasp.score;
      g["width"] = r.grasp.width;
      g["height"] = r.grasp.height;
      g["depth"] = r.grasp.depth;
      io::Json::Array R, t;
      for (int a = 0; a < 3; ++a) {
        for (int b = 0; b < 3; ++b) R.push_back(out.R(a, b));
        t.push_back(out.t[a]);
      }
      g["R"] = io::Json(std::move(R));
      g["t"] = io::Json(std::move(t));
      g["collided"] = r.collided;
      g["empty"] = r.empty;
      g["num_inner_points"] = r.num_inner_points;
      g["contacts_found"] = r.contacts_found;
      g["required_friction"] =
          std::isfinite(r.required_friction) ? io::Json(r.required_friction) : io::Json();
      g["friction"] = r.friction;
      list.push_back(std::move(g));
    }
    j["grasps"] = io::Json(std::move(list));
  }
  return j;
}

std::string FormatEvaluationSummary(const FrameEvaluation& eval, size_t max_grasps) {
  std::string s;
  auto percent = [](double v) {
    return std::isfinite(v) ? absl::StrFormat("%6.2f", 100 * v) : "   n/a";
  };
  absl::StrAppendFormat(&s, "AP %s   AP0.8 %s   AP0.4 %s   (%%, mean precision@1..%d",
                        percent(eval.ap), percent(eval.ap_08()), percent(eval.ap_04()), eval.top_k);
  if (!eval.friction_coefficients.empty()) {
    absl::StrAppendFormat(&s, " over mu %.1f..%.1f", eval.friction_coefficients.front(),
                          eval.friction_coefficients.back());
  }
  s += ")\n";
  absl::StrAppendFormat(&s, "AP per mu:");
  for (size_t m = 0; m < eval.num_mu(); ++m) {
    absl::StrAppendFormat(&s, "  %.1f: %s", eval.friction_coefficients[m],
                          percent(eval.ap_per_mu[m]));
  }
  s += "\n";
  const EvalCounts& c = eval.counts;
  absl::StrAppendFormat(&s,
                        "grasps: %d input, %d after NMS, %d evaluated: %d collided, %d empty, "
                        "%d force closure\n",
                        c.input, c.after_nms, c.evaluated, c.collided, c.empty, c.force_closure);
  const int mu08 = FindColumn(eval.friction_coefficients, 0.8);
  if (mu08 >= 0) {
    s += "precision at mu 0.8:";
    for (int k : {1, 10, 50}) {
      if (k <= eval.top_k) absl::StrAppendFormat(&s, "  @%d %.3f", k, eval.Precision(k, mu08));
    }
    s += "\n";
  }
  if (!eval.grasps.empty() && max_grasps > 0) {
    absl::StrAppendFormat(&s, "top grasps:\n  %4s %8s %6s %6s %6s  %s\n", "rank", "score", "object",
                          "width", "depth", "result");
    for (size_t i = 0; i < eval.grasps.size() && i < max_grasps; ++i) {
      const GraspRecord& r = eval.grasps[i];
      std::string result;
      if (r.collided) {
        result = "collision";
      } else if (r.empty) {
        result = absl::StrFormat("empty (%d inner points)", r.num_inner_points);
      } else if (!r.contacts_found) {
        result = "no contacts";
      } else if (r.friction > 0) {
        result =
            absl::StrFormat("force closure at mu %.1f (mu* %.3f)", r.friction, r.required_friction);
      } else {
        result = std::isfinite(r.required_friction)
                     ? absl::StrFormat("fails (mu* %.3f)", r.required_friction)
                     : std::string("fails (mu* inf)");
      }
      absl::StrAppendFormat(&s, "  %4d %8.4f %6d %6.3f %6.3f  %s\n", i + 1, r.grasp.score,
                            r.object_id, r.grasp.width, r.grasp.depth, result);
    }
  }
  return s;
}

}  // namespace ngf::eval
