// The semform command line (CLI.md): sub-commands in the style of git. The
// options of every command and what the executable runs without the voxel
// engine (runHere); dispatch.cpp runs the rest.

#include "cli_common.h"
#include "semform/kernel/feature_model.h"
#include "semform/kernel/json_reader.h"
#include "semform/kernel/json_writer.h"
#include "semform/nurbs/error.h"
#include "semform/nurbs/progress.h"
#include "semform/nurbs/suggest.h"

#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <deque>
#include <exception>
#include <functional>
#include <iostream>
#include <memory>
#include <mutex>
#include <optional>
#include <tbb/global_control.h>
#include <thread>
#include <unistd.h>

namespace semform::cli {

void printJson(const nlohmann::ordered_json& document) {
  std::cout << dumpFinite(document, 2) << "\n";
}

namespace {

double parseNumber(const std::string& s, const std::string& option) {
  char* end = nullptr;
  const double v = std::strtod(s.c_str(), &end);
  if (s.empty() || *end != '\0')
    throw UsageError{option + " expects a number, got '" + s + "'"};
  return v;
}
} // namespace

double positiveNumberOption(const std::string& text, const std::string& option) {
  const double v = parseNumber(text, option);
  if (!(v > 0) || !std::isfinite(v))
    throw UsageError{option + " expects a positive number, got '" + text + "'"};
  return v;
}

long long wholeNumberOption(const std::string& text, const std::string& option, long long lo, long long hi) {
  const double v = parseNumber(text, option);
  if (v != std::floor(v) || v < static_cast<double>(lo) || v > static_cast<double>(hi))
    throw UsageError{option + " expects a whole number from " + std::to_string(lo) + " to " + std::to_string(hi) +
                     ", got '" + text + "'"};
  return static_cast<long long>(v);
}

namespace {

/// Progress on a terminal (stderr, as git shows it): one line rewritten in
/// place at most ten times a second, erased when its stage finishes.
class TerminalProgress final : public ProgressSink {
public:
  void update(const char* stage, std::size_t done, std::size_t total) noexcept override {
    const std::lock_guard<std::mutex> lock(mutex_);
    if (done >= total) { // a finished stage leaves the line clean for the output
      erase();
      last_ = nullptr;
      return;
    }
    const auto now = std::chrono::steady_clock::now();
    if (stage == last_ && now - shown_ < std::chrono::milliseconds(100))
      return;
    last_ = stage;
    shown_ = now;
    std::fprintf(stderr, "\r\033[Ksemform: %s %zu/%zu", stage, done, total);
    std::fflush(stderr);
    drawn_ = true;
  }
  ~TerminalProgress() override { erase(); }

private:
  void erase() {
    if (drawn_) {
      std::fputs("\r\033[K", stderr);
      std::fflush(stderr);
    }
    drawn_ = false;
  }

  std::mutex mutex_;
  const char* last_ = nullptr;
  std::chrono::steady_clock::time_point shown_{};
  bool drawn_ = false;
};

/// Installs a TerminalProgress for as long as it lives.
struct ProgressGuard {
  TerminalProgress sink;
  ProgressGuard() { setProgressSink(&sink); }
  ~ProgressGuard() { setProgressSink(nullptr); }
  ProgressGuard(const ProgressGuard&) = delete;
  ProgressGuard& operator=(const ProgressGuard&) = delete;
};

} // namespace

struct CommandLine::Impl {
  CLI::App app;
  const char* usage;
  const char* description;
  // Stable storage for what the command registered (deques never move their elements).
  std::deque<std::vector<std::string>> given; // each option's values as given
  std::deque<std::string> values;             // the option values handed out
  std::vector<std::string> optionNames, flagNames;
  std::deque<int> flagCounts;
  std::deque<bool> flags;
  std::deque<std::string> positionals; // the values handed out, in order
  std::vector<std::string> rest;       // every positional given, in order
  const bool *json = nullptr, *quiet = nullptr, *help = nullptr;
  const std::string *threads = nullptr, *memory = nullptr, *voxelSize = nullptr;
  std::unique_ptr<tbb::global_control> limit;
  std::unique_ptr<ProgressGuard> progress;
  Impl(const char* u, const char* d) : usage(u), description(d) {}
};

CommandLine::CommandLine(const char* usage, const char* description)
    : impl_(std::make_unique<Impl>(usage, description)) {
  CLI::App& app = impl_->app;
  app.set_help_flag(); // the help is ours: the usage line and the description
  app.allow_extras(true);
  app.add_option("positionals", impl_->rest);
  impl_->json = &flag("--json");
  impl_->quiet = &flag("--quiet");
  impl_->help = &flag("-h,--help");
  impl_->threads = &option("--threads");
  impl_->memory = &option("--memory");
  impl_->voxelSize = &option("--voxel-size");
}

CommandLine::~CommandLine() = default;

const std::string& CommandLine::option(const char* name) {
  impl_->given.emplace_back();
  impl_->values.emplace_back();
  impl_->optionNames.emplace_back(name);
  impl_->app.add_option(name, impl_->given.back())
      ->expected(1)
      ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll)
      ->allow_extra_args(false);
  return impl_->values.back();
}

