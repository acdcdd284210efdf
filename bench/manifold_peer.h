#pragma once

// Manifold (manifold-3d from npm, run by node) as the benchmarks' mesh peer
// (bench_validity, bench_families): runs bench/manifold/overlaps.mjs, as
// scripts/bench installs it, on a scene file and returns its answer.

#include <cstdio>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>

namespace semform::bench {

/// {"ms": …, "pairs": [[a, b, volume], …]} from the peer in `dir` on the
/// scene at `scene`; nullopt (with the command in `command`) when it failed.
inline std::optional<nlohmann::json> runManifold(const std::string& dir, const std::string& scene,
                                                 std::string& command) {
  command = "node '" + dir + "/overlaps.mjs' '" + scene + "'";
  FILE* p = popen(command.c_str(), "r");
  std::string out;
  char buf[4096];
  while (p && std::fgets(buf, sizeof buf, p))
    out += buf;
  if (!p || pclose(p) != 0)
    return std::nullopt;
  return nlohmann::json::parse(out);
}

} // namespace semform::bench
