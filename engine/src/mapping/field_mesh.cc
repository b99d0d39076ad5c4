#include "ngf/mapping/field_mesh.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>

#include "ngf/core/colormap.h"
#include "ngf/core/status.h"
#include "ngf/core/timer.h"
#include "ngf/geometry/mesh_ops.h"

namespace ngf::mapping {
namespace {

// A keyframe camera reduced to what the visibility test needs.
struct CullCamera {
  Eigen::Matrix3f R_C_W;
  Vec3f t_C_W;
  float fx, fy, cx, cy;
  int width, height;
};

bool Sees(const CullCamera& c, const Vec3f& p_W) {
  const Vec3f p = c.R_C_W * p_W + c.t_C_W;
  if (!(p.z() > 0)) return false;
  const float u = c.fx * p.x() / p.z() + c.cx;
  const float v = c.fy * p.y() / p.z() + c.cy;
  // Pixel centres are integers, so the image covers [−0.5, size − 0.5).
  return u >= -0.5f && u < c.width - 0.5f && v >= -0.5f && v < c.height - 0.5f;
}

// Keeps the faces whose three vertices are seen; drops unused vertices.
int64_t CullUnseen(absl::Span<const Keyframe> keyframes, TriangleMesh* mesh) {
  std::vector<CullCamera> cams;
  for (const Keyframe& kf : keyframes) {
    const SE3 T_C_W = kf.T_W_C.inverse();
    const CameraIntrinsics& K = kf.intrinsics;
    cams.push_back({T_C_W.R().cast<float>(), T_C_W.t().cast<float>(), static_cast<float>(K.fx),
                    static_cast<float>(K.fy), static_cast<float>(K.cx), static_cast<float>(K.cy),
                    K.width, K.height});
  }
  const size_t nv = mesh->vertices.size();
  std::vector<uint8_t> seen(nv, 0);
  tbb::parallel_for(tbb::blocked_range<size_t>(0, nv, 1024), [&](const auto& r) {
    for (size_t i = r.begin(); i != r.end(); ++i) {
      for (const CullCamera& c : cams) {
        if (Sees(c, mesh->vertices[i])) {
          seen[i] = 1;
          break;
        }
      }
    }
  });
  std::vector<Triangle> kept;
  kept.reserve(mesh->faces.size());
  for (const Triangle& f : mesh->faces) {
    if (seen[f[0]] && seen[f[1]] && seen[f[2]]) kept.push_back(f);
  }
  const int64_t culled = static_cast<int64_t>(mesh->faces.size() - kept.size());
  // Renumber the used vertices in their original order.
  std::vector<uint32_t> remap(nv, UINT32_MAX);
  for (const Triangle& f : kept) {
    for (uint32_t v : f) remap[v] = 0;
  }
  uint32_t next = 0;
  std::vector<Vec3f> vertices;
  for (size_t i = 0; i < nv; ++i) {
    if (remap[i] == UINT32_MAX) continue;
    remap[i] = next++;
    vertices.push_back(mesh->vertices[i]);
  }
  for (Triangle& f : kept) {
    for (uint32_t& v : f) v = remap[v];
  }
  mesh->vertices = std::move(vertices);
  mesh->faces = std::move(kept);
  mesh->normals.clear();
  mesh->colors.clear();
  mesh->vertex_scalars.clear();
  return culled;
}

uint8_t ToByte(float x) {
  return static_cast<uint8_t>(std::lround(std::clamp(x, 0.0f, 1.0f) * 255.0f));
}

}  // namespace

absl::Status FieldMeshConfig::Validate() const {
  if (!(voxel_size_m > 0) || !std::isfinite(voxel_size_m)) {
    return InvalidArgument("mesh voxel_size_m must be finite and > 0, got ", voxel_size_m);
  }
  if (coarse_factor < 1 || coarse_factor > 16) {
    return InvalidArgument("mesh coarse_factor must be in [1, 16], got ", coarse_factor);
  }
  return absl::OkStatus();
}

geometry::ScalarFieldFn FieldTsdfFn(const field::FoldedBranch& geometry) {
  return [&geometry](absl::Span<const Vec3f> p, absl::Span<float> s) { geometry.Evaluate(p, s); };
}

absl::StatusOr<TriangleMesh> ExtractFieldMesh(const field::NeuralGraspnessField& field,
                                              absl::Span<const Keyframe> keyframes,
                                              const FieldMeshConfig& config, FieldMeshStats* stats,
                                              const field::FoldedBranch* folded_geometry) {
  NGF_RETURN_IF_ERROR(config.Validate());
  FieldMeshStats st;
  Timer total;
  field::FoldedBranch local;
  if (folded_geometry == nullptr) {
    local.Update(field, field::kGeometryBranch);
    folded_geometry = &local;
  }
  // 1. Near-surface marching cubes on the TSDF (tanh, units of τ: the default
  //    Lipschitz bound 25 /m of NearSurfaceOptions is 1/τ for τ = 0.04 m).
  const geometry::ScalarFieldFn tsdf = FieldTsdfFn(*folded_geometry);
  geometry::NearSurfaceOptions mc;
  mc.coarse_factor = config.coarse_factor;
  NGF_ASSIGN_OR_RETURN(
      TriangleMesh mesh,
      geometry::MarchingCubesNearSurface(tsdf, field.bounds_W(), config.voxel_size_m, mc, &st.mc));
  st.mc_ms = total.ElapsedMs();

  // 2. Cull what no keyframe saw.
  if (config.cull_unobserved && !keyframes.empty()) {
    Timer t;
    st.culled_faces = CullUnseen(keyframes, &mesh);
    st.cull_ms = t.ElapsedMs();
  }

  // 3. Vertex attributes from the field.
  Timer t_attr;
  const size_t nv = mesh.vertices.size();
  std::vector<float> grasp(nv), rgb(3 * nv);
  tbb::parallel_for(tbb::blocked_range<size_t>(0, nv, 4 * field::kMaxTile), [&](const auto& r) {
    field::FieldWorkspace& ws = field::ThreadLocalWorkspace();
    for (size_t lo = r.begin(); lo < r.end(); lo += field::kMaxTile) {
      const size_t n = std::min<size_t>(field::kMaxTile, r.end() - lo);
      field.Forward(
          absl::MakeConstSpan(mesh.vertices).subspan(lo, n), field::kColor | field::kGraspness, ws,
          {{}, absl::MakeSpan(rgb).subspan(3 * lo, 3 * n), absl::MakeSpan(grasp).subspan(lo, n)});
    }
  });
  mesh.colors.resize(nv);
  for (size_t i = 0; i < nv; ++i) {
    mesh.colors[i] = {ToByte(rgb[3 * i]), ToByte(rgb[3 * i + 1]), ToByte(rgb[3 * i + 2])};
  }
  mesh.vertex_scalars.clear();
  mesh.vertex_scalars.emplace_back(kGraspnessProperty, std::move(grasp));
  geometry::ComputeVertexNormals(&mesh);
  st.attributes_ms = t_attr.ElapsedMs();
  st.vertices = static_cast<int64_t>(mesh.num_vertices());
  st.faces = static_cast<int64_t>(mesh.num_faces());
  st.total_ms = total.ElapsedMs();
  if (stats != nullptr) *stats = st;
  return mesh;
}

Rgb8 GraspnessColor(float g) {
  if (std::isnan(g)) return {128, 128, 128};
  return TurboColor(g);
}

absl::StatusOr<TriangleMesh> ColorByGraspness(const TriangleMesh& mesh) {
  const std::vector<float>* g = mesh.FindScalar(kGraspnessProperty);
  if (g == nullptr) {
    return InvalidArgument("mesh has no \"", kGraspnessProperty, "\" vertex property");
  }
  TriangleMesh out = mesh;
  out.colors.resize(out.num_vertices());
  for (size_t i = 0; i < out.num_vertices(); ++i) out.colors[i] = GraspnessColor((*g)[i]);
  return out;
}

}  // namespace ngf::mapping
