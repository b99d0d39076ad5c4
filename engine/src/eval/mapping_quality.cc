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

// Distances (≤ 1 m, a miss counts 1 m) of points to the scene `to`.
std::vector<float> PointDistances(absl::Span<const Vec3f> p, const geometry::RayScene& to) {
  geometry::ClosestPoints cp;
  to.ComputeClosestPoints(p, &cp, 1.0f);
  std::vector<float> d(p.size());
  for (size_t i = 0; i < p.size(); ++i)
    d[i] = std::isfinite(cp.distance[i]) ? cp.distance[i] : 1.0f;
  return d;
}

// Mean and 5 mm ratio of the distances d[i] with keep[i] (all if keep is empty).
void Summarise(const std::vector<float>& d, const std::vector<bool>& keep, double* mean,
               double* ratio, int64_t* count = nullptr) {
  double sum = 0;
  size_t within = 0, n = 0;
  for (size_t i = 0; i < d.size(); ++i) {
    if (!keep.empty() && !keep[i]) continue;
    sum += d[i];
    within += d[i] <= 0.005f;
    ++n;
  }
  *mean = n ? sum / static_cast<double>(n) : 0;
  *ratio = n ? static_cast<double>(within) / static_cast<double>(n) : 0;
  if (count != nullptr) *count = static_cast<int64_t>(n);
}

}  // namespace

std::vector<bool> VisibleFromCameras(absl::Span<const Vec3f> points,
                                     absl::Span<const Vec3f> normals,
                                     const geometry::RayScene& scene,
                                     absl::Span<const ObservingCamera> cameras) {
  std::vector<bool> seen(points.size(), false);
  std::vector<size_t> idx;
  std::vector<Vec3f> o, d;
  geometry::RayHits hits;
  for (const ObservingCamera& cam : cameras) {
    const SE3 T_C_W = cam.T_W_C.inverse();
    const Vec3d c = cam.T_W_C.t();
    const CameraIntrinsics& K = cam.intrinsics;
    idx.clear();
    o.clear();
    d.clear();
    for (size_t i = 0; i < points.size(); ++i) {
      if (seen[i]) continue;
      const Vec3d p = points[i].cast<double>();
      const Vec3d to_cam = c - p;
      if (normals[i].cast<double>().dot(to_cam) <= 0) continue;  // back-facing
      const Vec3d pc = T_C_W * p;
      if (!(pc.z() > 0)) continue;
      const double u = K.fx * pc.x() / pc.z() + K.cx, v = K.fy * pc.y() / pc.z() + K.cy;
      if (u < -0.5 || v < -0.5 || u >= K.width - 0.5 || v >= K.height - 0.5) continue;
      // From 0.5 mm off the surface towards the camera (t in units of the full segment).
      idx.push_back(i);
      o.push_back(points[i] + 5e-4f * normals[i]);
      d.push_back(to_cam.cast<float>());
    }
    if (idx.empty()) continue;
    scene.CastRays(o, d, &hits, 0.0f, 0.999f);
    for (size_t k = 0; k < idx.size(); ++k) {
      if (!hits.hit(k)) seen[idx[k]] = true;
    }
  }
  return seen;
}

std::vector<bool> OnTable(absl::Span<const Vec3f> points, absl::Span<const Vec3f> normals,
                          float table_top_z, float gap_m) {
  std::vector<bool> on(points.size(), false);
  for (size_t i = 0; i < std::min(points.size(), normals.size()); ++i) {
    on[i] = std::abs(points[i].z() - table_top_z) <= gap_m && normals[i].z() < -0.5f;
  }
  return on;
}

absl::StatusOr<MeshQuality> CompareMeshes(const TriangleMesh& mesh, const geometry::RayScene& truth,
                                          const TriangleMesh& truth_objects, size_t n, Rng* rng,
                                          absl::Span<const ObservingCamera> cameras) {
  if (mesh.num_faces() == 0) return InvalidArgument("reconstructed mesh has no faces");
  if (truth_objects.num_faces() == 0) return InvalidArgument("true object mesh has no faces");
  MeshQuality q;
  std::vector<Vec3f> p, nrm;
  auto sample = [&](const TriangleMesh& m) {
    const std::vector<geometry::SurfaceSample> s = geometry::SampleSurface(m, n, rng);
    p.resize(s.size());
    nrm.resize(s.size());
    for (size_t i = 0; i < s.size(); ++i) {
      p[i] = s[i].point;
      nrm[i] = s[i].normal;
    }
  };
  sample(mesh);
  const std::vector<float> accuracy = PointDistances(p, truth);
  Summarise(accuracy, {}, &q.accuracy_mean_m, &q.accuracy_ratio_5mm);
  auto shared = std::make_shared<const TriangleMesh>(mesh);
  NGF_ASSIGN_OR_RETURN(auto rec, geometry::RayScene::FromMesh(shared));
  if (!cameras.empty()) {
    Summarise(accuracy, VisibleFromCameras(p, nrm, *rec, cameras), &q.visible_accuracy_mean_m,
              &q.visible_accuracy_ratio_5mm, &q.visible_accuracy_samples);
  }
  sample(truth_objects);
  const std::vector<float> completion = PointDistances(p, *rec);
  Summarise(completion, {}, &q.completion_mean_m, &q.completion_ratio_5mm);
  std::vector<bool> free = OnTable(p, nrm);
  free.flip();
  Summarise(completion, free, &q.free_completion_mean_m, &q.free_completion_ratio_5mm,
            &q.free_samples);
  if (!cameras.empty()) {
    Summarise(completion, VisibleFromCameras(p, nrm, truth, cameras), &q.visible_completion_mean_m,
              &q.visible_completion_ratio_5mm, &q.visible_samples);
  }
  q.samples = static_cast<int64_t>(n);
  return q;
}

}  // namespace ngf::eval
