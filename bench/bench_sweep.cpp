// Sweeps spread over MPI ranks (issue 28): `mpirun -np K semform sweep`
// from the shell, the document to the answer, each rank on one thread
// (--threads 1). The baseline in the same run is K = 1; the speed-up and
// the share of the time spent outside the samples' own work (start-up,
// each rank's first session, messages, the end's imbalance: 1 − Σ sample
// seconds / (K × wall)) are counters.
//
// The model: a 1000 × 1000 × 20 mm plate with 100 through holes
// (bench/families/large.py holes 100), one hole's radius and depth swept
// (random, seed 1): radius 1–120 and a depth of 15 in one sample of four
// make a third of the samples invalid (neighbours opened, a hole not
// through), so valid and invalid samples (whose whole check costs more)
// are mixed as in a designer's sweep.

#include <benchmark/benchmark.h>
#include <chrono>
#include <cstdlib>
#include <fcntl.h>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <spawn.h>
#include <stdexcept>
#include <string>
#include <sys/wait.h>
#include <unistd.h>
#include <vector>

extern char** environ;

namespace {

const std::string kSrc = SEMFORM_SOURCE_DIR;
namespace fs = std::filesystem;

/// `mpirun -np K semform args...` with OpenMPI's as-root and
/// oversubscription settings; its exit code.
int mpirun(int ranks, const std::vector<std::string>& args) {
  std::vector<std::string> all = {SEMFORM_MPIRUN, "-np", std::to_string(ranks), SEMFORM_BIN};
  all.insert(all.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (auto& a : all)
    argv.push_back(a.data());
  argv.push_back(nullptr);
  std::vector<std::string> env = {"OMPI_ALLOW_RUN_AS_ROOT=1", "OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1",
                                  "OMPI_MCA_rmaps_base_oversubscribe=1",
                                  "OMPI_MCA_btl_vader_single_copy_mechanism=none"};
  for (char** e = environ; *e; ++e)
    env.emplace_back(*e);
  std::vector<char*> envp;
  for (auto& e : env)
    envp.push_back(e.data());
  envp.push_back(nullptr);
  posix_spawn_file_actions_t io;
  posix_spawn_file_actions_init(&io);
  posix_spawn_file_actions_addopen(&io, 1, "/dev/null", O_WRONLY, 0);
  pid_t pid = 0;
  const int err = posix_spawn(&pid, SEMFORM_MPIRUN, &io, nullptr, argv.data(), envp.data());
  posix_spawn_file_actions_destroy(&io);
  if (err != 0)
    throw std::runtime_error("cannot run mpirun");
  int status = 0;
  waitpid(pid, &status, 0);
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

std::string holes100() {
  static const std::string path = [] {
    const auto p = fs::temp_directory_path() / "semform_bench_sweep_holes_100.json";
    const std::string cmd = "/usr/bin/python3 " + kSrc + "/bench/families/large.py holes 100 > " + p.string();
    if (std::system(cmd.c_str()) != 0)
      throw std::runtime_error(cmd + " failed");
    return p.string();
  }();
  return path;
}

std::string sweepFile(int samples, double maxRadius) {
  const auto p = fs::temp_directory_path() /
                 ("semform_bench_sweep_" + std::to_string(samples) + "_" + std::to_string(maxRadius) + ".json");
  std::ofstream(p) << R"({"parameters": {"h44.radius": {"range": [1, )" << maxRadius
                   << R"(]}, "h44.depth": {"values": [20, 20, 20, 15]}}, "method": "random", "samples": )" << samples
                   << R"(, "seed": 1})";
  return p.string();
}

/// Wall seconds of the K = 1 run of each sweep, for the speed-up counter.
std::map<std::string, double>& baseline() {
  static std::map<std::string, double> b;
  return b;
}

void run(benchmark::State& state, int samples, double maxRadius) {
  const int ranks = static_cast<int>(state.range(0));
  const std::string model = holes100(), sweep = sweepFile(samples, maxRadius);
  const std::string out = (fs::temp_directory_path() / "semform_bench_sweep_answer.json").string();
  double wall = 0;
  for (auto _ : state) {
    const auto t0 = std::chrono::steady_clock::now();
    if (mpirun(ranks, {"sweep", model, sweep, "--threads", "1", "--out", out}) != 0)
      state.SkipWithError("semform sweep failed");
    wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    state.SetIterationTime(wall);
  }
  std::ifstream in(out);
  const auto answer = nlohmann::json::parse(in);
  double work = 0;
  for (const auto& s : answer.at("samples"))
    work += s.at("seconds").get<double>();
  const std::string key = std::to_string(samples) + "/" + std::to_string(maxRadius);
  if (ranks == 1)
    baseline()[key] = wall;
  state.counters["samples"] = static_cast<double>(answer.at("samples").size());
  state.counters["valid_fraction"] = answer.at("valid_fraction").get<double>();
  state.counters["sample_seconds"] = work;
  state.counters["outside_fraction"] = 1 - work / (ranks * wall);
  if (baseline().count(key))
    state.counters["speedup_vs_K1"] = baseline()[key] / wall;
}

} // namespace

// 200 samples, a third invalid: K = 1 (the baseline), 2, 4 (oversubscribed on 2 cores).
static void BM_Sweep_holes100_200(benchmark::State& s) {
  run(s, 200, 120);
}
BENCHMARK(BM_Sweep_holes100_200)->Arg(1)->Arg(2)->Arg(4)->UseManualTime()->Iterations(1)->Unit(benchmark::kSecond);

// 1000 samples, radius 1–95 (no neighbour opened; a depth of 15 still makes
// a quarter invalid): the share of the time outside the samples' work.
static void BM_Sweep_holes100_1000(benchmark::State& s) {
  run(s, 1000, 95);
}
BENCHMARK(BM_Sweep_holes100_1000)->Arg(1)->Arg(2)->UseManualTime()->Iterations(1)->Unit(benchmark::kSecond);

BENCHMARK_MAIN();
