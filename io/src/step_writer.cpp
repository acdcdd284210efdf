// STEP export through Open CASCADE's translator: a well-kept, complete AP214
// writer (entities, units, product structure, names) that FreeCAD and every
// OCCT-based client reads; writing STEP by hand would mean re-deriving its
// topology conventions (seams, poles, p-curves) for no gain.
//
// This file is the plugin libsemform_step.so (the only code that links OCCT),
// loaded by step.cpp the first time a process writes STEP.

#include "occt_surface.h"
#include "semform/nurbs/atomic_write.h"
#include "semform/nurbs/error.h"
#include "step_plugin.h"

#include <BRepBuilderAPI_MakeFace.hxx>
#include <BRepBuilderAPI_MakeSolid.hxx>
#include <BRepBuilderAPI_Sewing.hxx>
#include <BRepCheck_Analyzer.hxx>
#include <BRepLib.hxx>
#include <BRep_Builder.hxx>
#include <Geom_BSplineSurface.hxx>
#include <IFSelect_ReturnStatus.hxx>
#include <Interface_Static.hxx>
#include <Message.hxx>
#include <Message_Messenger.hxx>
#include <STEPCAFControl_Writer.hxx>
#include <Standard_Failure.hxx>
#include <TColStd_Array1OfInteger.hxx>
#include <TColStd_Array1OfReal.hxx>
#include <TColStd_Array2OfReal.hxx>
#include <TColgp_Array2OfPnt.hxx>
#include <TDataStd_Name.hxx>
#include <TDocStd_Document.hxx>
#include <TopExp_Explorer.hxx>
#include <TopoDS.hxx>
#include <TopoDS_Shell.hxx>
#include <TopoDS_Solid.hxx>
#include <XCAFApp_Application.hxx>
#include <XCAFDoc_DocumentTool.hxx>
#include <XCAFDoc_ShapeTool.hxx>
#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <unistd.h>

