// Progress bar / periodic progress lines (host/cli/progress.hpp).
#include "host/cli/progress.hpp"

#include <unistd.h>

#include <algorithm>
#include <cstdio>

namespace nrmf::cli {

namespace {

double since(std::chrono::steady_clock::time_point t) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
}

}  // namespace

Progress::Progress(std::string what, int total, std::string unit)
    : what_(std::move(what)),
      unit_(std::move(unit)),
      total_(std::max(total, 1)),
      tty_(::isatty(2) == 1),
      start_(std::chrono::steady_clock::now()),
      last_(start_) {}

Progress::~Progress() { finish(); }

bool Progress::quiet_ = false;
void Progress::silence(bool quiet) { quiet_ = quiet; }

void Progress::update(int done) {
  done_ = std::min(done, total_);
  if (quiet_) return;
  const double el = since(start_);
  const double eta = done_ > 0 ? el / done_ * (total_ - done_) : 0;
  if (tty_) {
    if (since(last_) < 0.1 && done_ < total_) return;
    const int width = 30, fill = int(double(width) * done_ / total_);
    std::fprintf(stderr, "\r%s [%s%s] %d/%d %s  %.0f s, ETA %.0f s ", what_.c_str(), std::string(size_t(fill), '#').c_str(),
                 std::string(size_t(width - fill), '.').c_str(), done_, total_, unit_.c_str(), el, eta);
    drawn_ = true;
  } else {
    // Lines only for work that lasts: the first after 2 s, then every 5 s.
    if (since(last_) < (drawn_ ? 5.0 : 2.0) || done_ >= total_) return;
    std::fprintf(stderr, "%s: %d/%d %s, %.0f s, ETA %.0f s\n", what_.c_str(), done_, total_, unit_.c_str(), el, eta);
    drawn_ = true;
  }
  std::fflush(stderr);
  last_ = std::chrono::steady_clock::now();
}

void Progress::finish() {
  if (finished_) return;
  finished_ = true;
  if (!drawn_) return;
  if (tty_)
    std::fprintf(stderr, "\r%*s\r", 100, "");
  else
    std::fprintf(stderr, "%s: %d/%d %s in %.1f s\n", what_.c_str(), done_, total_, unit_.c_str(), since(start_));
}

}  // namespace nrmf::cli
