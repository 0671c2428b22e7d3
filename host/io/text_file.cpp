// Whole-file reads and temp-file-plus-rename writes (DESIGN §4, docs/robustness.md "Nothing lost"):
// data is fsync'ed before the rename, and SIGINT/SIGTERM remove the temporary files in flight.
#include "host/io/text_file.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "kernels/error.hpp"

namespace nrmf::io {

namespace {

// Temporary files in flight, in fixed storage a signal handler may read (async-signal-safe).
constexpr int kSlots = 16;
char g_temp[kSlots][4096];
std::atomic<bool> g_used[kSlots];

int register_temp(const std::string& path) {
  if (path.size() >= sizeof g_temp[0]) return -1;
  for (int i = 0; i < kSlots; ++i) {
    bool expected = false;
    if (g_used[i].compare_exchange_strong(expected, true)) {
      std::memcpy(g_temp[i], path.c_str(), path.size() + 1);
      return i;
    }
  }
  return -1;
}

void release_temp(int slot) {
  if (slot >= 0) g_used[slot].store(false);
}

char g_signal_line[256];
size_t g_signal_line_len = 0;

extern "C" void remove_temps_and_exit(int sig) {
  if (g_signal_line_len) {
    const ssize_t w = ::write(2, g_signal_line, g_signal_line_len);
    (void)w;
  }
  for (int i = 0; i < kSlots; ++i)
    if (g_used[i].load()) ::unlink(g_temp[i]);
  std::signal(sig, SIG_DFL);
  std::raise(sig);
}

void fsync_path(const std::string& path) {
  const int fd = ::open(path.c_str(), O_RDONLY);
  if (fd >= 0) {
    ::fsync(fd);
    ::close(fd);
  }
}

}  // namespace

void set_signal_line(const std::string& line) {
  g_signal_line_len = std::min(line.size(), sizeof g_signal_line);
  std::memcpy(g_signal_line, line.data(), g_signal_line_len);
}

void remove_temporaries_on_signals() {
  std::signal(SIGINT, remove_temps_and_exit);
  std::signal(SIGTERM, remove_temps_and_exit);
}

std::string read_file(const std::string& path) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) throw Error("cannot read '" + path + "': it is a directory");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error("cannot read '" + path + "': " + std::strerror(errno));
  // One read into a string of the file's size (a stream copy took seconds for a 256^3 grid).
  std::string bytes;
  in.seekg(0, std::ios::end);
  const std::streamoff size = in.tellg();
  if (size > 0) {
    in.seekg(0, std::ios::beg);
    bytes.resize(size_t(size));
    in.read(bytes.data(), size);
    if (in.gcount() != size) throw Error("cannot read '" + path + "': " + std::strerror(errno));
    return bytes;
  }
  // Not seekable (a pipe): read what comes.
  in.clear();
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

AtomicOutput::AtomicOutput(std::string path) : path_(std::move(path)) {
  temp_ = path_ + ".tmp." + std::to_string(::getpid());
  slot_ = register_temp(temp_);
}

AtomicOutput::~AtomicOutput() {
  if (!committed_) std::remove(temp_.c_str());
  release_temp(slot_);
}

void AtomicOutput::commit() {
  fsync_path(temp_);
  if (std::rename(temp_.c_str(), path_.c_str()) != 0) {
    const std::string why = std::strerror(errno);
    std::remove(temp_.c_str());
    throw Error("cannot write '" + path_ + "': " + why);
  }
  committed_ = true;
  release_temp(slot_);
  slot_ = -1;
  const auto dir = std::filesystem::path(path_).parent_path();
  fsync_path(dir.empty() ? "." : dir.string());
}

void write_file_atomic(const std::string& path, const std::string& bytes) {
  AtomicOutput out(path);
  const int fd = ::open(out.temp_path().c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) throw Error("cannot write '" + path + "': " + std::strerror(errno));
  // Fault injection for the interruption tests: write in slices with a pause between them.
  const char* delay = std::getenv("NRMF_TEST_WRITE_DELAY_US");
  const size_t slice = delay ? 4096 : bytes.size();
  for (size_t done = 0; done < bytes.size();) {
    const ssize_t n = ::write(fd, bytes.data() + done, std::min(slice, bytes.size() - done));
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      const std::string why = std::strerror(errno);
      ::close(fd);
      throw Error("cannot write '" + path + "': " + why);
    }
    done += size_t(n);
    if (delay) ::usleep(useconds_t(std::atoi(delay)));
  }
  if (::close(fd) != 0) throw Error("cannot write '" + path + "': " + std::strerror(errno));
  out.commit();
}

}  // namespace nrmf::io
