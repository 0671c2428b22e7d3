// Whole-file reads and atomic writes (DESIGN §4: outputs appear complete or not at all).
#pragma once

#include <string>

namespace nrmf::io {

// Throws nrmf::Error("cannot read 'PATH': reason").
std::string read_file(const std::string& path);

// Writes to a temporary file beside `path`, then renames it into place.
void write_file_atomic(const std::string& path, const std::string& bytes);

// Installs SIGINT/SIGTERM handlers that delete the temporary files of writes in flight, then die
// of the signal as before (the `nrmf` command calls it first).
void remove_temporaries_on_signals();
// A line the handlers write to stderr first (a rank of an mpirun job says why it stopped).
void set_signal_line(const std::string& line);

// For writers that need a file name of their own (HDF5): write to temp_path(), then commit().
// Destroying it uncommitted removes the temporary file.
class AtomicOutput {
 public:
  explicit AtomicOutput(std::string path);
  ~AtomicOutput();
  AtomicOutput(const AtomicOutput&) = delete;
  AtomicOutput& operator=(const AtomicOutput&) = delete;
  const std::string& temp_path() const { return temp_; }
  void commit();

 private:
  std::string path_, temp_;
  bool committed_ = false;
  int slot_ = -1;
};

}  // namespace nrmf::io
