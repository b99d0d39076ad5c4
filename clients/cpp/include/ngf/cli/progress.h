// Progress reporting for long CLI work: an in-place bar on a TTY, one plain
// line per step (at most every 10 %) otherwise.
#ifndef NGF_CLI_PROGRESS_H_
#define NGF_CLI_PROGRESS_H_

#include <string>

namespace ngf::cli {

class Progress {
 public:
  Progress(std::string label, int total);
  ~Progress();
  void Update(int done);

 private:
  std::string label_;
  int total_;
  bool tty_;
  int last_decile_ = -1;
  bool finished_ = false;
};

}  // namespace ngf::cli

#endif  // NGF_CLI_PROGRESS_H_
