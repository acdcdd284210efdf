// The semform command line (CLI.md): sub-commands in the style of git,
// dispatched by run() (the executable's main and the fuzz targets call it).

#include "cli_common.h"
#include "semform/kernel/feature_model.h"
#include "semform/kernel/json_reader.h"
#include "semform/nurbs/error.h"
#include "semform/nurbs/suggest.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <exception>
#include <iostream>
#include <memory>
#include <tbb/global_control.h>
#include <thread>

namespace semform::cli {

std::string takeOption(std::vector<std::string>& args, const std::string& name) {
  std::string value;
  bool given = false;
  for (std::size_t i = 0; i < args.size();) {
    std::string v;
    if (args[i] == name) {
      if (i + 1 >= args.size())
        throw UsageError{name + " needs a value"};
      v = args[i + 1];
      args.erase(args.begin() + static_cast<std::ptrdiff_t>(i), args.begin() + static_cast<std::ptrdiff_t>(i + 2));
    } else if (args[i].rfind(name + "=", 0) == 0) {
      v = args[i].substr(name.size() + 1);
      args.erase(args.begin() + static_cast<std::ptrdiff_t>(i));
    } else {
      ++i;
      continue;
    }
    if (v.empty())
      throw UsageError{name + " needs a value (it was given an empty one)"};
    if (given && v != value)
      throw UsageError{name + " is given twice ('" + value + "' and '" + v + "')"};
    value = v;
    given = true;
  }
  return value;
}

namespace {
/// The pointer of the first non-finite number in j, or "" when all are finite.
std::string firstNonFinite(const nlohmann::ordered_json& j, const std::string& at) {
  if (j.is_number_float())
    return std::isfinite(j.get<double>()) ? "" : (at.empty() ? "/" : at);
  if (j.is_array()) {
    for (std::size_t i = 0; i < j.size(); ++i)
      if (auto p = firstNonFinite(j[i], at + "/" + std::to_string(i)); !p.empty())
        return p;
  } else if (j.is_object()) {
    for (auto it = j.begin(); it != j.end(); ++it)
      if (auto p = firstNonFinite(it.value(), at + "/" + semform::jsonPointerEscape(it.key())); !p.empty())
        return p;
  }
  return "";
}
} // namespace

void printJson(const nlohmann::ordered_json& document) {
  if (const std::string at = firstNonFinite(document, ""); !at.empty())
    throw InputError("result#" + at, "the value is not a finite number: the input's numbers (weights, coordinates, "
                                     "knot spacing) are too extreme to evaluate in double precision");
  std::cout << document.dump(2) << "\n";
}

bool takeFlag(std::vector<std::string>& args, const std::string& name) {
  // A repeated flag is the flag (as git and most tools read it).
  const auto end = std::remove(args.begin(), args.end(), name);
  const bool found = end != args.end();
  args.erase(end, args.end());
  return found;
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

CommonOptions parseCommonOptions(std::vector<std::string>& args) {
  CommonOptions o;
  o.json = takeFlag(args, "--json");
  o.quiet = takeFlag(args, "--quiet");
  o.help = takeFlag(args, "--help") || takeFlag(args, "-h");
  const std::string t = takeOption(args, "--threads");
  if (!t.empty()) {
    const double n = parseNumber(t, "--threads");
    if (n < 1 || n > 1024 || n != static_cast<int>(n))
      throw UsageError{"--threads expects a whole number from 1 to 1024"};
    o.threads = static_cast<int>(n);
  }
  const std::string mem = takeOption(args, "--memory");
  if (!mem.empty()) {
    const double m = parseNumber(mem, "--memory");
    if (!(m >= 1) || m > 1e9 || m != std::floor(m))
      throw UsageError{"--memory expects a whole number of MiB from 1, got '" + mem + "'"};
    o.memoryBytes = static_cast<std::size_t>(m) << 20;
  }
  const std::string h = takeOption(args, "--voxel-size");
  if (!h.empty()) {
    o.voxelSize = parseNumber(h, "--voxel-size");
    if (!(o.voxelSize > 0))
      throw UsageError{"--voxel-size must be positive"};
  }
  return o;
}

session::SessionOptions sessionOptions(const CommonOptions& common) {
  session::SessionOptions so;
  so.voxelSize = common.voxelSize;
  so.memoryBudget = common.memoryBytes;
  return so;
}

bool printHelp(const CommonOptions& common, const char* usage, const char* description) {
  if (common.help)
    std::cout << "usage: " << usage << description;
  return common.help;
}

void expectPositionals(const std::vector<std::string>& args, std::size_t n, const char* usage) {
  for (const auto& a : args)
    if (a.size() > 1 && a[0] == '-') {
      // The options this command takes are the ones its usage line shows.
      std::vector<std::string> known;
      const std::string u = usage;
      for (std::size_t at = u.find("--"); at != std::string::npos; at = u.find("--", at + 2))
        known.push_back(u.substr(at, u.find_first_of(" ]|", at) - at));
      throw UsageError{"unknown option '" + a + "'" + didYouMean(a, known) + "\nusage: " + usage};
    }
  if (args.size() != n)
    throw UsageError{std::string("usage: ") + usage};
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
    "  render MODEL --out FILE.png          a picture of the model, cells coloured by owner list\n"
    "  check MODEL                          validity maintenance on the model as it stands (exit 1: invalid)\n"
    "  edit MODEL OPS [--out FILE]          apply operations with validity maintenance; refused ones roll back\n"
    "  validate-class LIBRARY CLASS         sample a class's parameter space; where does the class itself fail\n"
    "\n"
    "common options: --json, --quiet, --threads N, --voxel-size H, --memory MiB, --help\n"
    "exit codes: 0 success/valid, 1 model invalid, 2 bad input or usage, 3 internal error\n";
}

namespace semform::cli {

int run(std::vector<std::string> args) {
  try {
    if (args.empty() || args[0] == "--help" || args[0] == "-h" || args[0] == "help") {
      std::cout << kUsage;
      return args.empty() ? kExitBadInput : kExitOk;
    }
    if (args[0] == "--version") {
      std::cout << "semform 0.1.0\n";
      return kExitOk;
    }
    const std::string cmd = args[0];
    args.erase(args.begin());
    // --threads N limits TBB for the whole run (results do not depend on it).
    std::unique_ptr<tbb::global_control> threads;
    for (std::size_t i = 0; i + 1 < args.size(); ++i)
      if (args[i] == "--threads") {
        const int n = std::atoi(args[i + 1].c_str());
        if (n >= 1)
          threads = std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism,
                                                          static_cast<std::size_t>(n));
      }
    using Command = int (*)(std::vector<std::string>);
    static const std::pair<const char*, Command> kCommands[] = {
        {"nurbs", runNurbs},   {"solve", runSolve}, {"cells", runCells}, {"export", runExport},
        {"render", runRender}, {"check", runCheck}, {"edit", runEdit},   {"validate-class", runValidateClass}};
    for (const auto& [name, command] : kCommands)
      if (cmd == name)
        return command(std::move(args));
    std::vector<std::string> names;
    for (const auto& entry : kCommands)
      names.emplace_back(entry.first);
    std::cerr << "semform: unknown command '" << cmd << "'" << didYouMean(cmd, names) << "\n\n" << kUsage;
    return kExitBadInput;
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
    std::cerr << "semform: out of memory\n";
    return kExitInternal;
  } catch (const std::exception& e) {
    std::cerr << "semform: internal error: " << e.what() << "\n";
    return kExitInternal;
  }
}

} // namespace semform::cli
