#include "ngf/cli/args.h"

#include <cmath>

#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "absl/strings/str_split.h"
#include "ngf/core/status.h"

namespace ngf::cli {
namespace {

std::string RangeText(const FlagSpec& s) {
  auto bound = [](double v) {
    return std::isinf(v) ? std::string(v < 0 ? "-inf" : "inf") : absl::StrCat(v);
  };
  return absl::StrCat("[", bound(s.min), ", ", bound(s.max), "]");
}

absl::Status CheckInt(const std::string& flag, const std::string& text, const FlagSpec& spec,
                      int64_t* out) {
  int64_t v = 0;
  if (!absl::SimpleAtoi(text, &v)) {
    return InvalidArgument("--", flag, " expects an integer, got '", text, "'");
  }
  if (!(static_cast<double>(v) >= spec.min && static_cast<double>(v) <= spec.max)) {
    return InvalidArgument("--", flag, "=", text, " is out of range ", RangeText(spec));
  }
  *out = v;
  return absl::OkStatus();
}

absl::Status CheckValue(const std::string& flag, const std::string& text, const FlagSpec& spec) {
  switch (spec.type) {
    case FlagSpec::kBool:
      if (text != "true" && text != "false" && text != "1" && text != "0") {
        return InvalidArgument("--", flag, " is a switch (no value, or =true / =false), got '",
                               text, "'");
      }
      return absl::OkStatus();
    case FlagSpec::kInt: {
      int64_t v;
      return CheckInt(flag, text, spec, &v);
    }
    case FlagSpec::kNumber: {
      double v = 0;
      if (!absl::SimpleAtod(text, &v) || !std::isfinite(v)) {
        return InvalidArgument("--", flag, " expects a finite number, got '", text, "'");
      }
      if (!(v >= spec.min && v <= spec.max)) {
        return InvalidArgument("--", flag, "=", text, " is out of range ", RangeText(spec));
      }
      return absl::OkStatus();
    }
    case FlagSpec::kIntList:
      return ParseIntList(flag, text, spec).status();
    case FlagSpec::kString:
      return absl::OkStatus();
  }
  return absl::OkStatus();
}

}  // namespace

FlagSpecs MergeFlags(std::initializer_list<FlagSpecs> tables) {
  FlagSpecs out;
  for (const FlagSpecs& t : tables) {
    for (const auto& [k, v] : t) out[k] = v;
  }
  return out;
}

absl::StatusOr<std::vector<int>> ParseIntList(const std::string& flag, const std::string& value,
                                              const FlagSpec& spec) {
  std::vector<std::pair<int64_t, int64_t>> ranges;
  uint64_t total = 0;
  for (absl::string_view part : absl::StrSplit(value, ',')) {
    const std::string p(part);
    if (p.empty()) {
      return InvalidArgument("--", flag, " has an empty item in '", value, "'");
    }
    // "a-b" with a ≥ 0 (a leading '-' is a negative single value).
    const size_t dash = p.find('-', 1);
    int64_t lo = 0, hi = 0;
    const FlagSpec item = {FlagSpec::kInt, spec.min, spec.max};
    if (dash == std::string::npos) {
      NGF_RETURN_IF_ERROR(CheckInt(flag, p, item, &lo));
      hi = lo;
    } else {
      NGF_RETURN_IF_ERROR(CheckInt(flag, p.substr(0, dash), item, &lo));
      NGF_RETURN_IF_ERROR(CheckInt(flag, p.substr(dash + 1), item, &hi));
      if (lo > hi) {
        return InvalidArgument("--", flag, " range '", p, "' is empty (", lo, " > ", hi, ")");
      }
    }
    total += static_cast<uint64_t>(hi - lo) + 1;
    if (total > spec.max_items) {
      return InvalidArgument("--", flag, "='", value, "' names more than ", spec.max_items,
                             " values");
    }
    ranges.push_back({lo, hi});
  }
  std::vector<int> out;
  out.reserve(total);
  for (const auto& [lo, hi] : ranges) {
    for (int64_t v = lo; v <= hi; ++v) out.push_back(static_cast<int>(v));
  }
  return out;
}

absl::StatusOr<Args> Args::Parse(int argc, char** argv, int first, const FlagSpecs& specs,
                                 size_t max_positional) {
  std::vector<std::string> words;
  for (int i = first; i < argc; ++i) words.emplace_back(argv[i]);
  return FromVector(words, specs, max_positional);
}

absl::StatusOr<Args> Args::FromVector(const std::vector<std::string>& words, const FlagSpecs& specs,
                                      size_t max_positional) {
  Args a;
  a.specs_ = specs;
  a.specs_.emplace("help", BoolFlag());
  for (size_t i = 0; i < words.size(); ++i) {
    const std::string& w = words[i];
    if (w.rfind("--", 0) != 0 || w.size() == 2) {
      if (a.positional_.size() >= max_positional) {
        return InvalidArgument("unexpected argument '", w, "'",
                               max_positional == 0 ? " (this command takes only --flags)" : "");
      }
      a.positional_.push_back(w);
      continue;
    }
    const std::string body = w.substr(2);
    const size_t eq = body.find('=');
    const std::string key = body.substr(0, eq);
    auto spec = a.specs_.find(key);
    if (spec == a.specs_.end()) {
      std::vector<std::string> known;
      for (const auto& [k, s] : a.specs_) known.push_back("--" + k);
      return InvalidArgument("unknown flag --", key, " (known: ", absl::StrJoin(known, " "), ")");
    }
    if (a.flags_.count(key)) return InvalidArgument("--", key, " is given twice");
    std::string value;
    if (eq != std::string::npos) {
      value = body.substr(eq + 1);
    } else if (spec->second.type == FlagSpec::kBool) {
      value = "true";
    } else if (i + 1 < words.size() && words[i + 1].rfind("--", 0) != 0) {
      value = words[++i];
    } else {
      return InvalidArgument("--", key, " needs a value");
    }
    if (value.empty()) return InvalidArgument("--", key, " needs a non-empty value");
    NGF_RETURN_IF_ERROR(CheckValue(key, value, spec->second));
    a.flags_[key] = value;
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
  auto spec = specs_.find(key);
  if (spec == specs_.end() || spec->second.type != FlagSpec::kInt) {
    return absl::InternalError(absl::StrCat("flag --", key, " is not declared as an integer"));
  }
  auto it = flags_.find(key);
  if (it == flags_.end()) return fallback;
  int64_t v = 0;
  NGF_RETURN_IF_ERROR(CheckInt(key, it->second, spec->second, &v));
  return v;
}

absl::StatusOr<double> Args::GetDouble(const std::string& key, double fallback) const {
  auto spec = specs_.find(key);
  if (spec == specs_.end() || spec->second.type != FlagSpec::kNumber) {
    return absl::InternalError(absl::StrCat("flag --", key, " is not declared as a number"));
  }
  auto it = flags_.find(key);
  if (it == flags_.end()) return fallback;
  double v = 0;
  if (!absl::SimpleAtod(it->second, &v)) {  // validated by Parse: cannot fail
    return absl::InternalError(absl::StrCat("flag --", key, " holds a non-number"));
  }
  return v;
}

absl::StatusOr<std::vector<int>> Args::GetIntList(const std::string& key,
                                                  const std::vector<int>& fallback) const {
  auto spec = specs_.find(key);
  if (spec == specs_.end() || spec->second.type != FlagSpec::kIntList) {
    return absl::InternalError(absl::StrCat("flag --", key, " is not declared as a list"));
  }
  auto it = flags_.find(key);
  if (it == flags_.end()) return fallback;
  return ParseIntList(key, it->second, spec->second);
}

}  // namespace ngf::cli
