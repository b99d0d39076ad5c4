#include "ngf/bridges/ur_socket.h"

#include <fcntl.h>
#include <netdb.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstring>

#include "absl/strings/str_cat.h"
#include "ngf/core/status.h"

namespace ngf::bridges {
namespace {

using Clock = std::chrono::steady_clock;

Clock::time_point DeadlineAfter(double timeout_s) {
  const double s = std::isfinite(timeout_s) ? std::max(0.0, timeout_s) : 3600.0;
  return Clock::now() + std::chrono::microseconds(static_cast<int64_t>(s * 1e6));
}

int MillisUntil(Clock::time_point deadline) {
  const auto ms =
      std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now()).count();
  return ms <= 0 ? 0 : static_cast<int>(std::min<int64_t>(ms, 1 << 30));
}

// Waits for `events` on fd until the deadline: true when ready, false on timeout.
absl::StatusOr<bool> PollUntil(int fd, short events, Clock::time_point deadline) {
  while (true) {
    pollfd p{fd, events, 0};
    const int r = ::poll(&p, 1, MillisUntil(deadline));
    if (r > 0) return true;
    if (r == 0) return false;
    if (errno != EINTR) return absl::UnavailableError(absl::StrCat("poll: ", strerror(errno)));
  }
}

absl::StatusOr<int> ConnectOne(const addrinfo* ai, Clock::time_point deadline) {
  const int fd = ::socket(ai->ai_family, ai->ai_socktype | SOCK_CLOEXEC, ai->ai_protocol);
  if (fd < 0) return absl::UnavailableError(absl::StrCat("socket: ", strerror(errno)));
  const int flags = ::fcntl(fd, F_GETFL, 0);
  ::fcntl(fd, F_SETFL, flags | O_NONBLOCK);
  if (::connect(fd, ai->ai_addr, ai->ai_addrlen) != 0 && errno != EINPROGRESS) {
    const int err = errno;
    ::close(fd);
    return absl::UnavailableError(absl::StrCat("connect: ", strerror(err)));
  }
  auto ready = PollUntil(fd, POLLOUT, deadline);
  int err = 0;
  socklen_t len = sizeof(err);
  if (ready.ok() && *ready) ::getsockopt(fd, SOL_SOCKET, SO_ERROR, &err, &len);
  if (!ready.ok() || !*ready || err != 0) {
    ::close(fd);
    if (!ready.ok()) return ready.status();
    if (!*ready) return absl::DeadlineExceededError("connect timed out");
    return absl::UnavailableError(absl::StrCat("connect: ", strerror(err)));
  }
  ::fcntl(fd, F_SETFL, flags);
  const int one = 1;
  ::setsockopt(fd, IPPROTO_TCP, TCP_NODELAY, &one, sizeof(one));
  return fd;
}

}  // namespace

TcpSocket& TcpSocket::operator=(TcpSocket&& other) noexcept {
  if (this != &other) {
    Close();
    fd_ = other.fd_;
    other.fd_ = -1;
  }
  return *this;
}

absl::StatusOr<TcpSocket> TcpSocket::Connect(const std::string& host, uint16_t port,
                                             double timeout_s) {
  if (host.empty()) return InvalidArgument("connect: host is empty");
  addrinfo hints{};
  hints.ai_family = AF_UNSPEC;
  hints.ai_socktype = SOCK_STREAM;
  addrinfo* list = nullptr;
  const std::string service = std::to_string(port);
  const int gai = ::getaddrinfo(host.c_str(), service.c_str(), &hints, &list);
  if (gai != 0) {
    return absl::UnavailableError(absl::StrCat("resolving '", host, "': ", ::gai_strerror(gai)));
  }
  const Clock::time_point deadline = DeadlineAfter(timeout_s);
  absl::Status last = absl::UnavailableError("no address");
  for (const addrinfo* ai = list; ai != nullptr; ai = ai->ai_next) {
    absl::StatusOr<int> fd = ConnectOne(ai, deadline);
    if (fd.ok()) {
      ::freeaddrinfo(list);
      return TcpSocket(*fd);
    }
    last = fd.status();
  }
  ::freeaddrinfo(list);
  return Annotate(last, absl::StrCat("connecting to ", host, ":", port));
}

absl::Status TcpSocket::WriteAll(absl::string_view data, double timeout_s) {
  if (fd_ < 0) return absl::UnavailableError("write: socket is closed");
  const Clock::time_point deadline = DeadlineAfter(timeout_s);
  size_t done = 0;
  while (done < data.size()) {
    NGF_ASSIGN_OR_RETURN(const bool ready, PollUntil(fd_, POLLOUT, deadline));
    if (!ready) {
      return absl::DeadlineExceededError(
          absl::StrCat("write timed out after ", done, " of ", data.size(), " bytes"));
    }
    const ssize_t n = ::send(fd_, data.data() + done, data.size() - done, MSG_NOSIGNAL);
    if (n < 0 && (errno == EINTR || errno == EAGAIN)) continue;
    if (n <= 0) return absl::UnavailableError(absl::StrCat("write: ", strerror(errno)));
    done += static_cast<size_t>(n);
  }
  return absl::OkStatus();
}

absl::Status TcpSocket::ReadExact(size_t n, double timeout_s, std::string* out) {
  if (fd_ < 0) return absl::UnavailableError("read: socket is closed");
  out->resize(n);
  const Clock::time_point deadline = DeadlineAfter(timeout_s);
  size_t done = 0;
  while (done < n) {
    NGF_ASSIGN_OR_RETURN(const bool ready, PollUntil(fd_, POLLIN, deadline));
    if (!ready) {
      return absl::DeadlineExceededError(
          absl::StrCat("read timed out after ", done, " of ", n, " bytes"));
    }
    const ssize_t r = ::recv(fd_, out->data() + done, n - done, 0);
    if (r < 0 && (errno == EINTR || errno == EAGAIN)) continue;
    if (r < 0) return absl::UnavailableError(absl::StrCat("read: ", strerror(errno)));
    if (r == 0) {
      return absl::UnavailableError(
          absl::StrCat("connection closed by peer after ", done, " of ", n, " bytes"));
    }
    done += static_cast<size_t>(r);
  }
  return absl::OkStatus();
}

absl::StatusOr<bool> TcpSocket::WaitReadable(double timeout_s) {
  if (fd_ < 0) return absl::UnavailableError("wait: socket is closed");
  return PollUntil(fd_, POLLIN, DeadlineAfter(timeout_s));
}

absl::StatusOr<size_t> TcpSocket::DrainAvailable() {
  if (fd_ < 0) return absl::UnavailableError("drain: socket is closed");
  char buffer[4096];
  size_t total = 0;
  while (true) {
    const ssize_t r = ::recv(fd_, buffer, sizeof(buffer), MSG_DONTWAIT);
    if (r > 0) {
      total += static_cast<size_t>(r);
      continue;
    }
    if (r == 0) return absl::UnavailableError("connection closed by peer");
    if (errno == EINTR) continue;
    if (errno == EAGAIN || errno == EWOULDBLOCK) return total;
    return absl::UnavailableError(absl::StrCat("read: ", strerror(errno)));
  }
}

void TcpSocket::Shutdown() {
  if (fd_ >= 0) ::shutdown(fd_, SHUT_RDWR);
}

void TcpSocket::Close() {
  if (fd_ >= 0) {
    ::close(fd_);
    fd_ = -1;
  }
}

}  // namespace ngf::bridges
