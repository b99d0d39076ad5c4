// A fixed pool of threads that runs the server's heavy calls (Observe, PlanNext, Detect, …) off
// gRPC's callback threads, first come first served.
//
// Thread safety: Submit may be called from any thread. Stop() runs what is queued, then joins.
#ifndef NGF_SERVER_WORK_POOL_H_
#define NGF_SERVER_WORK_POOL_H_

#include <condition_variable>
#include <deque>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

namespace ngf::server {

class WorkPool {
 public:
  explicit WorkPool(int threads);
  ~WorkPool();  // Stop()
  WorkPool(const WorkPool&) = delete;
  WorkPool& operator=(const WorkPool&) = delete;

  void Submit(std::function<void()> job);
  void Stop();
  int queued() const;

 private:
  void Loop();
  mutable std::mutex mu_;
  std::condition_variable cv_;
  std::deque<std::function<void()>> jobs_;
  bool stop_ = false;
  std::vector<std::thread> threads_;
};

}  // namespace ngf::server

#endif  // NGF_SERVER_WORK_POOL_H_
