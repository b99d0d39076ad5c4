// A blocking TCP stream with per-call timeouts (poll), for the UR bridges' RTDE and URScript
// connections and for the loopback fakes in the tests.
//
// Every call takes a timeout in seconds and returns DeadlineExceeded when it passes; a peer
// that closed the connection or a socket error gives Unavailable. No call throws or raises
// SIGPIPE (writes use MSG_NOSIGNAL).
//
// Thread safety: one reader and one writer may use a TcpSocket concurrently (the kernel
// serialises them); Connect, move and Close must not overlap other calls.
#ifndef NGF_BRIDGES_UR_SOCKET_H_
#define NGF_BRIDGES_UR_SOCKET_H_

#include <cstddef>
#include <cstdint>
#include <string>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"

namespace ngf::bridges {

class TcpSocket {
 public:
  TcpSocket() = default;
  // Takes ownership of a connected socket descriptor.
  explicit TcpSocket(int fd) : fd_(fd) {}
  ~TcpSocket() { Close(); }
  TcpSocket(TcpSocket&& other) noexcept : fd_(other.fd_) { other.fd_ = -1; }
  TcpSocket& operator=(TcpSocket&& other) noexcept;
  TcpSocket(const TcpSocket&) = delete;
  TcpSocket& operator=(const TcpSocket&) = delete;

  // Connects to host:port (IPv4/IPv6 name or address) with TCP_NODELAY set.
  static absl::StatusOr<TcpSocket> Connect(const std::string& host, uint16_t port,
                                           double timeout_s);

  bool is_open() const { return fd_ >= 0; }
  int fd() const { return fd_; }

  // Writes all of `data`.
  absl::Status WriteAll(absl::string_view data, double timeout_s);
  // Reads exactly `n` bytes into `out` (resized to n).
  absl::Status ReadExact(size_t n, double timeout_s, std::string* out);
  // True when data (or end of stream) is ready within timeout_s; false on timeout.
  absl::StatusOr<bool> WaitReadable(double timeout_s);
  // Reads and discards whatever is ready now (never blocks); returns how many bytes.
  absl::StatusOr<size_t> DrainAvailable();
  // Shuts both directions down (wakes a blocked reader); the descriptor stays open.
  void Shutdown();
  void Close();

 private:
  int fd_ = -1;
};

}  // namespace ngf::bridges

#endif  // NGF_BRIDGES_UR_SOCKET_H_
