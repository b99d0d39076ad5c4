#include "ngf/io/file.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <streambuf>

#include "absl/strings/str_cat.h"
#include "ngf/core/status.h"

namespace ngf::io {
namespace {

std::string OsError(int err) { return std::strerror(err); }

// The parent folder of `path` ("." for a bare name).
std::string ParentDir(const std::string& path) {
  const size_t slash = path.find_last_of('/');
  if (slash == std::string::npos) return ".";
  if (slash == 0) return "/";
  return path.substr(0, slash);
}

// A file path can be written as a file: not empty, not a folder's, its folder exists.
absl::Status CheckFilePath(const std::string& path) {
  if (path.empty()) return InvalidArgument("output path is empty");
  if (path.back() == '/') return InvalidArgument(path, ": an output file path names a folder");
  const std::string dir = ParentDir(path);
  struct stat st;
  if (stat(dir.c_str(), &st) != 0) {
    return NotFound(path, ": folder ", dir, " does not exist (", OsError(errno), ")");
  }
  if (!S_ISDIR(st.st_mode)) return InvalidArgument(path, ": ", dir, " is not a folder");
  if (stat(path.c_str(), &st) == 0) {
    if (S_ISDIR(st.st_mode)) {
      return InvalidArgument(path, ": is a directory, cannot be written as a file");
    }
    // Renaming over a device node or FIFO would replace it (as root, /dev/full became a file).
    if (!S_ISREG(st.st_mode)) {
      return InvalidArgument(path, ": is a device, FIFO or socket; ngf writes only regular files");
    }
  }
  return absl::OkStatus();
}

// Where a write to `path` lands: the target of a symbolic link (so the link stays a link and
// its file is replaced), else `path`.
absl::StatusOr<std::string> WriteTarget(const std::string& path) {
  struct stat st;
  if (lstat(path.c_str(), &st) != 0 || !S_ISLNK(st.st_mode)) return path;
  char* resolved = realpath(path.c_str(), nullptr);
  if (resolved == nullptr) {
    return NotFound(path, ": a symbolic link whose target cannot be resolved (", OsError(errno),
                    ")");
  }
  std::string target(resolved);
  free(resolved);
  return target;
}

std::string BaseName(const std::string& path) {
  const size_t slash = path.find_last_of('/');
  return slash == std::string::npos ? path : path.substr(slash + 1);
}

// The process umask, read without changing it (umask(2) would, process-wide).
mode_t CurrentUmask() {
  std::ifstream in("/proc/self/status");
  std::string key;
  while (in >> key) {
    if (key == "Umask:") {
      unsigned int mask = 022;
      in >> std::oct >> mask;
      return static_cast<mode_t>(mask);
    }
    std::getline(in, key);
  }
  return 022;
}

absl::Status StatRegular(int fd, const std::string& path, absl::string_view what, uint64_t* size) {
  struct stat st;
  if (fstat(fd, &st) != 0) {
    return absl::UnavailableError(absl::StrCat(what, path, ": cannot stat: ", OsError(errno)));
  }
  if (S_ISDIR(st.st_mode)) return InvalidArgument(what, path, ": is a directory, not a file");
  if (!S_ISREG(st.st_mode)) {
    return InvalidArgument(what, path, ": not a regular file (a device, FIFO or socket)");
  }
  *size = static_cast<uint64_t>(st.st_size);
  return absl::OkStatus();
}

// Opens `path` for reading without blocking on a FIFO; the errors of ReadFile.
absl::StatusOr<int> OpenForReading(const std::string& path, absl::string_view what) {
  if (path.empty()) return InvalidArgument(what, "empty path");
  const int fd = open(path.c_str(), O_RDONLY | O_CLOEXEC | O_NONBLOCK);
  if (fd < 0) {
    const int err = errno;
    if (err == ENOENT) return NotFound(what, path, ": file not found");
    return absl::UnavailableError(absl::StrCat(what, path, ": cannot open: ", OsError(err)));
  }
  return fd;
}

std::string Prefix(absl::string_view what) {
  return what.empty() ? std::string() : absl::StrCat(what, " ");
}

// A streambuf over a file descriptor that remembers the first write error.
class FdStreamBuf : public std::streambuf {
 public:
  explicit FdStreamBuf(int fd) : fd_(fd) { setp(buf_, buf_ + sizeof(buf_)); }
  int error() const { return error_; }
  bool Flush() { return Drain(); }

