// Command-line flags of the `ngf` tool, parsed strictly against the flags a command declares:
// `--key=value` or `--key value`, bare `--flag` for booleans (or `--flag=true|false|1|0`), and up
// to `max_positional` positional words. Parse refuses, naming the flag and the value: an unknown
// flag, a flag given twice, a missing value (`--ply --json`), a value that is not of the flag's
// type (64-bit integers checked exactly, numbers finite), a value outside the flag's range, an
// integer list whose expansion would exceed its item limit, an empty value, and a positional word
// beyond what the command takes. So a typo or a truncated value is an error, never a default.
#ifndef NGF_CLI_ARGS_H_
#define NGF_CLI_ARGS_H_

#include <cstdint>
#include <limits>
#include <map>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"

namespace ngf::cli {

// What a flag's value is.
struct FlagSpec {
  enum Type { kBool, kInt, kNumber, kString, kIntList };
  Type type = kString;
  double min = -std::numeric_limits<double>::infinity();  // kInt, kNumber, kIntList items
  double max = std::numeric_limits<double>::infinity();
  size_t max_items = 100000;  // kIntList, after expanding ranges
};
using FlagSpecs = std::map<std::string, FlagSpec>;

inline FlagSpec BoolFlag() { return {FlagSpec::kBool}; }
inline FlagSpec StringFlag() { return {FlagSpec::kString}; }
// An integer in [min, max].
inline FlagSpec IntFlag(int64_t min, int64_t max) {
  return {FlagSpec::kInt, static_cast<double>(min), static_cast<double>(max)};
}
// A finite number in [min, max].
inline FlagSpec NumberFlag(double min, double max) { return {FlagSpec::kNumber, min, max}; }
// "0,5,10-12": integers and inclusive ranges, each in [min, max], at most max_items in all.
inline FlagSpec IntListFlag(int64_t min, int64_t max, size_t max_items = 100000) {
  return {FlagSpec::kIntList, static_cast<double>(min), static_cast<double>(max), max_items};
}

// The union of flag tables (a later table's entry wins on a clash).
FlagSpecs MergeFlags(std::initializer_list<FlagSpecs> tables);
// The largest integer a flag may take: seeds and ids are exact up to 2^53 (they pass through
// double in JSON output).
inline constexpr int64_t kMaxFlagInteger = (int64_t{1} << 53) - 1;

class Args {
 public:
  // Parses argv[first..argc) against `specs` (--help is always accepted).
  static absl::StatusOr<Args> Parse(int argc, char** argv, int first, const FlagSpecs& specs,
                                    size_t max_positional = 0);
  static absl::StatusOr<Args> FromVector(const std::vector<std::string>& words,
                                         const FlagSpecs& specs, size_t max_positional = 0);

  const std::vector<std::string>& positional() const { return positional_; }
  bool Has(const std::string& key) const { return flags_.count(key) > 0; }
  bool GetBool(const std::string& key) const;
  std::string GetString(const std::string& key, const std::string& fallback) const;
  // The parsed value (already validated against its spec), or `fallback` when absent. Errors
  // only when the key was not declared with this type (a bug of the command).
  absl::StatusOr<int64_t> GetInt(const std::string& key, int64_t fallback) const;
  absl::StatusOr<double> GetDouble(const std::string& key, double fallback) const;
  absl::StatusOr<std::vector<int>> GetIntList(const std::string& key,
                                              const std::vector<int>& fallback) const;
  const std::map<std::string, std::string>& flags() const { return flags_; }

 private:
  std::vector<std::string> positional_;
  std::map<std::string, std::string> flags_;
  FlagSpecs specs_;
};

// The expansion of an integer list value ("0,5,10-12") checked against `spec` (for tests and
// for flags parsed by hand).
absl::StatusOr<std::vector<int>> ParseIntList(const std::string& flag, const std::string& value,
                                              const FlagSpec& spec);

}  // namespace ngf::cli

#endif  // NGF_CLI_ARGS_H_
