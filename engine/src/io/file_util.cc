#include "file_util.h"

#include <cerrno>
#include <cstdio>
#include <cstring>

#include "absl/strings/str_cat.h"
#include "ngf/core/status.h"

namespace ngf::io::internal {

absl::StatusOr<std::string> ReadFileToString(const std::string& path) {
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (f == nullptr) {
    const int err = errno;
    if (err == ENOENT) return NotFound(path, ": file not found");
    return absl::UnavailableError(absl::StrCat(path, ": cannot open: ", std::strerror(err)));
  }
  std::string data;
  if (std::fseek(f, 0, SEEK_END) == 0) {
    const long size = std::ftell(f);
    if (size > 0) data.reserve(static_cast<size_t>(size));
    std::fseek(f, 0, SEEK_SET);
  }
  char buf[1 << 16];
  while (true) {
    const size_t n = std::fread(buf, 1, sizeof(buf), f);
    data.append(buf, n);
    if (n < sizeof(buf)) break;
  }
  const bool failed = std::ferror(f) != 0;
  std::fclose(f);
  if (failed) return DataLoss(path, ": read error");
  return data;
}

absl::Status WriteStringToFile(const std::string& path, std::string_view data) {
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (f == nullptr) {
    const int err = errno;
    return absl::UnavailableError(
        absl::StrCat(path, ": cannot open for writing: ", std::strerror(err)));
  }
  const size_t written = data.empty() ? 0 : std::fwrite(data.data(), 1, data.size(), f);
  const bool close_failed = std::fclose(f) != 0;
  if (written != data.size() || close_failed) {
    return absl::DataLossError(
        absl::StrCat(path, ": write failed after ", written, " of ", data.size(), " bytes"));
  }
  return absl::OkStatus();
}

std::string ShapeString(const size_t* dims, size_t n) {
  std::string s = "(";
  for (size_t i = 0; i < n; ++i) {
    if (i > 0) s += ",";
    absl::StrAppend(&s, dims[i]);
  }
  if (n == 1) s += ",";
  s += ")";
  return s;
}

}  // namespace ngf::io::internal
