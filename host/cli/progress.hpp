// Progress on stderr for long commands (DESIGN §4): a bar with ETA, redrawn in place, when
// stderr is a terminal; otherwise a plain line every few seconds, so logs stay short.
#pragma once

#include <chrono>
#include <string>

namespace nrmf::cli {

class Progress {
 public:
  Progress(std::string what, int total, std::string unit);
  ~Progress();
  void update(int done);
  void finish();                    // clears the bar (terminal) or prints the last line (if any was printed)
  static void silence(bool quiet);  // --quiet: no bar, no lines

 private:
  std::string what_, unit_;
  int total_, done_ = 0;
  bool tty_, drawn_ = false, finished_ = false;
  std::chrono::steady_clock::time_point start_, last_;
  static bool quiet_;
};

}  // namespace nrmf::cli
