#include "ngf/cli/progress.h"

#include <unistd.h>

#include <cstdio>

namespace ngf::cli {

Progress::Progress(std::string label, int total)
    : label_(std::move(label)), total_(total > 0 ? total : 1), tty_(isatty(fileno(stderr)) != 0) {}

Progress::~Progress() {
  if (tty_ && !finished_) std::fprintf(stderr, "\n");
}

void Progress::Update(int done) {
  if (tty_) {
    const int width = 30;
    const int filled = done * width / total_;
    std::fprintf(stderr, "\r%s [%.*s%*s] %d/%d", label_.c_str(), filled,
                 "##############################", width - filled, "", done, total_);
    if (done >= total_) {
      std::fprintf(stderr, "\n");
      finished_ = true;
    }
    std::fflush(stderr);
    return;
  }
  const int decile = done * 10 / total_;
  if (decile != last_decile_ || done >= total_) {
    last_decile_ = decile;
    std::fprintf(stderr, "%s: %d/%d\n", label_.c_str(), done, total_);
  }
}

}  // namespace ngf::cli