 protected:
  int_type overflow(int_type c) override {
    if (!Drain()) return traits_type::eof();
    if (!traits_type::eq_int_type(c, traits_type::eof())) {
      *pptr() = traits_type::to_char_type(c);
      pbump(1);
    }
    return traits_type::not_eof(c);
  }
  int sync() override { return Drain() ? 0 : -1; }
  std::streamsize xsputn(const char* s, std::streamsize n) override {
    if (n < static_cast<std::streamsize>(sizeof(buf_))) return std::streambuf::xsputn(s, n);
    if (!Drain() || !WriteAll(s, static_cast<size_t>(n))) return 0;
    return n;
  }

 private:
  bool Drain() {
    const size_t n = static_cast<size_t>(pptr() - pbase());
    const bool ok = n == 0 || WriteAll(pbase(), n);
    setp(buf_, buf_ + sizeof(buf_));
    return ok;
  }
  bool WriteAll(const char* p, size_t n) {
    if (error_ != 0) return false;
    while (n > 0) {
      const ssize_t w = write(fd_, p, n);
      if (w < 0) {
        if (errno == EINTR) continue;
        error_ = errno;
        return false;
      }
      p += w;
      n -= static_cast<size_t>(w);
    }
    return true;
  }

  int fd_;
  int error_ = 0;
  char buf_[1 << 16];
};

}  // namespace

absl::StatusOr<std::string> ReadFile(const std::string& path, uint64_t max_bytes) {
  NGF_ASSIGN_OR_RETURN(const int fd, OpenForReading(path, ""));
  uint64_t size = 0;
  absl::Status st = StatRegular(fd, path, "", &size);
  if (st.ok() && size > max_bytes) {
    st = OutOfRange(path, ": ", size, " bytes, more than the limit of ", max_bytes);
  }
  std::string data;
  if (st.ok()) {
    data.resize(size);
    size_t got = 0;
    while (got < size) {
      const ssize_t r = read(fd, data.data() + got, size - got);
      if (r < 0 && errno == EINTR) continue;
      if (r < 0) {
        st = DataLoss(path, ": read error after ", got, " of ", size, " bytes: ", OsError(errno));
        break;
      }
      if (r == 0) {
        st = DataLoss(path, ": file shrank while being read (", got, " of ", size, " bytes)");
        break;
      }
      got += static_cast<size_t>(r);
    }
  }
  close(fd);
  if (!st.ok()) return st;
  return data;
}

absl::Status CheckRegularFile(const std::string& path, absl::string_view what) {
  const std::string prefix = Prefix(what);
  NGF_ASSIGN_OR_RETURN(const int fd, OpenForReading(path, prefix));
  uint64_t size = 0;
  const absl::Status st = StatRegular(fd, path, prefix, &size);
  close(fd);
  return st;
}

struct AtomicFile::Impl {
  std::string path, tmp;
  int fd = -1;
  std::unique_ptr<FdStreamBuf> buf;
  std::unique_ptr<std::ostream> stream;
  bool done = false;