const bool& CommandLine::flag(const char* name) {
  impl_->flagCounts.push_back(0);
  impl_->flags.push_back(false);
  for (const auto& n : CLI::detail::split(name, ','))
    impl_->flagNames.push_back(n);
  impl_->app.add_flag(name, impl_->flagCounts.back());
  return impl_->flags.back();
}

const std::string& CommandLine::positional(const char* /*name: the usage line shows it*/) {
  impl_->positionals.emplace_back();
  return impl_->positionals.back();
}

bool CommandLine::parse(const std::vector<std::string>& args) {
  Impl& m = *impl_;
  const std::string usage = std::string("\nusage: ") + m.usage;
  std::vector<std::string> reversed(args.rbegin(), args.rend()); // CLI11 takes them last first
  try {
    m.app.parse(reversed);
  } catch (const CLI::ArgumentMismatch& e) {
    // The option that ran out of values is the first word of CLI11's message.
    const std::string what = e.what();
    throw UsageError{what.substr(0, what.find(':')) + " needs a value" + usage};
  } catch (const CLI::ParseError& e) {
    throw UsageError{std::string(e.what()) + usage};
  }
  for (std::size_t i = 0; i < m.flags.size(); ++i)
    m.flags[i] = m.flagCounts[i] > 0; // a repeated flag is the flag (as git reads it)
  if (*m.help) {
    std::cout << "usage: " << m.usage << m.description;
    return false;
  }
  for (const auto& extra : m.app.remaining())
    if (extra.size() > 1 && extra[0] == '-' && extra != "--") {
      std::vector<std::string> known = m.optionNames;
      known.insert(known.end(), m.flagNames.begin(), m.flagNames.end());
      const std::string name = extra.substr(0, extra.find('=')); // --vox=1 is the option --vox
      throw UsageError{"unknown option '" + name + "'" + didYouMean(name, known) + usage};
    }
  for (std::size_t i = 0; i < m.given.size(); ++i) {
    const std::string& name = m.optionNames[i];
    const auto& v = m.given[i];
    for (const auto& x : v)
      if (x.empty())
        throw UsageError{name + " needs a value (it was given an empty one)"};
    for (const auto& x : v)
      if (x != v.front())
        throw UsageError{name + " is given twice ('" + v.front() + "' and '" + x + "')"};
    m.values[i] = v.empty() ? "" : v.front();
  }
  if (m.rest.size() != m.positionals.size())
    throw UsageError{std::string("usage: ") + m.usage};
  for (std::size_t i = 0; i < m.rest.size(); ++i)
    m.positionals[i] = m.rest[i];
  common_.json = *m.json;
  common_.quiet = *m.quiet;
  if (!m.threads->empty()) {
    const double n = parseNumber(*m.threads, "--threads");
    if (n < 1 || n > 1024 || n != static_cast<int>(n))
      throw UsageError{"--threads expects a whole number from 1 to 1024"};
    common_.threads = static_cast<int>(n);
    // For as long as the command runs (results do not depend on it).
    m.limit = std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism,
                                                    static_cast<std::size_t>(common_.threads));
  }
  if (!m.memory->empty()) {
    const double mib = parseNumber(*m.memory, "--memory");
    if (!(mib >= 1) || mib > 1e9 || mib != std::floor(mib))
      throw UsageError{"--memory expects a whole number of MiB from 1, got '" + *m.memory + "'"};
    common_.memoryBytes = static_cast<std::size_t>(mib) << 20;
  }
  if (!m.voxelSize->empty()) {
    common_.voxelSize = parseNumber(*m.voxelSize, "--voxel-size");
    if (!(common_.voxelSize > 0))
      throw UsageError{"--voxel-size must be positive"};
  }
  // Long stages show their progress when a person watches (stderr is a
  // terminal) and did not ask for quiet; never in pipes, files or tests.
  if (!common_.quiet && ::isatty(STDERR_FILENO) == 1)
    m.progress = std::make_unique<ProgressGuard>();
  return true;
}

