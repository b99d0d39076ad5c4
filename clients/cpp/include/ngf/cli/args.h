// Command-line flags for the `ngf` tool: `--key=value`, `--key value`, bare
// `--flag` (value "true"), and positional words. Typed getters return a clear
// error naming the flag and the bad value.
#ifndef NGF_CLI_ARGS_H_
#define NGF_CLI_ARGS_H_

#include <map>
#include <set>
#include <string>
#include <vector>

#include "absl/status/statusor.h"

namespace ngf::cli {

class Args {
 public:
  // Parses argv[first..argc). Flags listed in `boolean_flags` never take the next word as value.
  static Args Parse(int argc, char** argv, int first, const std::set<std::string>& boolean_flags);
  static Args FromVector(const std::vector<std::string>& words,
                         const std::set<std::string>& boolean_flags = {});

  const std::vector<std::string>& positional() const { return positional_; }
  bool Has(const std::string& key) const { return flags_.count(key) > 0; }
  bool GetBool(const std::string& key) const;
  std::string GetString(const std::string& key, const std::string& fallback) const;
  absl::StatusOr<int64_t> GetInt(const std::string& key, int64_t fallback) const;
  absl::StatusOr<double> GetDouble(const std::string& key, double fallback) const;
  // Comma-separated integers and ranges: "0,5,10-12" → {0,5,10,11,12}.
  absl::StatusOr<std::vector<int>> GetIntList(const std::string& key,
                                              const std::vector<int>& fallback) const;
  const std::map<std::string, std::string>& flags() const { return flags_; }
  // Error naming every flag not in `known` (typos are not silently ignored).
  absl::Status CheckKnown(const std::set<std::string>& known) const;

 private:
  std::vector<std::string> positional_;
  std::map<std::string, std::string> flags_;
};

}  // namespace ngf::cli

#endif  // NGF_CLI_ARGS_H_
