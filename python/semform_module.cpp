// The extension behind the `semform` Python package (PYTHON.md): a thin
// binding of session::Session. Documents cross as JSON text made by the
// session (the CLI's own serialiser), turned into dicts by the package —
// except `cells`, which the session's one document writer writes straight
// into dicts and lists (PyDocument: the same values, without the text);
// voxel arrays cross as numpy arrays that own their buffers. The GIL is
// released while the session works; a mutex per session keeps a Model
// shared between threads by mistake from corrupting it.

#include "semform/cells/clearance.h"
#include "semform/kernel/feature_model.h"
#include "semform/kernel/json_reader.h"
#include "semform/kernel/json_writer.h"
#include "semform/nurbs/error.h"
#include "semform/session/session.h"
#include "semform/session/sweep.h"

#include <cmath>
#include <cstdint>
#include <filesystem>
#include <mutex>
#include <optional>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

namespace py = pybind11;
using semform::session::Session;

namespace {

PyObject* inputErrorType = nullptr;
PyObject* fileNotFoundType = nullptr;
PyObject* internalErrorType = nullptr;

/// A session and the lock that serialises calls into it.
struct PySession {
  explicit PySession(Session s) : session(std::move(s)) {}
  Session session;
  std::mutex lock;

  /// Runs f on the session without the GIL.
  template <class F> auto run(F&& f) -> decltype(f(session)) {
    py::gil_scoped_release release;
    std::lock_guard<std::mutex> guard(lock);
    return f(session);
  }
};

semform::session::SessionOptions options(std::optional<double> voxelSize, bool hints, bool exactTier) {
  semform::session::SessionOptions o;
  if (voxelSize) {
    if (!(*voxelSize > 0) || !std::isfinite(*voxelSize))
      throw semform::InputError("voxel_size", "must be a positive number");
    o.voxelSize = *voxelSize;
  }
  o.hints = hints;
  o.exactTier = exactTier;
  return o;
}

/// A dense voxel box as a numpy array that owns the buffer.
template <class T> py::array toNumpy(semform::implicit::DenseVoxels<T>&& d) {
  auto* values = new std::vector<T>(std::move(d.values));
  py::capsule owner(values, [](void* p) { delete static_cast<std::vector<T>*>(p); });
  const std::vector<py::ssize_t> shape{d.shape[0], d.shape[1], d.shape[2]};
  return py::array_t<T>(shape, values->data(), owner);
}

/// Session::writeCells' document built as Python dicts and lists directly
/// (the GIL held): the same values json.loads would make of the CLI's text,
/// without writing and scanning 200 kB of it per edit on a 100-rod model
/// (a quarter of an edit's apply + cells() there). Keys repeat by the
/// thousand and are few: each is made once per document.
class PyDocument final : public semform::DocumentSink {
public:
  using DocumentSink::value;
  ~PyDocument() override {
    Py_XDECREF(root_);
    for (auto& k : keys_)
      Py_DECREF(k.second);
  }
  PyDocument& beginObject() override { return open(PyDict_New()); }
  PyDocument& beginArray() override { return open(PyList_New(0)); }
  PyDocument& endObject() override {
    stack_.pop_back();
    return *this;
  }
  PyDocument& endArray() override {
    stack_.pop_back();
    return *this;
  }
  PyDocument& key(std::string_view k) override {
    for (auto& [text, obj] : keys_)
      if (text == k) {
        key_ = obj;
        return *this;
      }
    PyObject* obj = check(PyUnicode_FromStringAndSize(k.data(), static_cast<Py_ssize_t>(k.size())));
    keys_.emplace_back(std::string(k), obj);
    key_ = obj;
    return *this;
  }
  PyDocument& value(double v) override {
    nonFinite_ = nonFinite_ || !std::isfinite(v);
    return put(PyFloat_FromDouble(v));
  }
  PyDocument& value(std::int64_t v) override { return put(PyLong_FromLongLong(v)); }
  PyDocument& value(std::size_t v) override { return put(PyLong_FromSize_t(v)); }
  PyDocument& value(bool v) override { return put(PyBool_FromLong(v)); }
  PyDocument& value(std::string_view v) override {
    return put(PyUnicode_FromStringAndSize(v.data(), static_cast<Py_ssize_t>(v.size())));
  }
  PyDocument& null() override {
    Py_INCREF(Py_None);
    return put(Py_None);
  }
  /// The document (a new reference); whether a number was not finite.
  py::object take() {
    PyObject* r = root_;
    root_ = nullptr;
    return py::reinterpret_steal<py::object>(r);
  }
  bool nonFinite() const { return nonFinite_; }

private:
  static PyObject* check(PyObject* o) {
    if (!o)
      throw py::error_already_set();
    return o;
  }
  /// Adds a new reference to the open container (or makes it the root).
  PyDocument& put(PyObject* o) {
    check(o);
    if (stack_.empty()) {
      root_ = o;
      return *this;
    }
    PyObject* into = stack_.back();
    const int failed = PyDict_Check(into) ? PyDict_SetItem(into, key_, o) : PyList_Append(into, o);
    Py_DECREF(o);
    if (failed)
      throw py::error_already_set();
    return *this;
  }
  PyDocument& open(PyObject* c) {
    put(c); // its parent (or root_) holds it now
    stack_.push_back(c);
    return *this;
  }

