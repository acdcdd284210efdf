// `semform nurbs eval` and `semform nurbs tessellate` (CLI.md, docs/formats.md).

#include "cli_common.h"
#include "geometry_json.h"
#include "semform/kernel/json_reader.h"
#include "semform/nurbs/mesh_io.h"
#include "semform/nurbs/tessellation.h"

#include <functional>
#include <iostream>

namespace semform::cli {

using json = nlohmann::ordered_json;
using namespace semform::nurbs;

namespace {

const char* kEvalUsage = "semform nurbs eval FILE";
const char* kTessUsage = "semform nurbs tessellate FILE --out MESH.(obj|ply|stl) [--tolerance T] [--json]";

json vec(const Vec3& p) {
  return json::array({p.x(), p.y(), p.z()});
}

std::string idOf(const JsonView& v, const char* kind, std::size_t i) {
  if (auto id = v.optional("id"))
    return id->string();
  return std::string(kind) + "[" + std::to_string(i) + "]";
}

/// Parameter check with the error at the parameter's own pointer.
void checkParam(const JsonView& at, const std::string& what, const std::string& id, const std::function<void()>& f) {
  try {
    f();
  } catch (const InputError& e) {
    throw DocumentError(at.file(), at.pointer(), what + " \"" + id + "\": " + e.message());
  }
}

/// Evaluates every entry of `key` (curves or surfaces): each must be an
/// object; its geometry is read by `read` (errors then name the entry's id)
/// and `evaluate(geometry, entry, id, order)` gives its results.
template <class Read, class Eval>
json evaluateEntries(const JsonView& root, const char* key, const char* what, Read&& read, Eval&& evaluate) {
  json out = json::array();
  const auto entries = root.optional(key);
  if (!entries)
    return out;
  const auto list = entries->elements();
  for (std::size_t i = 0; i < list.size(); ++i) {
    const JsonView& entry = list[i];
    if (!entry.isObject())
      entry.fail(std::string("expected a ") + what + " object");
    const std::string id = idOf(entry, key, i);
    decltype(read(entry)) geometry;
    try {
      geometry = read(entry);
    } catch (const DocumentError& e) {
      throw DocumentError(e.file(), e.pointer(), std::string(what) + " \"" + id + "\": " + e.message());
    }
    const int order = entry.has("derivatives") ? entry["derivatives"].integer(0, 10) : 0;
    out.push_back({{"id", id}, {"results", evaluate(geometry, entry, id, order)}});
  }
  return out;
}

int runEval(std::vector<std::string> args) {
  CommandLine cl(kEvalUsage, "\n\nEvaluates NURBS curves and surfaces; JSON on stdout (see CLI.md).\n");
  const std::string& file = cl.positional("FILE");
  if (!cl.parse(args))
    return kExitOk;
  const nlohmann::json doc = readJsonFile(file);
  const JsonView root(doc, file);
  root.expectObject({"curves", "surfaces"});
  json out = json::object();
  out["curves"] = evaluateEntries(
      root, "curves", "curve",
      [](const JsonView& e) {
        return readNurbsCurve(e, {"id", "evaluate", "derivatives"});
      },
      [&](const NurbsCurve& c, const JsonView& entry, const std::string& id, int order) {
        json results = json::array();
        if (auto ev = entry.optional("evaluate"))
          for (const auto& uv : ev->elements()) {
            const double u = uv.number();
            checkParam(uv, "curve", id, [&] { c.checkParameter(u); });
            const auto d = c.derivatives(u, order);
            json r = {{"u", u}, {"point", vec(d[0])}};
            json ders = json::array();
            for (const auto& x : d)
              ders.push_back(vec(x));
            r["derivatives"] = ders;
            results.push_back(r);
          }
        return results;
      });
  out["surfaces"] = evaluateEntries(
      root, "surfaces", "surface",
      [](const JsonView& e) {
        return readNurbsSurface(e, {"id", "evaluate", "derivatives"});
      },
      [&](const NurbsSurface& s, const JsonView& entry, const std::string& id, int order) {
        json results = json::array();
        if (auto ev = entry.optional("evaluate"))
          for (const auto& pv : ev->elements()) {
            if (!pv.isArray() || pv.size() != 2)
              pv.fail("surface \"" + id + "\": expected a parameter pair [u, v]");
            const auto uv = pv.elements();
            const double u = uv[0].number(), v = uv[1].number();
            checkParam(pv, "surface", id, [&] { s.checkParameters(u, v); });
            // derivatives[k][l] for 0 <= k, l <= order (a full square, so that
            // the mixed S_uv of CLI.md's order-1 example is present).
            const int D = 2 * order + 1;
            std::vector<Vec3> d(static_cast<std::size_t>(D * D));
            s.derivatives(u, v, 2 * order, d.data());
            json ders = json::array();
            for (int k = 0; k <= order; ++k) {
              json row = json::array();
              for (int l = 0; l <= order; ++l)
                row.push_back(vec(d[static_cast<std::size_t>(k * D + l)]));
              ders.push_back(row);
            }
            results.push_back({{"u", u}, {"v", v}, {"point", vec(d[0])}, {"derivatives", ders}});
          }
        return results;
      });
  printJson(out);
  return kExitOk;
}

int runTessellate(std::vector<std::string> args) {
  CommandLine cl(kTessUsage,
                 "\n\nTessellates a B-rep described in JSON (docs/formats.md) into a watertight mesh whose\n"
                 "deviation from the exact surfaces is certified below the tolerance.\n");
  const std::string& outPath = cl.option("--out");
  const std::string& tolArg = cl.option("--tolerance");
  const std::string& file = cl.positional("FILE");
  if (!cl.parse(args))
    return kExitOk;
  const CommonOptions& common = cl.common();
  if (outPath.empty())
    throw UsageError{std::string("--out is required\nusage: ") + kTessUsage};
  const MeshFormat format = meshFormatFromPath(outPath);
  const nlohmann::json doc = readJsonFile(file);
  const JsonView root(doc, file);
  root.expectObject({"solid", "tolerance", "geometric_tolerance"});
  double tol = root.has("tolerance") ? root["tolerance"].positive() : 0.01;
  if (!tolArg.empty()) {
    char* end = nullptr;
    tol = std::strtod(tolArg.c_str(), &end);
    if (*end != '\0' || !(tol > 0))
      throw UsageError{"--tolerance expects a positive number"};
  }
  const double gtol = root.has("geometric_tolerance") ? root["geometric_tolerance"].positive() : 1e-6;
  const Brep brep = readSolid(root["solid"], gtol);
  const TriangleMesh mesh = tessellate(brep, {tol});
  std::string why;
  const bool closed = isClosedManifold(mesh, &why);
  writeMesh(outPath, mesh, format);
  json faces = json::array();
  for (const auto& f : brep.faces())
    faces.push_back(f.role);
  const json summary = {{"out", outPath},
                        {"faces", faces},
                        {"vertices", mesh.vertices.size()},
                        {"triangles", mesh.triangles.size()},
                        {"tolerance", tol},
                        {"error_bound", mesh.errorBound},
                        {"watertight", closed},
                        {"volume", brep.volume()},
                        {"area", brep.area()},
                        {"mesh_volume", meshVolume(mesh)}};
  if (common.json) {
    printJson(summary);
  } else if (!common.quiet) {
    std::cout << "wrote " << outPath << ": " << mesh.triangles.size() << " triangles, " << mesh.vertices.size()
              << " vertices, " << brep.faces().size() << " faces\n"
              << "certified error bound " << mesh.errorBound << " (asked " << tol << "), "
              << (closed ? "watertight" : "NOT watertight: " + why) << "\n"
              << "exact volume " << brep.volume() << ", exact area " << brep.area() << "\n";
  }
  return closed ? kExitOk : kExitInternal;
}

} // namespace

int runNurbs(std::vector<std::string> args) {
  if (args.empty() || args[0] == "--help" || args[0] == "-h") {
    std::cout << "usage:\n  " << kEvalUsage << "\n  " << kTessUsage << "\n";
    return args.empty() ? kExitBadInput : kExitOk;
  }
  const std::string sub = args[0];
  args.erase(args.begin());
  if (sub == "eval")
    return runEval(std::move(args));
  if (sub == "tessellate")
    return runTessellate(std::move(args));
  throw UsageError{"unknown nurbs command '" + sub + "' (eval, tessellate)"};
}

} // namespace semform::cli
