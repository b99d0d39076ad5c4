#include "ngf/io/sdf_file.h"

#include <charconv>
#include <cmath>
#include <system_error>

#include "absl/strings/str_cat.h"
#include "file_util.h"
#include "ngf/core/status.h"
#include "ngf/io/file.h"

namespace ngf::io {
namespace {

using internal::Av;

bool IsSpace(char c) {
  return c == ' ' || c == '\t' || c == '\n' || c == '\r' || c == '\v' || c == '\f';
}

// Whitespace-separated tokens of the file, read one at a time.
class Tokens {
 public:
  explicit Tokens(std::string_view text) : text_(text) {}
  // The next token; empty at the end of the text.
  std::string_view Next() {
    while (pos_ < text_.size() && IsSpace(text_[pos_])) ++pos_;
    const size_t begin = pos_;
    while (pos_ < text_.size() && !IsSpace(text_[pos_])) ++pos_;
    return text_.substr(begin, pos_ - begin);
  }
  size_t remaining() const { return text_.size() - pos_; }

 private:
  std::string_view text_;
  size_t pos_ = 0;
};

// Quotes at most 32 characters of a token for an error message.
std::string Quote(std::string_view token) {
  if (token.empty()) return "end of file";
  if (token.size() > 32) return absl::StrCat("'", Av(token.substr(0, 32)), "...'");
  return absl::StrCat("'", Av(token), "'");
}

absl::Status ParseInt(std::string_view token, const std::string& name, const std::string& field,
                      int* out) {
  const auto r = std::from_chars(token.data(), token.data() + token.size(), *out);
  if (token.empty() || r.ec != std::errc() || r.ptr != token.data() + token.size()) {
    return InvalidArgument(name, ": ", field, " must be an integer, got ", Quote(token));
  }
  return absl::OkStatus();
}

absl::Status ParseFinite(std::string_view token, const std::string& name, const std::string& field,
                         double* out) {
  // Python's float() also takes a leading '+'; from_chars does not.
  if (!token.empty() && token[0] == '+') token.remove_prefix(1);
  const auto r = std::from_chars(token.data(), token.data() + token.size(), *out);
  if (token.empty() || r.ec != std::errc() || r.ptr != token.data() + token.size()) {
    return InvalidArgument(name, ": ", field, " must be a number, got ", Quote(token));
  }
  if (!std::isfinite(*out)) {
    return InvalidArgument(name, ": ", field, " must be finite, got ", Quote(token));
  }
  return absl::OkStatus();
}

void AppendNumber(double v, std::string* out) {
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof(buf), v, std::chars_format::general, 6);
  out->append(buf, r.ptr);
}

}  // namespace

absl::StatusOr<SdfGrid> ParseSdf(std::string_view text, const std::string& name) {
  Tokens tokens(text);
  SdfGrid grid;
  for (int a = 0; a < 3; ++a) {
    NGF_RETURN_IF_ERROR(
        ParseInt(tokens.Next(), name, absl::StrCat("dims[", a, "]"), &grid.dims[a]));
    if (grid.dims[a] < 1 || grid.dims[a] > kMaxSdfDim) {
      return InvalidArgument(name, ": dims[", a, "] = ", grid.dims[a], " is outside [1, ",
                             kMaxSdfDim, "]");
    }
  }
  const size_t n = grid.num_nodes();
  if (n > kMaxSdfNodes) {
    return InvalidArgument(name, ": dims ", grid.dims.x(), "x", grid.dims.y(), "x", grid.dims.z(),
                           " = ", n, " nodes exceeds ", kMaxSdfNodes);
  }
  for (int a = 0; a < 3; ++a) {
    NGF_RETURN_IF_ERROR(
        ParseFinite(tokens.Next(), name, absl::StrCat("origin[", a, "]"), &grid.origin[a]));
  }
  NGF_RETURN_IF_ERROR(ParseFinite(tokens.Next(), name, "dx", &grid.dx));
  if (!(grid.dx > 0)) return InvalidArgument(name, ": dx = ", grid.dx, " must be > 0");
  // Each value takes at least two bytes ("0" and a separator, the last one only one).
  if (tokens.remaining() + 1 < 2 * n) {
    return InvalidArgument(name, ": dims ", grid.dims.x(), "x", grid.dims.y(), "x", grid.dims.z(),
                           " need ", n, " values, but only ", tokens.remaining(),
                           " bytes follow the header");
  }
  grid.values.resize(n);
  for (size_t i = 0; i < n; ++i) {
    NGF_RETURN_IF_ERROR(
        ParseFinite(tokens.Next(), name, absl::StrCat("value ", i), &grid.values[i]));
  }
  const std::string_view extra = tokens.Next();
  if (!extra.empty()) {
    return InvalidArgument(name, ": text after the ", n, " values: ", Quote(extra));
  }
  return grid;
}

absl::StatusOr<SdfGrid> ReadSdf(const std::string& path) {
  NGF_ASSIGN_OR_RETURN(const std::string text, ReadFile(path));
  return ParseSdf(text, path);
}

std::string FormatSdf(const SdfGrid& grid) {
  std::string out;
  out.reserve(64 + grid.values.size() * 12);
  absl::StrAppend(&out, grid.dims.x(), " ", grid.dims.y(), " ", grid.dims.z(), "\n");
  for (int a = 0; a < 3; ++a) {
    AppendNumber(grid.origin[a], &out);
    out += a < 2 ? ' ' : '\n';
  }
  AppendNumber(grid.dx, &out);
  out += '\n';
  for (double v : grid.values) {
    AppendNumber(v, &out);
    out += '\n';
  }
  return out;
}

absl::Status WriteSdf(const std::string& path, const SdfGrid& grid) {
  const absl::Status valid = grid.Validate();
  if (!valid.ok()) return Annotate(valid, path);
  return WriteFileAtomic(path, FormatSdf(grid));
}

}  // namespace ngf::io
