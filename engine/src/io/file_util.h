// Small helpers shared by the io module's parsers (internal).
#ifndef NGF_SRC_IO_FILE_UTIL_H_
#define NGF_SRC_IO_FILE_UTIL_H_

#include <string>
#include <string_view>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"

namespace ngf::io::internal {

// Debian's abseil has its own string_view type; StrCat needs this conversion.
inline absl::string_view Av(std::string_view s) { return absl::string_view(s.data(), s.size()); }

// Formats a size list as "(256,4,4)", "(5,)" or "()".
std::string ShapeString(const size_t* dims, size_t n);

// Appends code point `cp` (≤ 0x10FFFF) to `out` as UTF-8.
void AppendUtf8(uint32_t cp, std::string* out);

}  // namespace ngf::io::internal

#endif  // NGF_SRC_IO_FILE_UTIL_H_
