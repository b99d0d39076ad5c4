// Helpers the service's handlers share: status conversion, deadline-aware scene locks.
#ifndef NGF_SERVER_SERVICE_COMMON_H_
#define NGF_SERVER_SERVICE_COMMON_H_

#include <grpcpp/grpcpp.h>

#include <chrono>
#include <shared_mutex>
#include <string>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"

namespace ngf::server {

inline grpc::Status ToGrpc(const absl::Status& s) {
  return grpc::Status(static_cast<grpc::StatusCode>(s.code()), std::string(s.message()));
}

// CANCELLED or DEADLINE_EXCEEDED when the call is over; OK while it may still run.
inline absl::Status CallAlive(grpc::CallbackServerContext* ctx, const char* what) {
  if (ctx->IsCancelled()) return absl::CancelledError(absl::StrCat("cancelled ", what));
  if (std::chrono::system_clock::now() >= ctx->deadline()) {
    return absl::DeadlineExceededError(absl::StrCat("deadline passed ", what));
  }
  return absl::OkStatus();
}

// Takes `lock` (a std::unique_lock or std::shared_lock over a shared_timed_mutex, deferred)
// before the call's deadline, polling cancellation every 20 ms.
template <typename Lock>
absl::Status LockForCall(grpc::CallbackServerContext* ctx, Lock& lock, const std::string& scene) {
  const auto deadline = ctx->deadline();
  while (true) {
    if (auto s = CallAlive(ctx, absl::StrCat("waiting for scene '", scene, "'").c_str()); !s.ok()) {
      return s;
    }
    const auto slice = std::chrono::system_clock::now() + std::chrono::milliseconds(20);
    if (lock.try_lock_until(deadline < slice ? deadline : slice)) return absl::OkStatus();
  }
}

inline double MsSince(std::chrono::steady_clock::time_point t) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t).count();
}

}  // namespace ngf::server

#endif  // NGF_SERVER_SERVICE_COMMON_H_
