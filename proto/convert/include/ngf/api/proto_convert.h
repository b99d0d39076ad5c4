// Conversions between the API's messages (proto/ngf/v1/ngf.proto) and the engine's types,
// with the checks every request field gets: sizes against the bytes present before anything
// is allocated, every number range-checked, poses rigid. Errors are InvalidArgument naming the
// field by its path in the request (e.g. "observe.depth.width") and the value.
//
// Thread safety: pure functions.
#ifndef NGF_API_PROTO_CONVERT_H_
#define NGF_API_PROTO_CONVERT_H_

#include <cstdint>
#include <string>

#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"
#include "ngf/core/bounds.h"
#include "ngf/core/image.h"
#include "ngf/core/intrinsics.h"
#include "ngf/core/rgbd_frame.h"
#include "ngf/core/se3.h"
#include "ngf/grasp/grasp.h"
#include "ngf/v1/ngf.pb.h"

namespace ngf::api {

// Limits on what one request may carry.
struct FrameLimits {
  int64_t max_pixels = 4096 * 4096;  // per image (width · height)
};

// A 16-value row-major rigid transform.
absl::StatusOr<SE3> FromProto(const v1::Transform& t, absl::string_view field);
void ToProto(const SE3& T, v1::Transform* out);

// Intrinsics: width and height in [1, 8192] and within `limits`, then CameraIntrinsics'
// own checks (focal lengths, principal point).
absl::StatusOr<CameraIntrinsics> FromProto(const v1::Intrinsics& k, absl::string_view field,
                                           const FrameLimits& limits = {});
void ToProto(const CameraIntrinsics& K, v1::Intrinsics* out);

// A non-empty, finite box with min < max on every axis, each side at most 10 m.
absl::StatusOr<Bounds3f> FromProto(const v1::Bounds& b, absl::string_view field);
void ToProto(const Bounds3f& b, v1::Bounds* out);

// Depth in metres of `d`, which must be `K`'s size: raw Z16 / F32 of exactly the bytes of
// its size, or a 16-bit PNG of that size (its header checked before decoding).
absl::StatusOr<DepthImage> DecodeDepth(const v1::DepthImage& d, const CameraIntrinsics& K,
                                       absl::string_view field);
// RGB of `c` (empty when c has no data and no encoding), `K`'s size.
absl::StatusOr<ColorImage> DecodeColor(const v1::ColorImage& c, const CameraIntrinsics& K,
                                       absl::string_view field);

// The whole frame of an ObserveRequest; `field` is the request's name in errors ("observe").
absl::StatusOr<RgbdFrame> DecodeObserve(const v1::ObserveRequest& req, const FrameLimits& limits,
                                        absl::string_view field = "observe");

// Engine images as messages (raw little-endian encodings).
void ToProto(const DepthImage& depth_m, v1::DepthImage* out);  // DEPTH_RAW_F32
void ToProto(const ColorImage& rgb, v1::ColorImage* out);      // COLOR_RAW_RGB8
void ToProto(const FloatImage& image, v1::FloatImage* out);

void ToProto(const grasp::Grasp& g, v1::Grasp* out);
// 9 rotation and 3 translation values, all finite; the rotation re-orthonormalised (float32 on
// the wire) and refused when reflected.
absl::StatusOr<grasp::Grasp> FromProto(const v1::Grasp& g, absl::string_view field);

// OK for 1–64 characters of [A-Za-z0-9_.-] not starting with '.': ids become file names in
// the state directory, so nothing else passes.
absl::Status ValidateSceneId(absl::string_view id, absl::string_view field);

}  // namespace ngf::api

#endif  // NGF_API_PROTO_CONVERT_H_
