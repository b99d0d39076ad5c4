// Per-RPC latency statistics: calls, errors, mean, p50, p99 and max over the last 4096 calls of
// each method (the whole history for calls, errors and max).
//
// Thread safety: all methods may be called from any thread.
#ifndef NGF_SERVER_RPC_STATS_H_
#define NGF_SERVER_RPC_STATS_H_

#include <cstdint>
#include <map>
#include <mutex>
#include <string>
#include <vector>

namespace ngf::server {

struct MethodStats {
  std::string method;
  uint64_t calls = 0, errors = 0;
  double mean_ms = 0, p50_ms = 0, p99_ms = 0, max_ms = 0;  // mean/p50/p99 over the window
};

class RpcStats {
 public:
  static constexpr size_t kWindow = 4096;
  void Record(const std::string& method, double ms, bool ok);
  std::vector<MethodStats> Snapshot() const;  // sorted by method

 private:
  struct Series {
    uint64_t calls = 0, errors = 0;
    double max_ms = 0;
    std::vector<double> window;  // ring buffer of the last kWindow latencies
    size_t next = 0;
  };
  mutable std::mutex mu_;
  std::map<std::string, Series> series_;
};

// The q-quantile (0–1) of `values` by the nearest-rank rule; 0 for none. Sorts a copy.
double Quantile(std::vector<double> values, double q);

}  // namespace ngf::server

#endif  // NGF_SERVER_RPC_STATS_H_
