// Status helpers over absl::Status. Library code returns absl::Status or
// absl::StatusOr<T>; every message names what was wrong and with which value.
#ifndef NGF_CORE_STATUS_H_
#define NGF_CORE_STATUS_H_

#include <utility>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/strings/str_cat.h"

// Returns from the enclosing function if `expr` (an absl::Status) is not OK.
#define NGF_RETURN_IF_ERROR(expr)              \
  do {                                         \
    ::absl::Status _ngf_status = (expr);       \
    if (!_ngf_status.ok()) return _ngf_status; \
  } while (0)

#define NGF_STATUS_CONCAT_INNER_(a, b) a##b
#define NGF_STATUS_CONCAT_(a, b) NGF_STATUS_CONCAT_INNER_(a, b)

// `lhs = value of expr` or returns its error. `lhs` may declare a variable:
//   NGF_ASSIGN_OR_RETURN(auto mesh, ReadPly(path));
#define NGF_ASSIGN_OR_RETURN(lhs, expr) \
  NGF_ASSIGN_OR_RETURN_IMPL_(NGF_STATUS_CONCAT_(_ngf_statusor_, __LINE__), lhs, expr)
#define NGF_ASSIGN_OR_RETURN_IMPL_(tmp, lhs, expr) \
  auto tmp = (expr);                               \
  if (!tmp.ok()) return std::move(tmp).status();   \
  lhs = std::move(tmp).value()

namespace ngf {

// Shorthands that build the message with absl::StrCat.
template <typename... Args>
absl::Status InvalidArgument(const Args&... args) {
  return absl::InvalidArgumentError(absl::StrCat(args...));
}
template <typename... Args>
absl::Status NotFound(const Args&... args) {
  return absl::NotFoundError(absl::StrCat(args...));
}
template <typename... Args>
absl::Status DataLoss(const Args&... args) {
  return absl::DataLossError(absl::StrCat(args...));
}
template <typename... Args>
absl::Status OutOfRange(const Args&... args) {
  return absl::OutOfRangeError(absl::StrCat(args...));
}
template <typename... Args>
absl::Status FailedPrecondition(const Args&... args) {
  return absl::FailedPreconditionError(absl::StrCat(args...));
}
template <typename... Args>
absl::Status Internal(const Args&... args) {
  return absl::InternalError(absl::StrCat(args...));
}

// Prefixes the message of a non-OK status with `context` ("reading x.ply: ...").
absl::Status Annotate(const absl::Status& status, absl::string_view context);

}  // namespace ngf

#endif  // NGF_CORE_STATUS_H_