session::SessionOptions sessionOptions(const CommonOptions& common) {
  session::SessionOptions so;
  so.voxelSize = common.voxelSize;
  so.memoryBudget = common.memoryBytes;
  return so;
}

} // namespace semform::cli

namespace {
const char* kUsage =
    "usage: semform <command> [options]\n"
    "\n"
    "commands:\n"
    "  nurbs eval FILE                      evaluate NURBS curves and surfaces (JSON out)\n"
    "  nurbs tessellate FILE --out MESH     tessellate a B-rep (.obj, .ply, .stl) with a certified error bound\n"
    "  solve MODEL [--mesh FILE]            solve every feature: parameters, points, exact B-reps\n"
    "  cells MODEL                          cellular model: cells, owners, volumes, overlapping features\n"
    "  export MODEL --out DIR               level sets (.vdb) and the labelled boundary mesh (.ply)\n"
    "  mesh MODEL --out FILE.(msh|vtu)      tetrahedra in every material cell, patches named by feature face\n"
    "  render MODEL --out FILE.png          a picture of the model, cells coloured by owner list\n"
    "  check MODEL                          validity maintenance on the model as it stands (exit 1: invalid)\n"
    "  edit MODEL OPS [--out FILE]          apply operations with validity maintenance; refused ones roll back\n"
    "  validate-class LIBRARY CLASS         sample a class's parameter space; where does the class itself fail\n"
    "  serve MODEL [--port N]               the Model Validity Manager in the browser (page and JSON API)\n"
    "  sweep MODEL SWEEP.json               the model at many parameter values, valid or not (MPI: mpirun -np K)\n"
    "\n"
    "common options: --json, --quiet, --threads N, --voxel-size H, --memory MiB, --help\n"
    "exit codes: 0 success/valid, 1 model invalid, 2 bad input or usage, 3 internal error\n";

const char* const kCommandNames[] = {"nurbs", "solve", "cells",          "export", "mesh", "render",
                                     "check", "edit",  "validate-class", "serve",  "sweep"};
} // namespace

namespace semform::cli {

int guarded(const std::function<int()>& command) {
  try {
    return command();
  } catch (const UsageError& e) {
    std::cerr << "semform: " << semform::shortenQuoted(e.message) << "\n";
    return kExitBadInput;
  } catch (const semform::FeatureError& e) {
    std::cerr << "semform: " << semform::shortenQuoted(e.what()) << " [stage: " << e.stage() << "]\n";
    return kExitBadInput;
  } catch (const semform::InputError& e) {
    std::cerr << "semform: " << semform::shortenQuoted(e.what()) << "\n";
    return kExitBadInput;
  } catch (const std::bad_alloc&) {
    // The machine (or an address-space limit) gave less than the budget
    // promised: a refusal of the input's size, not a defect.
    std::cerr << "semform: out of memory: the input needs more memory than this process can have; use a larger voxel "
                 "size, a smaller document, or a smaller --memory budget than the machine's limit\n";
    return kExitBadInput;
  } catch (const std::exception& e) {
    std::cerr << "semform: internal error: " << e.what() << "\n";
    return kExitInternal;
  }
}

std::optional<int> runHere(const std::vector<std::string>& args, bool refuseEdits) {
  std::optional<int> done;
  const int code = guarded([&]() -> int {
    if (args.empty() || args[0] == "--help" || args[0] == "-h" || args[0] == "help") {
      std::cout << kUsage;
      return *(done = args.empty() ? kExitBadInput : kExitOk);
    }
    if (args[0] == "--version") {
      std::cout << "semform 0.1.0\n";
      return *(done = kExitOk);
    }
    const std::string& cmd = args[0];
    const std::vector<std::string> rest(args.begin() + 1, args.end());
    if (cmd == "nurbs")
      return *(done = runNurbs(rest));
    if (cmd == "solve")
      return *(done = runSolve(rest));
    if (cmd == "edit" && refuseEdits)
      return (done = editRefusedOnDocument(rest)).value_or(kExitOk);
    if (std::find(std::begin(kCommandNames), std::end(kCommandNames), cmd) != std::end(kCommandNames))
      return kExitOk; // the engine's
    const std::vector<std::string> names(std::begin(kCommandNames), std::end(kCommandNames));
    std::cerr << "semform: unknown command '" << cmd << "'" << didYouMean(cmd, names) << "\n\n" << kUsage;
    return *(done = kExitBadInput);
  });
  if (code != kExitOk && !done)
    done = code; // thrown: its message is printed
  return done;
}

} // namespace semform::cli
