// Files as every ngf reader and writer uses them (the hardening policy of DESIGN §9):
//   - reading: only regular files, their size checked against a limit before anything is
//     allocated, read in full or refused;
//   - writing: atomically — a temporary file in the same folder, fsync, rename over the target,
//     fsync of the folder — so a failed write (full disk, size limit, permissions) leaves the
//     previous file intact and no temporary file behind;
//   - names that become part of a path (object names, scene ids, cache keys) are checked.
// Every error names the path and what was wrong (with the OS reason where there is one). No
// function here throws.
#ifndef NGF_IO_FILE_H_
#define NGF_IO_FILE_H_

#include <cstddef>
#include <cstdint>
#include <memory>
#include <ostream>
#include <string>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"

namespace ngf::io {

// The default size limit of ReadFile: larger inputs are refused, never allocated.
inline constexpr uint64_t kMaxReadBytes = uint64_t{4} << 30;

// The whole regular file at `path`. NotFound when missing; InvalidArgument when it is a
// directory or not a regular file (a device such as /dev/zero, a FIFO); OutOfRange when it is
// larger than `max_bytes`; DataLoss when it changes size while being read.
absl::StatusOr<std::string> ReadFile(const std::string& path, uint64_t max_bytes = kMaxReadBytes);

// OK when `path` is an existing regular file; the errors of ReadFile otherwise. `what` names
// the input in the message (e.g. "--grasps").
absl::Status CheckRegularFile(const std::string& path, absl::string_view what = "");

// Writes `data` to `path` atomically (see the header comment). The folder must exist.
absl::Status WriteFileAtomic(const std::string& path, absl::string_view data);

// A file written atomically by parts: bytes go to a temporary file next to `path`; Commit()
// flushes, fsyncs and renames it over `path`; destroying an uncommitted AtomicFile (an error on
// the way) removes the temporary file. `path` may be missing or a regular file; a device, FIFO or
// socket is refused (renaming over it would replace it), and a symbolic link is written through
// (its target is replaced, the link stays). Not thread-safe.
class AtomicFile {
 public:
  static absl::StatusOr<std::unique_ptr<AtomicFile>> Create(const std::string& path);
  ~AtomicFile();
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;

  // The stream to write to (binary). Its failures are reported by WriteStatus and Commit.
  std::ostream& stream();
  // OK, or the failure of the writes so far with the path and the OS reason ("No space left on
  // device"); flushes. For a writer whose own step failed, to report why.
  absl::Status WriteStatus();
  // Makes the file appear at `path`; an error (naming the path and the OS reason) leaves the
  // old file at `path` untouched and removes the temporary file.
  absl::Status Commit();

  struct Impl;

 private:
  explicit AtomicFile(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

// OK when `path` can be created or replaced by WriteFileAtomic as far as can be told before
// writing: its folder exists, is a folder and is writable, and `path` is missing or a regular
// file. For checking an
// output path before long work.
absl::Status CheckOutputFile(const std::string& path);

// An output folder: created with its parents when missing. InvalidArgument for an empty path or
// one that exists and is not a folder; the OS reason otherwise (permissions, read-only, /proc).
absl::Status EnsureDirectory(const std::string& path);

// A name that becomes one component of a path: 1–255 bytes, printable ASCII or UTF-8, no '/',
// '\\', NUL or other control characters, not "." or "..", no leading '-' or '.'. InvalidArgument
// naming `what` and the name (escaped) otherwise.
absl::Status ValidatePathComponent(absl::string_view name, absl::string_view what);

// `text` with control and non-ASCII bytes as \xNN, for error messages.
std::string EscapeForMessage(absl::string_view text, size_t max_length = 80);

}  // namespace ngf::io

#endif  // NGF_IO_FILE_H_
