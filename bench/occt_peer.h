#pragma once

// Open CASCADE's General Fuse as the benchmarks' exact peer (bench_validity,
// bench_families): which arguments share a solid part, and how much. A
// benchmark-only header: it includes OCCT.

#include <BOPAlgo_CellsBuilder.hxx>
#include <BRepGProp.hxx>
#include <GProp_GProps.hxx>
#include <TopExp_Explorer.hxx>
#include <TopTools_IndexedDataMapOfShapeListOfShape.hxx>
#include <TopTools_ListOfShape.hxx>
#include <TopoDS_Shape.hxx>
#include <algorithm>
#include <map>
#include <set>
#include <utility>
#include <vector>

namespace semform::bench {

/// Open CASCADE's exact cellular decomposition (General Fuse cells), and
/// the pairs of arguments sharing a solid part (with the shared volume when
/// `volumes` is given).
inline std::set<std::pair<int, int>> occtOverlaps(const std::vector<TopoDS_Shape>& shapes,
                                                  std::map<std::pair<int, int>, double>* volumes = nullptr) {
  BOPAlgo_CellsBuilder cb;
  TopTools_ListOfShape args;
  for (const auto& s : shapes)
    args.Append(s);
  cb.SetArguments(args);
  cb.SetRunParallel(Standard_True);
  cb.Perform();
  // Each part (solid) and the arguments it came from.
  TopTools_IndexedDataMapOfShapeListOfShape owners;
  std::vector<std::vector<int>> ownersOf;
  const auto addPart = [&](const TopoDS_Shape& part, int arg) {
    int idx = owners.FindIndex(part);
    if (idx == 0) {
      idx = owners.Add(part, TopTools_ListOfShape());
      ownersOf.emplace_back();
    }
    ownersOf[static_cast<std::size_t>(idx - 1)].push_back(arg);
  };
  for (std::size_t i = 0; i < shapes.size(); ++i)
    for (TopExp_Explorer ex(shapes[i], TopAbs_SOLID); ex.More(); ex.Next()) {
      if (!cb.Images().IsBound(ex.Current())) {
        addPart(ex.Current(), static_cast<int>(i)); // not split
        continue;
      }
      for (const auto& part : cb.Images().Find(ex.Current()))
        addPart(part, static_cast<int>(i));
    }
  std::set<std::pair<int, int>> out;
  for (std::size_t p = 0; p < ownersOf.size(); ++p) {
    const auto& o = ownersOf[p];
    double vol = 0;
    if (volumes && o.size() > 1) {
      GProp_GProps g;
      BRepGProp::VolumeProperties(owners.FindKey(static_cast<int>(p) + 1), g, 1e-9); // adaptive: 1e-9 relative
      vol = g.Mass();
    }
    for (std::size_t a = 0; a < o.size(); ++a)
      for (std::size_t b = a + 1; b < o.size(); ++b) {
        const std::pair<int, int> k{std::min(o[a], o[b]), std::max(o[a], o[b])};
        out.insert(k);
        if (volumes)
          (*volumes)[k] += vol;
      }
  }
  return out;
}

} // namespace semform::bench
