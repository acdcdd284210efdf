// STEP export without Open CASCADE in every process. OCCT's translator lives
// in a plugin, libsemform_step.so, loaded the first time a process writes
// STEP. Linked into the CLI, OCCT's twenty libraries cost every command about
// 55 ms of dynamic-linker symbol binding at start-up (docs/benchmarks.md),
// although only `export` writes STEP.

#include "semform/io/step.h"

#include "semform/io/plugin.h"
#include "semform/nurbs/error.h"
#include "step_plugin.h"

#include <cstdlib>
#include <dlfcn.h>
#include <filesystem>
#include <mutex>

namespace semform::io {

namespace {

constexpr const char* kPluginName = "libsemform_step.so";

struct Plugin {
  detail::StepEntry entry = nullptr;
  std::string why; ///< when entry is null: what was tried and what failed
};

const Plugin& plugin() {
  static Plugin p;
  static std::once_flag once;
  std::call_once(once, [] {
    p.entry = reinterpret_cast<detail::StepEntry>(
        loadPluginEntry({kPluginName, "SEMFORM_STEP_PLUGIN", SEMFORM_STEP_PLUGIN_BUILT, SEMFORM_STEP_PLUGIN_INSTALLED},
                        detail::kStepEntry, RTLD_NOW | RTLD_LOCAL, &p.why));
    if (!p.entry && p.why.rfind("not found", 0) == 0)
      p.why = std::string(kPluginName) + " (Open CASCADE's translator) was " + p.why;
  });
  return p;
}

} // namespace

bool stepWriterAvailable(std::string* why) {
  const Plugin& p = plugin();
  if (!p.entry && why)
    *why = p.why;
  return p.entry != nullptr;
}

StepSummary writeStep(const std::string& path, const std::vector<StepSolid>& solids, const std::string& units) {
  const Plugin& p = plugin();
  if (!p.entry)
    throw InputError(path, "STEP export: " + p.why);
  detail::StepCall call;
  call.path = &path;
  call.solids = &solids;
  call.units = &units;
  p.entry(&call);
  if (call.failed)
    throw InputError(call.item, call.message);
  return call.summary;
}

} // namespace semform::io