  PyObject* root_ = nullptr;
  std::vector<PyObject*> stack_; ///< open containers (borrowed: their parents or root_ hold them)
  PyObject* key_ = nullptr;      ///< the pending member's key (borrowed from keys_)
  std::vector<std::pair<std::string, PyObject*>> keys_;
  bool nonFinite_ = false;
};

std::size_t voxelCount(const std::array<int, 3>& shape) {
  return static_cast<std::size_t>(shape[0]) * static_cast<std::size_t>(shape[1]) * static_cast<std::size_t>(shape[2]);
}

py::tuple originOf(const std::array<int, 3>& o) {
  return py::make_tuple(o[0], o[1], o[2]);
}

} // namespace

PYBIND11_MODULE(_semform, m) {
  m.doc() = "semform's C++ session (use the `semform` package, not this module)";

  inputErrorType = PyErr_NewExceptionWithDoc(
      "semform.InputError", "A bad document, operation or argument: the message names the file and JSON pointer.",
      PyExc_ValueError, nullptr);
  const py::tuple notFoundBases = py::make_tuple(py::handle(inputErrorType), py::handle(PyExc_FileNotFoundError));
  fileNotFoundType =
      PyErr_NewExceptionWithDoc("semform.FileNotFoundInputError", "An InputError for a model file that does not exist.",
                                notFoundBases.ptr(), nullptr);
  internalErrorType = PyErr_NewExceptionWithDoc("semform.InternalError", "A defect in semform (please report it).",
                                                PyExc_RuntimeError, nullptr);
  // pybind11 (2.10) finds numpy's C API on first use through C++ function
  // statics whose initialiser imports numpy: two threads making their first
  // array at once (labels() on two models) deadlock there, one holding the
  // static's guard and waiting for the GIL, the other holding the GIL and
  // waiting on the guard. Made here, while the import lock serialises us,
  // the statics are ready before any thread can race on them. Without numpy
  // the module still loads; the array calls then raise ImportError.
  try {
    py::array_t<float>(std::vector<py::ssize_t>{0, 0, 0});
    py::array_t<std::int32_t>(std::vector<py::ssize_t>{0, 0, 0});
  } catch (const py::error_already_set&) {
    PyErr_Clear();
  }
  m.attr("InputError") = py::handle(inputErrorType);
  m.attr("FileNotFoundInputError") = py::handle(fileNotFoundType);
  m.attr("InternalError") = py::handle(internalErrorType);

  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p)
        std::rethrow_exception(p);
    } catch (const semform::FeatureError& e) {
      // As the CLI says it (apps/semform/cli.cpp).
      PyErr_SetString(inputErrorType, (semform::shortenQuoted(e.what()) + " [stage: " + e.stage() + "]").c_str());
    } catch (const semform::InputError& e) {
      PyErr_SetString(inputErrorType, semform::shortenQuoted(e.what()).c_str());
    } catch (const std::bad_alloc&) {
      PyErr_SetString(PyExc_MemoryError, "out of memory");
    } catch (const py::error_already_set&) {
      throw;
    } catch (const py::builtin_exception&) {
      throw;
    } catch (const std::exception& e) {
      PyErr_SetString(internalErrorType, (std::string("internal error: ") + e.what()).c_str());
    }
  });

  py::class_<PySession>(m, "Session")
      .def_static(
          "load",
          [](const std::string& path, std::optional<double> voxelSize, bool hints, bool exactTier) {
            const auto o = options(voxelSize, hints, exactTier);
            std::error_code ec;
            const bool exists = std::filesystem::exists(path, ec);
            try {
              py::gil_scoped_release release;
              return std::make_unique<PySession>(Session::load(path, o));
            } catch (const semform::InputError& e) {
              if (exists)
                throw;
              PyErr_SetString(fileNotFoundType, semform::shortenQuoted(e.what()).c_str());
              throw py::error_already_set();
            }
          },
          py::arg("path"), py::arg("voxel_size") = py::none(), py::arg("hints") = true, py::arg("exact_tier") = true)
      .def_static(
          "from_json",
          [](const std::string& text, const std::string& name, std::optional<double> voxelSize, bool hints,
             bool exactTier) {
            const auto o = options(voxelSize, hints, exactTier);
            py::gil_scoped_release release;
            return std::make_unique<PySession>(
                Session(semform::parseModel(text, name, semform::session::documentLimits(o)), o));
          },
          py::arg("text"), py::arg("name"), py::arg("voxel_size") = py::none(), py::arg("hints") = true,
          py::arg("exact_tier") = true)
      .def("features", [](PySession& s) { return s.run([](Session& x) { return x.featureIds(); }); })
      .def("revision", [](PySession& s) { return s.run([](Session& x) { return x.revision(); }); })
      .def("can_undo", [](PySession& s) { return s.run([](Session& x) { return x.canUndo(); }); })
      .def("can_redo", [](PySession& s) { return s.run([](Session& x) { return x.canRedo(); }); })
      .def("solvable", [](PySession& s) { return s.run([](Session& x) { return x.solvable(); }); })
      .def("voxel_size",
           [](PySession& s) {
             return s.run([](Session& x) { return x.document().sampling.effectiveVoxelSize(x.options().voxelSize); });
           })
      .def("document",
           [](PySession& s) { return s.run([](Session& x) { return semform::dumpFinite(x.documentJson()); }); })
      .def("solve", [](PySession& s) { return s.run([](Session& x) { return semform::dumpFinite(x.solve()); }); })
      .def("check", [](PySession& s) { return s.run([](Session& x) { return semform::dumpFinite(x.check()); }); })
      .def(
          "cells",
          [](PySession& s, bool voxelOnly, bool measures, std::optional<double> gap) -> py::object {
            if (gap)
              semform::cells::validateGap(*gap); // the CLI's and the server's rule (0 is no gap there, refused here)
            const semform::session::CellsOptions o{voxelOnly, measures, gap.value_or(0.0)};
            if (measures ||
                o.gap != 0) // the level-set measures and the gaps are computed while writing: not under the GIL
              return py::module_::import("json").attr("loads")(s.run([&](Session& x) { return x.cellsText(o); }));
            s.run([&](Session& x) { x.prepareCells(o); }); // the heavy part, without the GIL
            PyDocument doc;
            {
              std::lock_guard<std::mutex> guard(s.lock);
              s.session.writeCells(doc, o);
            }
            if (doc.nonFinite()) // refused as the CLI refuses it, naming the pointer
              s.run([&](Session& x) { return x.cellsText(o); });
            return doc.take();
          },
          py::arg("voxel_only") = false, py::arg("measures") = false, py::arg("gap") = py::none())
      .def(
          "apply",
          [](PySession& s, const std::string& opsText, bool accept, bool keepGoing) {
            return s.run([&](Session& x) {
              const auto ops = semform::parseOperations(
                  semform::parseJsonText(opsText, "<operations>", semform::session::documentLimits(x.options())),
                  "<operations>");
              return semform::dumpFinite(x.apply(ops, {accept, keepGoing}));
            });
          },
          py::arg("ops"), py::arg("accept") = false, py::arg("keep_going") = false)
      .def("sweep_size",
           [](PySession& s, const std::string& specText) {
             return s.run([&](Session& x) {
               return semform::session::readSweep(
                          semform::parseJsonText(specText, "<sweep>", semform::session::documentLimits(x.options())),
                          "<sweep>", x.document())
                   .samples;
             });
           })
      .def(
          "sweep",
          [](PySession& s, const std::string& specText, const std::vector<std::size_t>& indices) {
            return s.run([&](Session& x) {
              // The current document in sessions of the sweep's own: the model is not moved.
              const auto spec = semform::session::readSweep(
                  semform::parseJsonText(specText, "<sweep>", semform::session::documentLimits(x.options())), "<sweep>",
                  x.document());
              return semform::dumpFinite(
                  *semform::session::runSweep(x.document(), spec, x.options(), semform::validity::spreadHere, indices));
            });
          },
          py::arg("spec"), py::arg("indices"))
      .def("undo", [](PySession& s) { return s.run([](Session& x) { return x.undo(); }); })
      .def("redo", [](PySession& s) { return s.run([](Session& x) { return x.redo(); }); })
      .def("save", [](PySession& s, const std::string& path) { s.run([&](Session& x) { x.save(path); }); })
      .def(
          "export",
          [](PySession& s, const std::string& dir, const std::string& slices) {
            if (!slices.empty() && (slices.size() != 1 || std::string("xyz").find(slices) == std::string::npos))
              throw semform::InputError("slices", "expects an axis: 'x', 'y' or 'z', got '" + slices + "'");
            return s.run([&](Session& x) {
              return semform::dumpFinite(x.exportTo({dir, slices.empty() ? '\0' : slices[0]}));
            });
          },
          py::arg("dir"), py::arg("slices") = "")
      .def(
          "mesh",
          [](PySession& s, const std::string& path, std::optional<double> size, double minAngle) {
            semform::session::MeshRequest request;
            request.path = path;
            request.size = size;
            request.minAngle = minAngle;
            return s.run([&](Session& x) { return semform::dumpFinite(x.mesh(request)); });
          },
          py::arg("path"), py::arg("size"), py::arg("min_angle"))
      .def("level_set",
           [](PySession& s, const std::string& id) {
             struct Out {
               semform::implicit::DenseVoxels<float> distance;
               semform::implicit::DenseVoxels<std::int32_t> face;
               std::vector<std::string> faces;
               double h = 0, background = 0;
             };
             Out o = s.run([&](Session& x) {
               const auto& ls = x.levelSet(id);
               x.checkDenseMemory(voxelCount(ls.denseShape()), sizeof(float) + sizeof(std::int32_t),
                                  "level_set('" + id + "')");
               Out r;
               r.distance = ls.denseDistance();
               r.face = ls.denseFaceIds();
               r.h = ls.voxelSize();
               r.background = ls.narrowBand() * ls.voxelSize();
               const auto& f = *x.model().find(id);
               for (const auto& face : f.brep.faces())
                 r.faces.push_back(face.role);
               return r;
             });
             py::dict d;
             d["voxel_size"] = o.h;
             d["origin_index"] = originOf(o.distance.origin);
             d["background"] = o.background;
             d["distance"] = toNumpy(std::move(o.distance));
             d["face"] = toNumpy(std::move(o.face));
             d["faces"] = o.faces;
             return d;
           })
      .def("labels", [](PySession& s) {
        struct Out {
          semform::implicit::DenseVoxels<std::int32_t> grid;
          std::vector<std::vector<std::string>> lists;
          double h = 0;
        };
        Out o = s.run([](Session& x) {
          const auto& cm = x.cellularModel();
          x.checkDenseMemory(voxelCount(cm.denseShape()), sizeof(std::int32_t), "labels()");
          Out r;
          r.grid = cm.denseLabels();
          r.h = cm.voxelSize();
          const auto& in = x.sampled();
          for (const auto& l : cm.ownerLists()) {
            r.lists.emplace_back();
            for (int i : l)
              r.lists.back().push_back(in[static_cast<std::size_t>(i)].id);
          }
          return r;
        });
        py::dict d;
        d["voxel_size"] = o.h;
        d["origin_index"] = originOf(o.grid.origin);
        d["grid"] = toNumpy(std::move(o.grid));
        d["owner_lists"] = o.lists;
        return d;
      });
}
