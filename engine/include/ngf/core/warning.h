// Warnings of library code: something went wrong that the library recovered from (a corrupt
// cache that is recomputed, a setting that was clamped), which a user should still see. They go
// to stderr as "ngf: warning: …" unless a handler is installed (a server routes them to its
// log; tests capture them). Thread-safe.
#ifndef NGF_CORE_WARNING_H_
#define NGF_CORE_WARNING_H_

#include <functional>
#include <string>

#include "absl/strings/string_view.h"

namespace ngf {

void Warn(absl::string_view message);

using WarningHandler = std::function<void(const std::string&)>;
// Installs `handler` (null: stderr) and returns the previous one.
WarningHandler SetWarningHandler(WarningHandler handler);

}  // namespace ngf

#endif  // NGF_CORE_WARNING_H_
