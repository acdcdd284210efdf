// Process start-up (issue 26 item 4), and export against cells (issue 27),
// from the shell. Start-up: a command from the shell, the document
// to the answer, as a user's script runs it hundreds of times. The
// executable runs what needs no voxels itself and loads the voxel engine
// (libsemform_engine.so) only to sample; its baseline, in the same run, is
// the same command line with everything linked up front (semform_whole, as
// the executable was built before). Each iteration spawns one process and
// waits for it; stdout and stderr go to /dev/null.

#include <benchmark/benchmark.h>
#include <cstdio>
#include <cstdlib>
#include <fcntl.h>
#include <filesystem>
#include <fstream>
#include <spawn.h>
#include <stdexcept>
#include <string>
#include <sys/wait.h>
#include <unistd.h>
#include <vector>

extern char** environ;

namespace {

const std::string kSrc = SEMFORM_SOURCE_DIR;

/// One run of `binary args...`; its exit code.
int spawn(const std::string& binary, const std::vector<std::string>& args) {
  std::vector<char*> argv{const_cast<char*>(binary.c_str())};
  for (const auto& a : args)
    argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  posix_spawn_file_actions_t io;
  posix_spawn_file_actions_init(&io);
  posix_spawn_file_actions_addopen(&io, 1, "/dev/null", O_WRONLY, 0);
  posix_spawn_file_actions_addopen(&io, 2, "/dev/null", O_WRONLY, 0);
  pid_t pid = 0;
  const int err = posix_spawn(&pid, binary.c_str(), &io, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&io);
  if (err != 0)
    throw std::runtime_error("cannot run " + binary);
  int status = 0;
  waitpid(pid, &status, 0);
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

/// A file in the temporary folder holding `text` (written once).
std::string temp(const std::string& name, const std::string& text) {
  const auto path = std::filesystem::temp_directory_path() / ("semform_bench_startup_" + name);
  std::ofstream(path) << text;
  return path.string();
}

/// The rods family's document (bench/families/families.py rods 100).
const std::string& rods100() {
  static const std::string path = [] {
    const auto p = std::filesystem::temp_directory_path() / "semform_bench_startup_rods_100.json";
    const std::string cmd = "/usr/bin/python3 " + kSrc + "/bench/families/families.py rods 100 > " + p.string();
    if (std::system(cmd.c_str()) != 0)
      throw std::runtime_error(cmd + " failed");
    return p.string();
  }();
  return path;
}

enum Command { kVersion, kSolveRods, kTypo, kCells };
const char* const kNames[] = {"version", "solve_rods_100", "typo_bracket", "cells_bracket"};

std::vector<std::string> argsOf(int command) {
  switch (command) {
  case kVersion: return {"--version"};
  case kSolveRods: return {"solve", rods100()};
  case kTypo: // a rib thickness of 350 for 6: refused on the document alone
    return {"edit", kSrc + "/examples/bracket.json",
            temp("typo.json", R"([{"op": "modify", "feature": "rib", "params": {"thickness": 350}}])")};
  default: return {"cells", kSrc + "/examples/bracket.json"}; // samples: the engine is loaded
  }
}

void run(benchmark::State& state, const std::string& binary) {
  const auto args = argsOf(static_cast<int>(state.range(0)));
  const int expected = state.range(0) == kTypo ? 1 : 0;
  for (auto _ : state)
    if (spawn(binary, args) != expected) {
      state.SkipWithError(("unexpected exit code from " + binary).c_str());
      break;
    }
  state.SetLabel(kNames[state.range(0)]);
}

void BM_Startup_semform(benchmark::State& state) {
  run(state, SEMFORM_BIN);
}
void BM_Startup_linked_up_front(benchmark::State& state) {
  run(state, SEMFORM_WHOLE);
}

// Export against cells (issue 27: "export ≤ 1.5× its cells time in the same
// run"), block + 100 rods from the shell: the document to the files, and
// the baseline `cells --json` of the same document.
void BM_Shell_cells_rods100(benchmark::State& state) {
  for (auto _ : state)
    if (spawn(SEMFORM_BIN, {"cells", rods100(), "--json"}) != 0) {
      state.SkipWithError("semform cells failed");
      break;
    }
}
void BM_Shell_export_rods100(benchmark::State& state) {
  const std::string dir = (std::filesystem::temp_directory_path() / "semform_bench_export_rods_100").string();
  for (auto _ : state)
    if (spawn(SEMFORM_BIN, {"export", rods100(), "--out", dir}) != 0) {
      state.SkipWithError("semform export failed");
      break;
    }
  std::filesystem::remove_all(dir);
}

// The volume mesh against cells (issue 27: "mesh of the same model at
// --size 2 under 60 s and 4 GB"), from the shell.
void BM_Shell_mesh_rods100(benchmark::State& state) {
  const std::string out = (std::filesystem::temp_directory_path() / "semform_bench_mesh_rods_100.msh").string();
  for (auto _ : state)
    if (spawn(SEMFORM_BIN, {"mesh", rods100(), "--size", "2", "--out", out}) != 0) {
      state.SkipWithError("semform mesh failed");
      break;
    }
  std::filesystem::remove(out);
}

} // namespace

BENCHMARK(BM_Shell_cells_rods100)->Iterations(3)->UseRealTime()->Unit(benchmark::kSecond);
BENCHMARK(BM_Shell_export_rods100)->Iterations(1)->UseRealTime()->Unit(benchmark::kSecond);
BENCHMARK(BM_Shell_mesh_rods100)->Iterations(1)->UseRealTime()->Unit(benchmark::kSecond);
BENCHMARK(BM_Startup_semform)->DenseRange(kVersion, kCells)->UseRealTime()->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Startup_linked_up_front)->DenseRange(kVersion, kCells)->UseRealTime()->Unit(benchmark::kMillisecond);

BENCHMARK_MAIN();
