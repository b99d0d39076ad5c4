#include "ngf/server/server_config.h"

#include <cmath>

#include "absl/strings/str_cat.h"

namespace ngf::server {

absl::Status ServerConfig::Validate() const {
  const auto bad = [](const char* field, const auto& v, const char* want) {
    return absl::InvalidArgumentError(absl::StrCat(field, ": ", v, " ", want));
  };
  if (address.empty()) return absl::InvalidArgumentError("address: empty");
  if (workers < 1 || workers > 256) return bad("workers", workers, "not in [1, 256]");
  if (max_scenes < 1 || max_scenes > 100000)
    return bad("max_scenes", max_scenes, "not in [1, 100000]");
  if (max_scene_bytes < (1 << 20)) return bad("max_scene_bytes", max_scene_bytes, "is under 1 MiB");
  if (max_image_pixels < 1 || max_image_pixels > 8192LL * 8192) {
    return bad("max_image_pixels", max_image_pixels, "not in [1, 8192²]");
  }
  if (max_receive_bytes < (4 << 20)) {
    return bad("max_receive_bytes", max_receive_bytes, "is under gRPC's 4 MiB default");
  }
  if (tls_cert_file.empty() != tls_key_file.empty()) {
    return absl::InvalidArgumentError(
        "tls: give both the certificate and the key file, or neither");
  }
  if (!std::isfinite(shutdown_grace_s) || shutdown_grace_s < 0 || shutdown_grace_s > 3600) {
    return bad("shutdown_grace_s", shutdown_grace_s, "not in [0, 3600]");
  }
  return absl::OkStatus();
}

}  // namespace ngf::server
