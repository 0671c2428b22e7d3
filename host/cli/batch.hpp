// Batch processing for the per-file commands: --in may be a folder or a glob; one output
// per input in the --out folder, finished outputs skipped unless --force, a bad file reported and
// passed over, an aggregate metrics file, exit code 1 if any input failed. Under mpirun
// the ranks deal the inputs out dynamically and rank 0 writes the aggregate, which records each
// input's rank and time; the outputs are the files one process writes.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "host/cli/cli.hpp"

namespace nrmf::cli {

// A directory, or a pattern with *, ? or [.
bool is_batch_input(const std::string& in);

// The files of a directory (recursively) or a glob whose extension is one of `extensions`, sorted.
std::vector<std::string> expand_inputs(const std::string& in, const std::vector<std::string>& extensions);

// The file name of `path` without its extension.
std::string stem_of(const std::string& path);

// Runs `one(in, out, options)` for every input, out = OUT_DIR/<stem><out_ext> (an empty out_ext:
// the input's own extension). Writes the aggregate
// to --metrics-out or OUT_DIR/metrics.json. Throws after the last input if any failed.
void run_batch(const std::string& command, const std::string& in, const std::string& out_dir, const std::vector<std::string>& extensions,
               const std::string& out_ext, bool force, const CommonOptions& o,
               const std::function<void(const std::string& in, const std::string& out, const CommonOptions& o)>& one);

}  // namespace nrmf::cli
