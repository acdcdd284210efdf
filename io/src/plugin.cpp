#include "semform/io/plugin.h"

#include <cstdlib>
#include <dlfcn.h>
#include <filesystem>
#include <vector>

namespace semform::io {

namespace {

namespace fs = std::filesystem;

std::vector<fs::path> candidates(const PluginPlaces& places) {
  if (const char* env = std::getenv(places.envVar.c_str()); env && *env)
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
    add((exe.parent_path() / ".." / "lib" / "semform" / places.file).lexically_normal());
  Dl_info info{};
  if (::dladdr(reinterpret_cast<void*>(&candidates), &info) && info.dli_fname && *info.dli_fname)
    if (const fs::path self = fs::canonical(info.dli_fname, ec); !ec) {
      add((self.parent_path() / ".." / "lib" / "semform" / places.file).lexically_normal());
      add(self.parent_path() / "semform" / places.file);
      add(self.parent_path() / places.file);
    }
  if (!places.built.empty())
    add(fs::path(places.built));
  if (!places.installed.empty())
    add(fs::path(places.installed));
  return out;
}

} // namespace

void* loadPluginEntry(const PluginPlaces& places, const char* entry, int flags, std::string* why) {
  std::string tried;
  for (const auto& c : candidates(places)) {
    tried += (tried.empty() ? "" : ", ") + c.string();
    std::error_code ec;
    if (!fs::exists(c, ec))
      continue;
    void* h = ::dlopen(c.c_str(), flags);
    if (!h) {
      const char* e = ::dlerror();
      if (why)
        *why = c.string() + " does not load (" + (e ? e : "unknown error") + ")";
      return nullptr;
    }
    void* f = ::dlsym(h, entry);
    if (!f && why)
      *why = c.string() + " has no entry point " + entry;
    return f;
  }
  if (why)
    *why = "not found; looked for " + tried + " (" + places.envVar + " names it)";
  return nullptr;
}

} // namespace semform::io
