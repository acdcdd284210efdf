// STEP export without Open CASCADE in every process. OCCT's translator lives
// in a plugin, libsemform_step.so, loaded the first time a process writes
// STEP. Linked into the CLI, OCCT's twenty libraries cost every command about
// 55 ms of dynamic-linker symbol binding at start-up (docs/benchmarks.md),
// although only `export` writes STEP.

#include "semform/io/step.h"

#include "semform/nurbs/error.h"
#include "step_plugin.h"

#include <cstdlib>
#include <dlfcn.h>
#include <filesystem>
#include <mutex>

namespace semform::io {

namespace {

namespace fs = std::filesystem;

constexpr const char* kPluginName = "libsemform_step.so";

/// Where the plugin may be, in order: SEMFORM_STEP_PLUGIN when set (that file
/// only); installed beside the program or library this code is linked into
/// (bin/ → lib/semform/, lib/ → lib/semform/); where this build put it; and
/// the install prefix semform was configured with.
std::vector<fs::path> candidates() {
  if (const char* env = std::getenv("SEMFORM_STEP_PLUGIN"); env && *env)
    return {fs::path(env)};
  std::vector<fs::path> out;
  const auto add = [&](const fs::path& p) {
    for (const auto& q : out)
      if (q == p)
        return;
    out.push_back(p);
  };
  std::error_code ec;
  if (const fs::path exe = fs::canonical("/proc/self/exe", ec); !ec)
    add((exe.parent_path() / ".." / "lib" / "semform" / kPluginName).lexically_normal());
  Dl_info info{};
  if (::dladdr(reinterpret_cast<void*>(&candidates), &info) && info.dli_fname && *info.dli_fname)
    if (const fs::path self = fs::canonical(info.dli_fname, ec); !ec) {
      add((self.parent_path() / ".." / "lib" / "semform" / kPluginName).lexically_normal());
      add(self.parent_path() / "semform" / kPluginName);
    }
  add(fs::path(SEMFORM_STEP_PLUGIN_BUILT));
  add(fs::path(SEMFORM_STEP_PLUGIN_INSTALLED));
  return out;
}

struct Plugin {
  detail::StepEntry entry = nullptr;
  std::string why; ///< when entry is null: what was tried and what failed
};

const Plugin& plugin() {
  static Plugin p;
  static std::once_flag once;
  std::call_once(once, [] {
    std::string tried;
    for (const auto& c : candidates()) {
      tried += (tried.empty() ? "" : ", ") + c.string();
      std::error_code ec;
      if (!fs::exists(c, ec))
        continue;
      // Never closed: OCCT's registrations live until the process ends.
      void* h = ::dlopen(c.c_str(), RTLD_NOW | RTLD_LOCAL);
      if (!h) {
        const char* e = ::dlerror();
        p.why = c.string() + " does not load (" + (e ? e : "unknown error") + ")";
        return;
      }
      p.entry = reinterpret_cast<detail::StepEntry>(::dlsym(h, detail::kStepEntry));
      if (!p.entry)
        p.why = c.string() + " has no entry point " + detail::kStepEntry;
      return;
    }
    p.why = std::string(kPluginName) + " (Open CASCADE's translator) was not found; looked for " + tried +
            " (SEMFORM_STEP_PLUGIN names it)";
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