  ~Impl() {
    stream.reset();
    if (fd >= 0) close(fd);
    if (!done && !tmp.empty()) unlink(tmp.c_str());
  }
};

absl::StatusOr<std::unique_ptr<AtomicFile>> AtomicFile::Create(const std::string& requested) {
  NGF_ASSIGN_OR_RETURN(const std::string path, WriteTarget(requested));
  NGF_RETURN_IF_ERROR(CheckFilePath(path));
  const std::string dir = ParentDir(path);
  auto impl = std::make_unique<Impl>();
  impl->path = path;
  impl->tmp = absl::StrCat(dir, "/.", BaseName(path), ".tmp-XXXXXX");
  impl->fd = mkstemp(impl->tmp.data());
  if (impl->fd < 0) {
    const int err = errno;
    impl->tmp.clear();  // nothing to remove
    return absl::UnavailableError(
        absl::StrCat(path, ": cannot create a file in ", dir, ": ", OsError(err)));
  }
  fchmod(impl->fd, static_cast<mode_t>(0666 & ~CurrentUmask()));
  impl->buf = std::make_unique<FdStreamBuf>(impl->fd);
  impl->stream = std::make_unique<std::ostream>(impl->buf.get());
  return std::unique_ptr<AtomicFile>(new AtomicFile(std::move(impl)));
}

AtomicFile::AtomicFile(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
AtomicFile::~AtomicFile() = default;

std::ostream& AtomicFile::stream() { return *impl_->stream; }

absl::Status AtomicFile::WriteStatus() {
  Impl& m = *impl_;
  if (m.done) return absl::OkStatus();
  m.stream->flush();
  const bool flushed = m.buf->Flush();
  if (!flushed || m.buf->error() != 0 || !*m.stream) {
    const int err = m.buf->error();
    return absl::DataLossError(
        absl::StrCat(m.path, ": write failed: ", err ? OsError(err) : std::string("stream error"),
                     " (the previous file, if any, is unchanged)"));
  }
  return absl::OkStatus();
}

absl::Status AtomicFile::Commit() {
  Impl& m = *impl_;
  if (m.done) return absl::FailedPreconditionError(absl::StrCat(m.path, ": already committed"));
  NGF_RETURN_IF_ERROR(WriteStatus());
  if (fsync(m.fd) != 0) {
    return absl::DataLossError(absl::StrCat(m.path, ": fsync failed: ", OsError(errno),
                                            " (the previous file, if any, is unchanged)"));
  }
  const int fd = m.fd;
  m.fd = -1;
  if (close(fd) != 0) {
    return absl::DataLossError(absl::StrCat(m.path, ": close failed: ", OsError(errno)));
  }
  if (rename(m.tmp.c_str(), m.path.c_str()) != 0) {
    return absl::UnavailableError(absl::StrCat(m.path, ": cannot replace it: ", OsError(errno),
                                               " (the previous file, if any, is unchanged)"));
  }
  m.done = true;
  // Make the rename itself durable.
  const int dir = open(ParentDir(m.path).c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (dir >= 0) {
    fsync(dir);
    close(dir);
  }
  return absl::OkStatus();
}

absl::Status CheckOutputFile(const std::string& path) {
  NGF_RETURN_IF_ERROR(CheckFilePath(path));
  const std::string dir = ParentDir(path);
  if (access(dir.c_str(), W_OK) != 0) {
    return absl::PermissionDeniedError(
        absl::StrCat(path, ": cannot write in ", dir, ": ", OsError(errno)));
  }
  return absl::OkStatus();
}

absl::Status WriteFileAtomic(const std::string& path, absl::string_view data) {
  NGF_ASSIGN_OR_RETURN(std::unique_ptr<AtomicFile> f, AtomicFile::Create(path));
  f->stream().write(data.data(), static_cast<std::streamsize>(data.size()));
  return f->Commit();
}

absl::Status EnsureDirectory(const std::string& path) {
  if (path.empty()) return InvalidArgument("output folder path is empty");
  std::error_code ec;
  const std::filesystem::file_status s = std::filesystem::status(path, ec);
  if (std::filesystem::exists(s)) {
    if (!std::filesystem::is_directory(s)) {
      return InvalidArgument(path, ": exists and is not a folder");
    }
    return absl::OkStatus();
  }
  std::filesystem::create_directories(path, ec);
  if (ec) {
    return absl::UnavailableError(absl::StrCat(path, ": cannot create the folder: ", ec.message()));
  }
  return absl::OkStatus();
}

std::string EscapeForMessage(absl::string_view text, size_t max_length) {
  std::string out;
  for (size_t i = 0; i < text.size() && out.size() < max_length; ++i) {
    const unsigned char c = static_cast<unsigned char>(text[i]);
    if (c >= 0x20 && c < 0x7f && c != '\\') {
      out += static_cast<char>(c);
    } else {
      char hex[8];
      std::snprintf(hex, sizeof(hex), "\\x%02x", c);
      out += hex;
    }
  }
  if (out.size() >= max_length) out += "…";
  return out;
}

absl::Status ValidatePathComponent(absl::string_view name, absl::string_view what) {
  auto bad = [&](absl::string_view why) {
    return InvalidArgument(what, " '", EscapeForMessage(name), "' ", why);
  };
  if (name.empty()) return bad("is empty");
  if (name.size() > 255) return bad("is longer than 255 bytes");
  if (name == "." || name == "..") return bad("is not a name");
  if (name.front() == '.' || name.front() == '-') return bad("starts with '.' or '-'");
  for (const char ch : name) {
    const unsigned char c = static_cast<unsigned char>(ch);
    if (c == '/' || c == '\\') return bad("contains a path separator");
    if (c < 0x20 || c == 0x7f) return bad("contains a control character");
  }
  return absl::OkStatus();
}

}  // namespace ngf::io