namespace semform::io {

namespace {

using nurbs::Brep;
using nurbs::BrepFace;
using nurbs::KnotVector;
using nurbs::NurbsSurface;
using nurbs::Vec3;

using detail::toOcct;

const char* occtUnit(const std::string& units) {
  static const std::pair<const char*, const char*> kUnits[] = {{"mm", "MM"}, {"cm", "CM"},   {"m", "M"},
                                                               {"um", "UM"}, {"in", "INCH"}, {"ft", "FT"}};
  for (const auto& [ours, occt] : kUnits)
    if (units == ours)
      return occt;
  throw InputError("units", "STEP export: unknown units '" + units + "'");
}

/// One closed solid from a B-rep's faces: each an untrimmed B-spline face on
/// its natural bounds (OCCT finds the seams and the poles), sewn along the
/// shared sides, oriented outward. The faces it returns are the solid's, in
/// the B-rep's order (for naming).
TopoDS_Solid makeSolid(const StepSolid& in, std::vector<TopoDS_Face>& faces) {
  const Brep& b = *in.brep;
  const double diag = std::max(1.0, b.controlBounds().diagonal());
  // The B-rep's sides match within its tolerance; sewing at a few times that
  // joins them and nothing else.
  const double tol = std::max(4.0 * b.tolerance(), 1e-7 * diag);
  std::vector<TopoDS_Face> raw;
  for (std::size_t i = 0; i < b.faces().size(); ++i) {
    const BrepFace& f = b.faces()[i];
    if (!f.surface.knotsU().isClamped() || !f.surface.knotsV().isClamped())
      throw InputError(in.name, "STEP export: face '" + f.role + "' has an unclamped knot vector");
    BRepBuilderAPI_MakeFace mf(toOcct(f.surface), tol);
    if (!mf.IsDone())
      throw InputError(in.name, "STEP export: OCCT could not make a face of '" + f.role + "'");
    TopoDS_Face face = mf.Face();
    if (f.reversed)
      face.Reverse();
    raw.push_back(face);
  }
  BRepBuilderAPI_Sewing sew(tol);
  for (const auto& f : raw)
    sew.Add(f);
  sew.Perform();
  const TopoDS_Shape sewn = sew.SewedShape();
  TopoDS_Shell shell;
  if (sewn.ShapeType() == TopAbs_SHELL) {
    shell = TopoDS::Shell(sewn);
  } else if (sewn.ShapeType() == TopAbs_FACE) { // one face closed on itself (a ball)
    BRep_Builder builder;
    builder.MakeShell(shell);
    builder.Add(shell, sewn);
    shell.Closed(true);
  } else {
    throw InputError(in.name, "STEP export: the faces do not sew into one closed shell (" +
                                  std::to_string(sew.NbFreeEdges()) + " free edges)");
  }
  BRepBuilderAPI_MakeSolid ms(shell);
  if (!ms.IsDone())
    throw InputError(in.name, "STEP export: OCCT could not make a solid of the shell");
  TopoDS_Solid solid = ms.Solid();
  BRepLib::OrientClosedSolid(solid);
  if (!BRepCheck_Analyzer(solid).IsValid())
    throw InputError(in.name, "STEP export: the solid fails Open CASCADE's validity check");
  // The solid's faces, matched to the B-rep's by the sewing history.
  faces.clear();
  for (const auto& f : raw) {
    const TopoDS_Shape m = sew.IsModified(f) ? sew.Modified(f) : f;
    TopoDS_Face found;
    for (TopExp_Explorer e(solid, TopAbs_FACE); e.More(); e.Next())
      if (e.Current().IsSame(m))
        found = TopoDS::Face(e.Current());
    faces.push_back(found);
  }
  return solid;
}

/// OCCT's interface parameters and message printers are process-wide.
std::mutex& occtMutex() {
  static std::mutex m;
  return m;
}

StepSummary writeWithOcct(const std::string& path, const std::vector<StepSolid>& solids, const std::string& units) {
  const std::lock_guard<std::mutex> lock(occtMutex());
  StepSummary sum;
  try {
    // OCCT prints its progress to stdout by default: semform's output is its own.
    Message::DefaultMessenger()->RemovePrinters(STANDARD_TYPE(Message_Printer));
    Handle(TDocStd_Document) doc;
    const Handle(XCAFApp_Application) app = XCAFApp_Application::GetApplication();
    app->NewDocument("MDTV-XCAF", doc);
    // The application holds the document (and its labels' reference
    // cycles) until it is closed: closed on every way out.
    struct Close {
      const Handle(XCAFApp_Application) & app;
      Handle(TDocStd_Document) & doc;
      ~Close() {
        if (!doc.IsNull() && app->CanClose(doc) == CDM_CCS_OK)
          app->Close(doc);
      }
    } close{app, doc};
    const Handle(XCAFDoc_ShapeTool) shapes = XCAFDoc_DocumentTool::ShapeTool(doc->Main());
    for (const auto& s : solids) {
      if (!s.brep)
        throw InputError(s.name, "STEP export: no B-rep given");
      std::vector<TopoDS_Face> faces;
      const TopoDS_Solid solid = makeSolid(s, faces);
      const TDF_Label label = shapes->AddShape(solid, false);
      TDataStd_Name::Set(label, TCollection_ExtendedString(s.name.c_str(), true));
      for (std::size_t i = 0; i < faces.size(); ++i) {
        if (faces[i].IsNull())
          continue;
        const TDF_Label fl = shapes->AddSubShape(label, faces[i]);
        if (!fl.IsNull())
          TDataStd_Name::Set(fl, TCollection_ExtendedString(s.brep->faces()[i].role.c_str(), true));
      }
      ++sum.solids;
      sum.faces += faces.size();
    }
    // The writer's constructor registers the parameters: set them after it.
    STEPCAFControl_Writer writer;
    const auto set = [&](const char* key, const char* value) {
      if (!Interface_Static::SetCVal(key, value))
        throw InputError(path, std::string("STEP export: Open CASCADE refused its parameter ") + key);
    };
    set("xstep.cascade.unit", occtUnit(units));
    set("write.step.unit", occtUnit(units));
    set("write.step.schema", "AP214IS");
    if (!Interface_Static::SetIVal("write.stepcaf.subshapes.name", 1))
      throw InputError(path, "STEP export: Open CASCADE refused its parameter write.stepcaf.subshapes.name");
    writer.SetNameMode(true);
    if (!writer.Transfer(doc, STEPControl_AsIs))
      throw InputError(path, "STEP export: Open CASCADE could not translate the solids");
    // OCCT 7.6 writes to a file name only: a private temporary file, then
    // the one atomic writer copies it into place.
    namespace fs = std::filesystem;
    std::string tmp = (fs::temp_directory_path() / "semform_step_XXXXXX").string();
    const int fd = ::mkstemp(tmp.data());
    if (fd < 0)
      throw InputError(path, "STEP export: cannot create a temporary file");
    ::close(fd);
    struct Remove {
      std::string p;
      ~Remove() { std::remove(p.c_str()); }
    } remove{tmp};
    errno = 0;
    if (writer.Write(tmp.c_str()) != IFSelect_RetDone) {
      const int err = errno;
      throw InputError(path, std::string("STEP export: Open CASCADE could not write its temporary file ") + tmp +
                                 (err == ENOSPC ? ": the disk is full"
                                  : err         ? std::string(": ") + std::strerror(err)
                                                : std::string()));
    }
    std::ifstream in(tmp, std::ios::binary);
    writeFileAtomically(path, [&](std::ostream& o) { o << in.rdbuf(); });
  } catch (const Standard_Failure& e) {
    throw InputError(path, std::string("STEP export failed in Open CASCADE: ") + e.GetMessageString());
  }
  return sum;
}

} // namespace

} // namespace semform::io

extern "C" __attribute__((visibility("default"))) void semform_step_write(semform::io::detail::StepCall* call) {
  // Nothing may unwind into the loader across the plugin boundary: every
  // failure comes back as the call's error (item and message).
  try {
    call->summary = semform::io::writeWithOcct(*call->path, *call->solids, *call->units);
  } catch (const semform::InputError& e) {
    call->failed = true;
    call->item = e.item();
    call->message = e.message();
  } catch (const std::exception& e) {
    call->failed = true;
    call->item = *call->path;
    call->message = std::string("STEP export failed: ") + e.what();
  }
}
