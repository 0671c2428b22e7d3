// Running the `nrmf` binary from tests: exit code, stdout and stderr, and the input-error contract
// of DESIGN §4 (exit 1, one "nrmf: error:" line, no output and no temporary file left).
#pragma once

#include <gtest/gtest.h>
#include <sys/wait.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "host/io/text_file.hpp"
#include "kernels/parallel/cluster.hpp"
#include "test_support.hpp"

namespace nrmf::test {

namespace fs = std::filesystem;

struct Result {
  int code;
  std::string out, err;
};

// `prefix` goes before the binary (a shell `ulimit`, `timeout`).
inline Result run(const std::string& args, const std::string& prefix = "") {
  static const fs::path dir = scratch("cli_io");
  const std::string out = (dir / "stdout").string(), err = (dir / "stderr").string();
  const std::string cmd = prefix + std::string(NRMF_BINARY) + " " + args + " >" + out + " 2>" + err;
  const int status = std::system(cmd.c_str());
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, io::read_file(out), io::read_file(err)};
}

// Any command line (for tools such as a headless browser).
inline Result run_program(const std::string& cmd) {
  static const fs::path dir = scratch("program_io");
  const std::string out = (dir / "stdout").string(), err = (dir / "stderr").string();
  const int status = std::system((cmd + " >" + out + " 2>" + err).c_str());
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, io::read_file(out), io::read_file(err)};
}

// mpirun for two ranks on one machine, as root in CI (shared memory, no network).
inline const char* kMpirun2 = "OMPI_MCA_btl=self,vader mpirun --allow-run-as-root --oversubscribe -n 2 ";

// MPI tests fail in CI without MPI or mpirun and skip visibly elsewhere.
#define NRMF_REQUIRE_MPIRUN()                                                                      \
  do {                                                                                             \
    if (!::nrmf::parallel::mpi_built() || std::system("command -v mpirun >/dev/null 2>&1") != 0) { \
      if (std::getenv("CI")) FAIL() << "nrmf was built without MPI or mpirun is missing";          \
      GTEST_SKIP() << "nrmf was built without MPI or mpirun is missing";                           \
    }                                                                                              \
  } while (0)

inline bool have_program(const char* name) { return std::system((std::string("command -v ") + name + " >/dev/null 2>&1").c_str()) == 0; }

// A Debian program a test needs (headless Chromium for the viewer, Blender for the BVH interchange):
// the test fails in CI when it is missing and skips visibly elsewhere.
#define NRMF_REQUIRE_PROGRAM(name)                                                  \
  do {                                                                              \
    if (!::nrmf::test::have_program(name)) {                                        \
      if (std::getenv("CI")) FAIL() << name << " is not installed";                 \
      GTEST_SKIP() << name << " is not installed (apt-get install " << name << ")"; \
    }                                                                               \
  } while (0)
#define NRMF_REQUIRE_CHROMIUM() NRMF_REQUIRE_PROGRAM("chromium")
#define NRMF_REQUIRE_BLENDER() NRMF_REQUIRE_PROGRAM("blender")

// PAGE#selftest in headless Chromium: the JSON a viewer page writes into <pre id="selftest">, or
// null after a test failure saying why there is none.
inline nlohmann::json viewer_selftest(const fs::path& page) {
  const Result r =
      run_program("timeout 60 chromium --headless --no-sandbox --disable-gpu --dump-dom 'file://" + page.string() + "#selftest'");
  const size_t at = r.out.find("<pre id=\"selftest\">");
  if (r.code != 0 || at == std::string::npos) {
    ADD_FAILURE() << "chromium exit " << r.code << ", no self-test output: " << r.err << r.out.substr(0, 400);
    return nullptr;
  }
  return nlohmann::json::parse(r.out.substr(at + 19, r.out.find("</pre>", at) - at - 19));
}

inline void write_text(const fs::path& p, const std::string& s) {
  std::ofstream f(p, std::ios::binary);
  f << s;
}

// A CSV file as rows of cells; quotes group cells that hold commas (the benchmarks' method names).
inline std::vector<std::vector<std::string>> read_csv(const fs::path& p) {
  std::ifstream in(p);
  std::vector<std::vector<std::string>> rows;
  for (std::string line; std::getline(in, line);) {
    std::vector<std::string> cells(1);
    bool quoted = false;
    for (char c : line)
      if (c == '"')
        quoted = !quoted;
      else if (c == ',' && !quoted)
        cells.emplace_back();
      else
        cells.back() += c;
    rows.push_back(cells);
  }
  return rows;
}

inline void expect_input_error(const std::string& args, const fs::path& must_not_exist, const std::string& prefix = "") {
  const Result r = run(args, prefix);
  EXPECT_EQ(r.code, 1) << args << "\n" << r.err;
  EXPECT_EQ(r.err.rfind("nrmf: error: ", 0), 0u) << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << "one line expected: " << r.err;
  EXPECT_FALSE(fs::exists(must_not_exist)) << "partial output left: " << must_not_exist;
  // Nor a temporary file beside it.
  for (const auto& e : fs::directory_iterator(must_not_exist.parent_path()))
    EXPECT_EQ(e.path().string().find(".tmp."), std::string::npos) << e.path();
}

}  // namespace nrmf::test
