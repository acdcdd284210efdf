// The STEP export read back by a real client: Open CASCADE's
// STEPCAFControl_Reader, as FreeCAD reads it. One valid closed solid per
// feature, the feature's id and its class's face names kept, volumes equal
// to semform's exact ones.

#include "semform/io/step.h"
#include "semform/kernel/feature_model.h"
#include "semform/nurbs/error.h"

#include <BRepCheck_Analyzer.hxx>
#include <BRepGProp.hxx>
#include <GProp_GProps.hxx>
#include <IFSelect_ReturnStatus.hxx>
#include <Interface_Static.hxx>
#include <STEPCAFControl_Reader.hxx>
#include <TDataStd_Name.hxx>
#include <TDocStd_Document.hxx>
#include <TopExp_Explorer.hxx>
#include <TopoDS.hxx>
#include <XCAFApp_Application.hxx>
#include <XCAFDoc_DocumentTool.hxx>
#include <XCAFDoc_ShapeTool.hxx>
#include <filesystem>
#include <gtest/gtest.h>
#include <map>
#include <unistd.h>

using namespace semform;

namespace {

const std::string kExamples = std::string(SEMFORM_SOURCE_DIR) + "/examples";

std::string nameOf(const TDF_Label& l) {
  Handle(TDataStd_Name) n;
  if (!l.FindAttribute(TDataStd_Name::GetID(), n))
    return "";
  TCollection_AsciiString s(n->Get());
  return s.ToCString();
}

struct ReadSolid {
  TopoDS_Shape shape;
  std::multiset<std::string> faceNames;
};

/// Every free shape of the file by its name, with its sub-shape (face) names.
std::map<std::string, ReadSolid> readBack(const std::string& path) {
  STEPCAFControl_Reader reader;
  Interface_Static::SetIVal("read.stepcaf.subshapes.name", 1);
  reader.SetNameMode(true);
  EXPECT_EQ(reader.ReadFile(path.c_str()), IFSelect_RetDone);
  Handle(TDocStd_Document) doc;
  const Handle(XCAFApp_Application) app = XCAFApp_Application::GetApplication();
  app->NewDocument("MDTV-XCAF", doc);
  EXPECT_TRUE(reader.Transfer(doc));
  const Handle(XCAFDoc_ShapeTool) tool = XCAFDoc_DocumentTool::ShapeTool(doc->Main());
  TDF_LabelSequence free;
  tool->GetFreeShapes(free);
  std::map<std::string, ReadSolid> out;
  for (int i = 1; i <= free.Length(); ++i) {
    ReadSolid r;
    r.shape = tool->GetShape(free.Value(i));
    TDF_LabelSequence subs;
    XCAFDoc_ShapeTool::GetSubShapes(free.Value(i), subs);
    for (int k = 1; k <= subs.Length(); ++k)
      r.faceNames.insert(nameOf(subs.Value(k)));
    out[nameOf(free.Value(i))] = r;
  }
  app->Close(doc); // the application holds it (and its reference cycles) until closed
  return out;
}

std::string tempPath(const std::string& name) {
  return (std::filesystem::temp_directory_path() / ("semform_step_test_" + std::to_string(::getpid()) + "_" + name))
      .string();
}

void expectRoundTrip(const FeatureModel& model, const std::string& label) {
  std::vector<io::StepSolid> solids;
  for (const auto& f : model.features())
    solids.push_back({f.id, &f.brep});
  const std::string path = tempPath(label + ".step");
  const io::StepSummary sum = io::writeStep(path, solids, "mm");
  EXPECT_EQ(sum.solids, solids.size());
  const auto back = readBack(path);
  std::filesystem::remove(path);
  ASSERT_EQ(back.size(), solids.size()) << label;
  for (const auto& f : model.features()) {
    SCOPED_TRACE(label + " " + f.id);
    const auto it = back.find(f.id);
    ASSERT_NE(it, back.end()) << "no solid named " << f.id;
    const TopoDS_Shape& shape = it->second.shape;
    int solidsIn = 0;
    for (TopExp_Explorer e(shape, TopAbs_SOLID); e.More(); e.Next())
      ++solidsIn;
    EXPECT_EQ(solidsIn, 1);
    EXPECT_TRUE(BRepCheck_Analyzer(shape).IsValid());
    std::multiset<std::string> want;
    for (const auto& face : f.brep.faces())
      want.insert(face.role);
    EXPECT_EQ(it->second.faceNames, want);
    GProp_GProps props;
    BRepGProp::VolumeProperties(shape, props, 1e-10);
    const double exact = f.brep.volume();
    EXPECT_NEAR(props.Mass(), exact, 1e-6 * std::abs(exact));
  }
}

} // namespace

TEST(StepExport, EveryExampleReadsBackAsNamedSolidsOfTheExactVolume) {
  for (const char* name :
       {"freeform_boss.json", "bracket.json", "perforated_plate.json", "revolved_knob.json", "lofted_and_swept.json"}) {
    const FeatureModel model(readModel(kExamples + "/" + name));
    expectRoundTrip(model, name);
  }
}

TEST(StepExport, AMeridianBallHasOneFaceWithPoles) {
  // A full revolution of a meridian: one face closed on itself with a seam
  // and two poles (no start or end faces).
  const std::string text = R"({"semform": 1, "include": ["classes/standard.json"],
    "classes": {"Ball": {"nature": "additive", "parameters": {"r": {"default": 10}},
      "points": {"s": [0, 0, -10], "a": [7.07, 0, -7.07], "e": [10, 0, 0], "b": [7.07, 0, 7.07], "n": [0, 0, 10]},
      "point_constraints": [{"id": "fs", "fix": "s"}, {"id": "fa", "fix": "a"}, {"id": "fe", "fix": "e"},
                            {"id": "fb", "fix": "b"}, {"id": "fn", "fix": "n"}],
      "curves": {"m": {"through": ["s", "a", "e", "b", "n"], "degree": 3}},
      "shape": {"revolve": {"profile": "m", "axis": {"point": [0, 0, 0], "direction": [0, 0, 1]}}},
      "faces": {"surface": "lateral"}, "attach_face": "surface"}},
    "features": [{"id": "ball", "class": "Ball", "placement": {"origin": [0, 0, 0], "rotation": [0, 0, 0]}}]})";
  const FeatureModel model(parseModel(text, kExamples + "/step_ball.json"));
  ASSERT_EQ(model.features()[0].brep.faces().size(), 1u);
  expectRoundTrip(model, "ball");
}

TEST(StepExport, FailuresNameTheFileAndLeaveNothing) {
  const FeatureModel model(readModel(kExamples + "/bracket.json"));
  std::vector<io::StepSolid> solids{{model.features()[0].id, &model.features()[0].brep}, {"no_brep", nullptr}};
  EXPECT_THROW(io::writeStep(tempPath("bad.step"), solids, "mm"), InputError);
  EXPECT_FALSE(std::filesystem::exists(tempPath("bad.step")));
  solids.pop_back();
  try {
    io::writeStep("/nonexistent-folder/x.step", solids, "mm");
    FAIL() << "wrote into a missing folder";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent-folder/x.step"), std::string::npos) << e.what();
  }
}
