#pragma once

// Shared by the libFuzzer targets (fuzz/README.md): the input written to a
// file in the fuzzing work folder, the command line run on it in process
// with its output captured, and an abort — a finding — on anything the
// error contract does not allow: an internal error (exit 3), an exception
// escaping, a non-finite number or a `null` in a `--json` document.

#include "cli_common.h"

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

namespace semform::fuzz {

/// The work folder: $SEMFORM_FUZZ_WORK, else one beside the build. It holds
/// `classes` (a link to examples/classes, so that the seeds' includes resolve)
/// and the files each run writes.
inline const std::filesystem::path& workDir() {
  static const std::filesystem::path dir = [] {
    const char* env = std::getenv("SEMFORM_FUZZ_WORK");
    std::filesystem::path d = env && *env ? env : SEMFORM_FUZZ_DEFAULT_WORK;
    d /= std::to_string(::getpid());
    std::filesystem::create_directories(d);
    const auto classes = d / "classes";
    if (!std::filesystem::exists(classes))
      std::filesystem::create_directory_symlink(std::filesystem::path(SEMFORM_SOURCE_DIR) / "examples" / "classes",
                                                classes);
    return d;
  }();
  return dir;
}

/// Writes the input to `name` in the work folder; its path.
inline std::string writeInput(const char* name, const std::uint8_t* data, std::size_t size) {
  const std::string path = (workDir() / name).string();
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  return path;
}

[[noreturn]] inline void finding(const std::string& what, const std::string& detail) {
  std::fprintf(stderr, "semform fuzz finding: %s\n%s\n", what.c_str(), detail.c_str());
  std::abort();
}

/// Runs `semform ARGS` in process: its exit code; aborts on exit 3 or when
/// a `--json` document on stdout holds `null` (a number nlohmann could not write).
inline int runCli(std::vector<std::string> args) {
  std::ostringstream out, err;
  std::streambuf* o = std::cout.rdbuf(out.rdbuf());
  std::streambuf* e = std::cerr.rdbuf(err.rdbuf());
  const int rc = cli::run(args);
  std::cout.rdbuf(o);
  std::cerr.rdbuf(e);
  std::string line;
  for (const auto& a : args)
    line += " " + a;
  if (rc == cli::kExitInternal)
    finding("internal error (exit 3) from semform" + line, err.str());
  if (rc != cli::kExitBadInput && out.str().find("null") != std::string::npos)
    finding("null in the output of semform" + line, out.str().substr(0, 4000));
  if (rc == cli::kExitBadInput && err.str().find("semform: ") == std::string::npos)
    finding("a refusal without a message from semform" + line, err.str());
  return rc;
}

} // namespace semform::fuzz
