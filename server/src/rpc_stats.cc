#include "ngf/server/rpc_stats.h"

#include <algorithm>
#include <cmath>
#include <numeric>

namespace ngf::server {

double Quantile(std::vector<double> values, double q) {
  if (values.empty()) return 0;
  std::sort(values.begin(), values.end());
  const double rank = std::ceil(q * static_cast<double>(values.size()));
  const size_t i = static_cast<size_t>(std::clamp(rank, 1.0, static_cast<double>(values.size())));
  return values[i - 1];
}

void RpcStats::Record(const std::string& method, double ms, bool ok) {
  std::lock_guard<std::mutex> lock(mu_);
  Series& s = series_[method];
  ++s.calls;
  if (!ok) ++s.errors;
  s.max_ms = std::max(s.max_ms, ms);
  if (s.window.size() < kWindow) {
    s.window.push_back(ms);
  } else {
    s.window[s.next] = ms;
    s.next = (s.next + 1) % kWindow;
  }
}

std::vector<MethodStats> RpcStats::Snapshot() const {
  std::lock_guard<std::mutex> lock(mu_);
  std::vector<MethodStats> out;
  for (const auto& [name, s] : series_) {
    MethodStats m;
    m.method = name;
    m.calls = s.calls;
    m.errors = s.errors;
    m.max_ms = s.max_ms;
    if (!s.window.empty()) {
      m.mean_ms = std::accumulate(s.window.begin(), s.window.end(), 0.0) / s.window.size();
      m.p50_ms = Quantile(s.window, 0.5);
      m.p99_ms = Quantile(s.window, 0.99);
    }
    out.push_back(m);
  }
  return out;
}

}  // namespace ngf::server
