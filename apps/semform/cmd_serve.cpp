// `semform serve MODEL` (SERVE.md): the Model Validity Manager in the
// browser — one session in memory, a JSON API over it and the page.
//
// HTTP is cpp-httplib (Debian libcpp-httplib-dev), kept to this file. Its
// thread pool serves requests concurrently; one mutex around the session
// applies them one at a time (a read never sees a half-applied edit), and
// every answer is computed under the lock and written after it is released,
// so a slow reader holds a worker thread, never the session. Timeouts bound
// how long a slow or silent client holds a worker.

#include "cli_common.h"
#include "semform/kernel/json_reader.h"
#include "semform/kernel/model_document.h"
#include "semform/nurbs/error.h"
#include "semform/session/scene.h"
#include "semform/validity/class_validation.h"

#include <atomic>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <httplib.h>
#include <iostream>
#include <limits>
#include <map>
#include <mutex>
#include <optional>
#include <pthread.h>
#include <set>
#include <sstream>
#include <sys/socket.h>
#include <thread>

#ifndef SEMFORM_WEB_DIR
#define SEMFORM_WEB_DIR ""
#endif

namespace semform::cli {

namespace {

using json = nlohmann::ordered_json;
namespace fs = std::filesystem;

const char* kServeUsage = "semform serve MODEL [--port N] [--host ADDR] [--save FILE] [--token T]";

constexpr std::size_t kMaxBody = 16u << 20; // SERVE.md: 413 past 16 MiB
constexpr int kMaxClassSamples = 4096;

// Debian's cpp-httplib compresses answers whose type is exactly
// "application/json", "application/javascript" or text/* with brotli at its
// highest quality whenever the client accepts it: 70 ms for a 45 kB model
// document, 2 s for three.js. On a session served to this machine or a LAN
// that costs far more than it saves, and the library has no switch for it,
// so these types carry a charset parameter, which its check does not match.
constexpr const char* kJson = "application/json; charset=utf-8";
constexpr const char* kJavaScript = "application/javascript; charset=utf-8";

/// A file of the page, read once at start: requests name assets by their
/// path in this table, never by a path on disk.
struct Asset {
  std::string content, mime;
};

std::string mimeOf(const fs::path& p) {
  const std::string e = p.extension().string();
  if (e == ".html")
    return "text/html; charset=utf-8";
  if (e == ".js" || e == ".mjs")
    return kJavaScript;
  if (e == ".css")
    return "text/css; charset=utf-8";
  if (e == ".svg")
    return "image/svg+xml";
  if (e == ".png")
    return "image/png";
  if (e == ".json")
    return kJson;
  return "application/octet-stream";
}

/// The built page: next to an installed executable (../share/semform/web),
/// else the build tree's web folder.
fs::path webDir() {
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (!ec) {
    const fs::path installed = exe.parent_path().parent_path() / "share" / "semform" / "web";
    if (fs::exists(installed / "index.html", ec))
      return installed;
  }
  return fs::path(SEMFORM_WEB_DIR);
}

std::map<std::string, Asset> loadAssets(const fs::path& dir) {
  std::map<std::string, Asset> out;
  std::error_code ec;
  if (dir.empty() || !fs::exists(dir / "index.html", ec))
    return out;
  for (auto it = fs::recursive_directory_iterator(dir, ec); !ec && it != fs::recursive_directory_iterator();
       it.increment(ec)) {
    if (!it->is_regular_file(ec))
      continue;
    std::ifstream in(it->path(), std::ios::binary);
    std::ostringstream s;
    s << in.rdbuf();
    out["/" + fs::relative(it->path(), dir, ec).generic_string()] = {s.str(), mimeOf(it->path())};
  }
  return out;
}

/// cpp-httplib 0.11 listens with a backlog of 5 (compiled into Debian's
/// library): a burst of clients past it can be refused. listen() again on
/// the bound socket raises it (Linux updates the backlog of a listening socket).
class HttpServer : public httplib::Server {
public:
  void raiseBacklog(int n) { ::listen(svr_sock_, n); }
};

bool isLoopback(const std::string& host) {
  return host == "127.0.0.1" || host == "localhost" || host == "::1" || host.rfind("127.", 0) == 0;
}

/// What the server holds: the session and what guards it.
struct Server {
  std::mutex mutex;
  session::Session session;
  session::SceneCache scene; ///< display meshes, guarded by `mutex` with the session
  std::string savePath;
  std::string token;
  std::map<std::string, Asset> assets;
  explicit Server(session::Session s) : session(std::move(s)) {}
};

void sendJson(httplib::Response& res, int status, const json& body) {
  res.status = status;
  // Replace, not throw, should a byte that is not UTF-8 reach a string (a
  // request path, a message): an answer is always sent.
  res.set_content(body.dump(-1, ' ', false, json::error_handler_t::replace), kJson);
}

void sendError(httplib::Response& res, int status, const std::string& message, int revision,
               const std::string& pointer = "") {
  json j = {{"error", validUtf8(shortenQuoted(message))}};
  if (!pointer.empty())
    j["pointer"] = validUtf8(pointer);
  j["revision"] = revision;
  sendJson(res, status, j);
}

/// Bad input as a status (400 unless told) with the message, and the JSON
/// pointer when the error names one.
void sendInputError(httplib::Response& res, const InputError& e, int status, int revision) {
  const auto* d = dynamic_cast<const DocumentError*>(&e);
  sendError(res, status, e.what(), revision, d ? d->pointer() : "");
}

/// The answer with `revision` first.
json withRevision(const json& body, int revision) {
  json j = {{"revision", revision}};
  for (auto it = body.begin(); it != body.end(); ++it)
    if (it.key() != "revision")
      j[it.key()] = it.value();
  return j;
}

/// The feature list the page edits: every parameter with its value and range.
json featureTable(const session::Session& s) {
  json out = json::array();
  const ModelDocument& doc = s.document();
  for (const FeatureInstance& f : doc.features) {
    const FeatureClass* c = doc.findClass(f.className);
    json params = json::array();
    std::string nature = "additive";
    if (c) {
      nature = c->nature == Nature::Subtractive ? "subtractive" : "additive";
      const std::vector<double> values = parameterValues(*c, f.params);
      for (std::size_t k = 0; k < c->parameters.size(); ++k) {
        json p = {{"name", c->parameters[k].name}, {"value", values[k]}};
        if (c->parameters[k].range)
          p["range"] = {c->parameters[k].range->first, c->parameters[k].range->second};
        params.push_back(p);
      }
    }
    out.push_back({{"id", f.id}, {"class", f.className}, {"nature", nature}, {"parameters", params}});
  }
  return out;
}

/// The feature ids every operation refers to exist when it runs (counting
/// the list's own adds and removes): else a 404 naming the operation.
std::optional<std::pair<std::string, std::string>> unknownFeature(const std::vector<Operation>& ops,
                                                                  std::vector<std::string> ids) {
  std::set<std::string> known(ids.begin(), ids.end());
  for (const Operation& op : ops) {
    if (op.kind == Operation::Kind::Add && op.added) {
      known.insert(op.added->id);
      continue;
    }
    if (op.kind != Operation::Kind::Modify && op.kind != Operation::Kind::Remove)
      continue;
    if (!known.count(op.feature))
      return std::make_pair(op.pointer + "/feature", "unknown feature '" + op.feature + "'");
    if (op.kind == Operation::Kind::Remove)
      known.erase(op.feature);
  }
  return std::nullopt;
}

bool truthy(const httplib::Request& req, const char* name) {
  if (!req.has_param(name))
    return false;
  const std::string v = req.get_param_value(name);
  return v.empty() || v == "1" || v == "true" || v == "yes";
}

void routes(httplib::Server& http, Server& S) {
  // Bearer token on every /api request when --token is given.
  http.set_pre_routing_handler([&S](const httplib::Request& req, httplib::Response& res) {
    if (S.token.empty() || req.path.rfind("/api/", 0) != 0)
      return httplib::Server::HandlerResponse::Unhandled;
    if (req.get_header_value("Authorization") == "Bearer " + S.token)
      return httplib::Server::HandlerResponse::Unhandled;
    res.set_header("WWW-Authenticate", "Bearer");
    sendError(res, 401, "this server needs 'Authorization: Bearer <token>' (the --token it was started with)", -1);
    return httplib::Server::HandlerResponse::Handled;
  });
  http.set_error_handler([](const httplib::Request& req, httplib::Response& res) {
    if (!res.body.empty())
      return;
    if (res.status == 413)
      sendError(res, 413, "request body over " + std::to_string(kMaxBody >> 20) + " MiB", -1);
    else if (res.status == 404)
      sendError(res, 404, "no such path: " + req.method + " " + req.path, -1);
    else
      sendError(res, res.status, "HTTP " + std::to_string(res.status), -1);
  });
  http.set_exception_handler([](const httplib::Request&, httplib::Response& res, std::exception_ptr ep) {
    std::string what = "internal error";
    try {
      std::rethrow_exception(ep);
    } catch (const std::exception& e) {
      what = std::string("internal error: ") + e.what();
    } catch (...) {
    }
    sendError(res, 500, what, -1);
  });

  // Every API handler runs under the session's lock; InputErrors are 400s.
  const auto api = [&S](auto body) {
    return [&S, body](const httplib::Request& req, httplib::Response& res) {
      std::lock_guard<std::mutex> lock(S.mutex);
      try {
        body(req, res);
      } catch (const InputError& e) {
        sendInputError(res, e, 400, S.session.revision());
      }
    };
  };

  http.Get("/api/model", api([&S](const httplib::Request&, httplib::Response& res) {
             json classes = json::object();
             for (const auto& [name, c] : S.session.document().classes)
               classes[name] = json::parse(c->source.dump());
             sendJson(res, 200,
                      {{"revision", S.session.revision()},
                       {"document", S.session.documentJson()},
                       {"features", featureTable(S.session)},
                       {"classes", classes},
                       {"solvable", S.session.solvable()},
                       {"can_undo", S.session.canUndo()},
                       {"can_redo", S.session.canRedo()}});
           }));
  http.Get("/api/check", api([&S](const httplib::Request&, httplib::Response& res) {
             sendJson(res, 200, withRevision(S.session.check(), S.session.revision()));
           }));
  http.Get("/api/cells", api([&S](const httplib::Request& req, httplib::Response& res) {
             session::CellsOptions o;
             o.voxelOnly = truthy(req, "voxel_only");
             sendJson(res, 200, withRevision(S.session.cells(o), S.session.revision()));
           }));
  http.Post("/api/ops", api([&S](const httplib::Request& req, httplib::Response& res) {
              const nlohmann::json body = parseJsonText(req.body, "request body");
              const std::vector<Operation> ops = parseOperations(body, "request body");
              if (const auto bad = unknownFeature(ops, S.session.featureIds())) {
                sendError(res, 404, "request body#" + bad->first + ": " + bad->second, S.session.revision(),
                          bad->first);
                return;
              }
              session::EditOptions eo;
              eo.accept = truthy(req, "accept");
              eo.keepGoing = truthy(req, "keep_going");
              const json out = S.session.apply(ops, eo);
              sendJson(res, 200, withRevision(out, S.session.revision()));
            }));
  const auto history = [&S, api](bool undo) {
    return api([&S, undo](const httplib::Request&, httplib::Response& res) {
      if (!(undo ? S.session.undo() : S.session.redo())) {
        sendError(res, 409, undo ? "nothing to undo" : "nothing to redo", S.session.revision());
        return;
      }
      sendJson(
          res, 200,
          {{"revision", S.session.revision()}, {"can_undo", S.session.canUndo()}, {"can_redo", S.session.canRedo()}});
    });
  };
  http.Post("/api/undo", history(true));
  http.Post("/api/redo", history(false));
  http.Get("/api/scene.glb", api([&S](const httplib::Request&, httplib::Response& res) {
             if (!S.session.solvable()) {
               sendError(res, 409, "the model does not solve, so it has no geometry to show", S.session.revision());
               return;
             }
             res.set_header("X-Semform-Revision", std::to_string(S.session.revision()));
             res.set_content(session::sceneGlb(S.session, {}, &S.scene), "model/gltf-binary");
           }));
  http.Post("/api/save", api([&S](const httplib::Request&, httplib::Response& res) {
              if (S.savePath.empty()) {
                sendError(res, 403, "saving is off: start the server with --save FILE", S.session.revision());
                return;
              }
              S.session.save(S.savePath);
              sendJson(res, 200, {{"revision", S.session.revision()}, {"saved", S.savePath}});
            }));
  // Class validation reads a copy of the class library, so it runs outside
  // the session's lock: a long validation does not hold up edits.
  http.Post("/api/validate-class", [&S](const httplib::Request& req, httplib::Response& res) {
    int revision = -1;
    ModelDocument library;
    std::string name;
    try {
      const nlohmann::json body = parseJsonText(req.body, "request body");
      JsonView v(body, "request body", "");
      v.expectObject({"class", "samples", "seed", "definition"});
      name = v["class"].string();
      const int samples = v.has("samples") ? v["samples"].integer(1, kMaxClassSamples) : 64;
      const std::uint64_t seed =
          v.has("seed") ? static_cast<std::uint64_t>(v["seed"].integer(0, std::numeric_limits<int>::max())) : 1;
      {
        std::lock_guard<std::mutex> lock(S.mutex);
        revision = S.session.revision();
        library = S.session.document();
      }
      library.features.clear();
      library.modelConstraints.clear();
      if (v.has("definition")) {
        // A draft of the class from the class editor, validated in place of
        // the library's (the session's classes are left as they are).
        nlohmann::json lib = {{"semform", 1}, {"classes", {{name, body["definition"]}}}};
        ModelDocument draft;
        try {
          draft = parseModel(lib.dump(), library.path);
        } catch (const DocumentError& e) {
          std::string p = e.pointer();
          const std::string prefix = "/classes/" + name;
          if (p.rfind(prefix, 0) == 0)
            p = "/definition" + p.substr(prefix.size());
          sendError(res, 400, "request body#" + p + ": " + e.message(), revision, p);
          return;
        }
        library.classes[name] = draft.classes.at(name);
      }
      const validity::ClassValidation cv = validity::validateClass(library, name, samples, seed);
      sendJson(res, 200, withRevision(validity::toJson(cv), revision));
    } catch (const InputError& e) {
      // An unknown class is a missing resource (the message says "did you mean").
      const bool unknown = !library.classes.empty() && !library.findClass(name);
      sendInputError(res, e, unknown ? 404 : 400, revision);
    }
  });

  // The page: only the assets read at start.
  http.Get(R"(/(.*))", [&S](const httplib::Request& req, httplib::Response& res) {
    const std::string path = req.path == "/" ? "/index.html" : req.path;
    if (path.rfind("/api/", 0) == 0) {
      res.status = 404;
      return;
    }
    const auto it = S.assets.find(path);
    if (it == S.assets.end()) {
      if (S.assets.empty() && path == "/index.html") {
        res.status = 503;
        res.set_content("semform serve: the page was not built (npm was missing when semform was built); the JSON "
                        "API under /api/ works.\n",
                        "text/plain; charset=utf-8");
        return;
      }
      res.status = 404;
      return;
    }
    res.set_header("Cache-Control", "no-cache");
    res.set_content(it->second.content, it->second.mime);
  });
}

} // namespace

int runServe(std::vector<std::string> args) {
  CommandLine cl(kServeUsage,
                 "\n\nThe Model Validity Manager in the browser: keeps one modelling session in memory and serves\n"
                 "the page and its JSON API (SERVE.md). Prints 'serving http://HOST:PORT/' when ready; Ctrl-C\n"
                 "finishes the request in progress and exits.\n"
                 "  --port N      default 8737; 0 picks a free port\n"
                 "  --host ADDR   default 127.0.0.1; another address needs --token\n"
                 "  --save FILE   where POST /api/save writes the model (else saving is refused)\n"
                 "  --token T     every /api request must carry 'Authorization: Bearer T'\n");
  const std::string& portText = cl.option("--port");
  const std::string& hostText = cl.option("--host");
  const std::string& save = cl.option("--save");
  const std::string& token = cl.option("--token");
  const std::string& modelPath = cl.positional("MODEL");
  if (!cl.parse(args))
    return kExitOk;
  const CommonOptions& common = cl.common();
  const int port = portText.empty() ? 8737 : static_cast<int>(wholeNumberOption(portText, "--port", 0, 65535));
  const std::string host = hostText.empty() ? "127.0.0.1" : hostText;
  if (!isLoopback(host) && token.empty())
    throw UsageError{"--host " + host + " is reachable from other machines: give --token T as well"};
  if (!save.empty() && fs::is_directory(save))
    throw UsageError{"--save " + save + " is a directory; name the file to write"};

  session::SessionOptions so = sessionOptions(common);
  Server S(session::Session::load(modelPath, so));
  S.savePath = save;
  S.token = token;
  const fs::path page = webDir();
  S.assets = loadAssets(page);
  if (S.assets.empty())
    std::cerr << "semform serve: the page's assets were not found (" << page.string() << "); serving the API only\n";

  // SIGINT / SIGTERM go to one thread that stops the server; blocked
  // everywhere else (the worker threads inherit this mask).
  sigset_t stopSignals;
  sigemptyset(&stopSignals);
  sigaddset(&stopSignals, SIGINT);
  sigaddset(&stopSignals, SIGTERM);
  pthread_sigmask(SIG_BLOCK, &stopSignals, nullptr);

  HttpServer http;
  http.new_task_queue = [] { return new httplib::ThreadPool(32); };
  http.set_payload_max_length(kMaxBody);
  http.set_read_timeout(10, 0);
  http.set_write_timeout(10, 0);
  http.set_keep_alive_timeout(2);
  http.set_tcp_nodelay(true); // headers and body go out as written (no Nagle delay on small answers)
  routes(http, S);
  const int bound = port == 0 ? http.bind_to_any_port(host) : (http.bind_to_port(host, port) ? port : -1);
  if (bound < 0)
    throw InputError("--port", "cannot listen on " + host + ":" + std::to_string(port) +
                                   " (in use, or not an address of this machine)");
  http.raiseBacklog(256);
  const bool v6 = host.find(':') != std::string::npos;
  std::cout << "serving http://" << (v6 ? "[" + host + "]" : host) << ":" << bound << "/" << std::endl;

  std::atomic<bool> stopping{false};
  std::thread signalWaiter([&] {
    int sig = 0;
    sigwait(&stopSignals, &sig);
    if (!stopping.exchange(true))
      http.stop();
  });
  http.listen_after_bind();
  if (!stopping.exchange(true)) {
    // listen ended on its own (an error): wake the signal thread.
    pthread_kill(signalWaiter.native_handle(), SIGTERM);
  }
  signalWaiter.join();
  return kExitOk;
}

} // namespace semform::cli
