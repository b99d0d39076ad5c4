#include "ngf/eval/mapping_quality.h"

#include <algorithm>
#include <cmath>

#include "ngf/core/status.h"
#include "ngf/geometry/mesh_ops.h"

namespace ngf::eval {

void ViewQuality::Add(const ViewQuality& o) {
  object_pixels += o.object_pixels;
  depth_abs_sum_m += o.depth_abs_sum_m;
  depth_signed_sum_m += o.depth_signed_sum_m;
  surface_abs_sum_m += o.surface_abs_sum_m;
  interior_pixels += o.interior_pixels;
  interior_abs_sum_m += o.interior_abs_sum_m;
  interior_signed_sum_m += o.interior_signed_sum_m;
  interior_surface_abs_sum_m += o.interior_surface_abs_sum_m;
  grasp_pixels += o.grasp_pixels;
  grasp_abs_sum += o.grasp_abs_sum;
  targets.insert(targets.end(), o.targets.begin(), o.targets.end());
}

double ViewQuality::constant_mae() const {
  if (targets.empty()) return 0;
  std::vector<float> t = targets;
  std::nth_element(t.begin(), t.begin() + t.size() / 2, t.end());
  const float median = t[t.size() / 2];
  double sum = 0;
  for (float x : targets) sum += std::abs(x - median);
  return sum / static_cast<double>(targets.size());
}

absl::StatusOr<ViewQuality> CompareView(const mapping::RenderedView& r, const RgbdFrame& truth,
                                        const FloatImage& target) {
  const int W = truth.depth_m.width(), H = truth.depth_m.height();
  if (r.depth_m.width() != W || r.depth_m.height() != H) {
    return InvalidArgument("rendered view is ", r.depth_m.width(), "x", r.depth_m.height(),
                           ", truth is ", W, "x", H);
  }
  if (truth.label.empty()) return InvalidArgument("truth frame has no labels");
  if (!target.empty() && (target.width() != W || target.height() != H)) {
    return InvalidArgument("graspness target is ", target.width(), "x", target.height(),
                           ", truth is ", W, "x", H);
  }
  ViewQuality q;
  for (int v = 0; v < H; ++v) {
    for (int u = 0; u < W; ++u) {
      const float d = truth.depth_m.at(u, v);
      if (!(d > 0)) continue;
      if (truth.label.at(u, v) > 0) {
        const double e = r.depth_m.at(u, v) - d;
        const double es = r.surface_depth_m.empty() ? 0.0 : r.surface_depth_m.at(u, v) - d;
        q.depth_abs_sum_m += std::abs(e);
        q.depth_signed_sum_m += e;
        q.surface_abs_sum_m += std::abs(es);
        ++q.object_pixels;
        bool interior = u > 0 && v > 0 && u + 1 < W && v + 1 < H;
        for (int dv = -1; dv <= 1 && interior; ++dv) {
          for (int du = -1; du <= 1 && interior; ++du) {
            interior = truth.label.at(u + du, v + dv) > 0 &&
                       std::abs(truth.depth_m.at(u + du, v + dv) - d) < 0.01f;
          }
        }
        if (interior) {
          q.interior_abs_sum_m += std::abs(e);
          q.interior_signed_sum_m += e;
          q.interior_surface_abs_sum_m += std::abs(es);
          ++q.interior_pixels;
        }
      }
      if (!target.empty()) {
        q.grasp_abs_sum += std::abs(r.graspness.at(u, v) - target.at(u, v));
        q.targets.push_back(target.at(u, v));
        ++q.grasp_pixels;
      }
    }
  }
  return q;
}

namespace {

// Mean distance and 5 mm ratio of surface samples of `from` to the scene `to`.
void Distances(const TriangleMesh& from, const geometry::RayScene& to, size_t n, Rng* rng,
               double* mean, double* ratio) {
  const std::vector<geometry::SurfaceSample> s = geometry::SampleSurface(from, n, rng);
  std::vector<Vec3f> p(s.size());
  for (size_t i = 0; i < s.size(); ++i) p[i] = s[i].point;
  geometry::ClosestPoints cp;
  to.ComputeClosestPoints(p, &cp, 1.0f);
  double sum = 0;
  size_t within = 0;
  for (float d : cp.distance) {
    const float dd = std::isfinite(d) ? d : 1.0f;
    sum += dd;
    within += dd <= 0.005f;
  }
  *mean = p.empty() ? 0 : sum / static_cast<double>(p.size());
  *ratio = p.empty() ? 0 : static_cast<double>(within) / static_cast<double>(p.size());
}

}  // namespace

absl::StatusOr<MeshQuality> CompareMeshes(const TriangleMesh& mesh, const geometry::RayScene& truth,
                                          const TriangleMesh& truth_objects, size_t n, Rng* rng) {
  if (mesh.num_faces() == 0) return InvalidArgument("reconstructed mesh has no faces");
  if (truth_objects.num_faces() == 0) return InvalidArgument("true object mesh has no faces");
  MeshQuality q;
  Distances(mesh, truth, n, rng, &q.accuracy_mean_m, &q.accuracy_ratio_5mm);
  auto shared = std::make_shared<const TriangleMesh>(mesh);
  NGF_ASSIGN_OR_RETURN(auto rec, geometry::RayScene::FromMesh(shared));
  Distances(truth_objects, *rec, n, rng, &q.completion_mean_m, &q.completion_ratio_5mm);
  q.samples = static_cast<int64_t>(n);
  return q;
}

}  // namespace ngf::eval
