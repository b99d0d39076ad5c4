// libFuzzer target: request validation and frame decoding of ngf-server (ngf/api/proto_convert.h).
// The first byte picks the message; the rest is its protobuf encoding (or, for 4, a JPEG).
// Whatever parses goes through the server's checks; an accepted frame must be what its
// request says (size, finite non-negative depth, a rigid pose).
#include <cmath>
#include <cstdlib>
#include <string>

#include "ngf/api/proto_convert.h"

namespace {

using namespace ngf;

constexpr api::FrameLimits kLimits{256 * 256};

void Observe(const std::string& bytes) {
  v1::ObserveRequest req;
  if (!req.ParseFromString(bytes)) return;
  auto frame = api::DecodeObserve(req, kLimits);
  if (!frame.ok()) return;
  if (frame->depth_m.width() != static_cast<int>(req.intrinsics().width()) ||
      frame->depth_m.height() != static_cast<int>(req.intrinsics().height()) ||
      !frame->Validate().ok()) {
    std::abort();
  }
  for (float z : frame->depth_m.vector()) {
    if (!std::isfinite(z) || z < 0) std::abort();
  }
}

void Create(const std::string& bytes) {
  v1::CreateSceneRequest req;
  if (!req.ParseFromString(bytes)) return;
  (void)api::ValidateSceneId(req.scene_id(), "scene_id");
  if (auto b = api::FromProto(req.bounds(), "bounds"); b.ok() && b->IsEmpty()) std::abort();
  (void)api::FromProto(req.intrinsics(), "intrinsics", kLimits);
}

void Pose(const std::string& bytes) {
  v1::Transform t;
  if (!t.ParseFromString(bytes)) return;
  auto T = api::FromProto(t, "T");
  if (T.ok() && !SE3::FromMatrix(T->matrix()).ok()) std::abort();
}

void GraspRow(const std::string& bytes) {
  v1::Grasp g;
  if (!g.ParseFromString(bytes)) return;
  auto grasp = api::FromProto(g, "grasp");
  if (grasp.ok() && std::abs(grasp->R.determinant() - 1) > 1e-6) std::abort();
}

void Jpeg(const std::string& bytes) {
  v1::ColorImage c;
  c.set_width(32);
  c.set_height(24);
  c.set_encoding(v1::COLOR_JPEG);
  c.set_data(bytes);
  CameraIntrinsics K;
  K.width = 32;
  K.height = 24;
  K.fx = K.fy = 30;
  K.cx = 16;
  K.cy = 12;
  auto rgb = api::DecodeColor(c, K, "color");
  if (rgb.ok() && (rgb->width() != 32 || rgb->height() != 24 || rgb->channels() != 3)) {
    std::abort();
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size == 0) return 0;
  const std::string bytes(reinterpret_cast<const char*>(data) + 1, size - 1);
  switch (data[0] % 5) {
    case 0:
      Observe(bytes);
      break;
    case 1:
      Create(bytes);
      break;
    case 2:
      Pose(bytes);
      break;
    case 3:
      GraspRow(bytes);
      break;
    default:
      Jpeg(bytes);
      break;
  }
  return 0;
}
