#include "ngf/cli/args.h"

#include <cerrno>
#include <cstdlib>

#include "absl/strings/numbers.h"
#include "absl/strings/str_join.h"
#include "absl/strings/str_split.h"
#include "ngf/core/status.h"

namespace ngf::cli {

Args Args::Parse(int argc, char** argv, int first, const std::set<std::string>& boolean_flags) {
  std::vector<std::string> words;
  for (int i = first; i < argc; ++i) words.emplace_back(argv[i]);
  return FromVector(words, boolean_flags);
}

Args Args::FromVector(const std::vector<std::string>& words,
                      const std::set<std::string>& boolean_flags) {
  Args a;
  for (size_t i = 0; i < words.size(); ++i) {
    const std::string& w = words[i];
    if (w.size() > 2 && w.rfind("--", 0) == 0) {
      const std::string body = w.substr(2);
      const size_t eq = body.find('=');
      if (eq != std::string::npos) {
        a.flags_[body.substr(0, eq)] = body.substr(eq + 1);
      } else if (boolean_flags.count(body) == 0 && i + 1 < words.size() &&
                 words[i + 1].rfind("--", 0) != 0) {
        a.flags_[body] = words[++i];
      } else {
        a.flags_[body] = "true";
      }
    } else {
      a.positional_.push_back(w);
    }
  }
  return a;
}

bool Args::GetBool(const std::string& key) const {
  auto it = flags_.find(key);
  return it != flags_.end() && it->second != "false" && it->second != "0";
}

std::string Args::GetString(const std::string& key, const std::string& fallback) const {
  auto it = flags_.find(key);
  return it == flags_.end() ? fallback : it->second;
}

absl::StatusOr<int64_t> Args::GetInt(const std::string& key, int64_t fallback) const {
  auto it = flags_.find(key);
  if (it == flags_.end()) return fallback;
  int64_t v;
  if (!absl::SimpleAtoi(it->second, &v)) {
    return InvalidArgument("--", key, " expects an integer, got '", it->second, "'");
  }
  return v;
}

absl::StatusOr<double> Args::GetDouble(const std::string& key, double fallback) const {
  auto it = flags_.find(key);
  if (it == flags_.end()) return fallback;
  double v;
  if (!absl::SimpleAtod(it->second, &v)) {
    return InvalidArgument("--", key, " expects a number, got '", it->second, "'");
  }
  return v;
}

absl::StatusOr<std::vector<int>> Args::GetIntList(const std::string& key,
                                                  const std::vector<int>& fallback) const {
  auto it = flags_.find(key);
  if (it == flags_.end()) return fallback;
  std::vector<int> out;
  for (absl::string_view part : absl::StrSplit(it->second, ',', absl::SkipEmpty())) {
    std::vector<std::string> range = absl::StrSplit(part, '-');
    int lo, hi;
    if (range.size() == 1 && absl::SimpleAtoi(range[0], &lo)) {
      out.push_back(lo);
    } else if (range.size() == 2 && absl::SimpleAtoi(range[0], &lo) &&
               absl::SimpleAtoi(range[1], &hi) && lo <= hi) {
      for (int v = lo; v <= hi; ++v) out.push_back(v);
    } else {
      return InvalidArgument("--", key, " expects integers or ranges like 0,5,10-12; got '",
                             std::string(part), "'");
    }
  }
  return out;
}

absl::Status Args::CheckKnown(const std::set<std::string>& known) const {
  std::vector<std::string> unknown;
  for (const auto& [k, v] : flags_) {
    if (known.count(k) == 0) unknown.push_back("--" + k);
  }
  if (unknown.empty()) return absl::OkStatus();
  return InvalidArgument("unknown flag(s): ", absl::StrJoin(unknown, ", "));
}

}  // namespace ngf::cli
