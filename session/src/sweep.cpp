// `semform sweep` (CLI.md §sweep): a model evaluated at many parameter
// values. Each worker keeps one incremental session and sets every swept
// parameter of each of its samples in one group (so a sample does not
// depend on the one before it: only what it changes is re-solved and
// re-checked).

#include "semform/session/sweep.h"

#include "semform/kernel/json_reader.h"
#include "semform/nurbs/suggest.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <random>
#include <set>
#include <sstream>

namespace semform::session {

using json = nlohmann::ordered_json;

namespace {

/// A count within [1, kMaxSweepSamples] (samples, a grid's per-axis count).
std::size_t count(const JsonView& v) {
  const double x = v.number();
  if (!(x >= 1 && x <= static_cast<double>(kMaxSweepSamples)) || std::floor(x) != x)
    v.fail("must be a whole number from 1 to " + std::to_string(kMaxSweepSamples));
  return static_cast<std::size_t>(x);
}

SweepAxis readAxis(const std::string& key, const JsonView& v, const ModelDocument& model) {
  SweepAxis a;
  a.pointer = v.pointer();
  const auto dot = key.rfind('.');
  if (dot == std::string::npos || dot == 0 || dot + 1 == key.size())
    v.fail("a swept parameter is named <feature>.<parameter>, e.g. \"hole.depth\"");
  a.feature = key.substr(0, dot);
  a.parameter = key.substr(dot + 1);
  const int fi = model.featureIndex(a.feature);
  if (fi < 0)
    v.fail("no feature '" + a.feature + "' in " + model.path + didYouMean(a.feature, model.featureIds()));
  const FeatureInstance& f = model.features[static_cast<std::size_t>(fi)];
  const FeatureClass* c = model.findClass(f.className);
  std::vector<std::string> names;
  if (c)
    for (const auto& p : c->parameters)
      names.push_back(p.name);
  if (std::find(names.begin(), names.end(), a.parameter) == names.end())
    v.fail("feature '" + a.feature + "' (class " + f.className + ") has no parameter '" + a.parameter + "'" +
           didYouMean(a.parameter, names));
  v.expectObject({"range", "samples", "values"});
  if (v.has("range") == v.has("values"))
    v.fail("give either \"range\": [a, b] or \"values\": [...]");
  if (const auto values = v.optional("values")) {
    if (v.has("samples"))
      v["samples"].fail("\"samples\" goes with a range; \"values\" are sampled as they are");
    for (const auto& e : values->elements(1))
      a.values.push_back(e.number());
  } else {
    const JsonView r = v["range"];
    const auto ends = r.elements(2);
    if (ends.size() != 2)
      r.fail("a range is [a, b]");
    const double lo = ends[0].number(), hi = ends[1].number();
    if (!(lo <= hi))
      r.fail("a range [a, b] needs a <= b");
    a.range = std::make_pair(lo, hi);
  }
  return a;
}

} // namespace

SweepSpec readSweep(const nlohmann::json& document, const std::string& file, const ModelDocument& model) {
  const JsonView root(document, file);
  root.expectObject({"parameters", "method", "samples", "seed"});
  SweepSpec s;
  s.file = file;
  if (const auto m = root.optional("method")) {
    const std::string name = m->string();
    if (name == "random")
      s.method = SweepSpec::Method::Random;
    else if (name != "grid")
      m->fail("the method is \"grid\" or \"random\"" + didYouMean(name, {"grid", "random"}));
  }
  const auto total = root.optional("samples");
  if (const auto seed = root.optional("seed")) {
    const double x = seed->number();
    if (!(x >= 0 && x <= 9007199254740992.0) || std::floor(x) != x)
      seed->fail("the seed is a whole number from 0 to 2^53");
    s.seed = static_cast<std::uint64_t>(x);
  }
  const JsonView params = root["parameters"];
  const auto members = params.members();
  if (members.empty())
    params.fail("name at least one parameter to sweep: {\"<feature>.<parameter>\": {\"range\": [a, b]}}");
  for (const auto& [key, v] : members)
    s.axes.push_back(readAxis(key, v, model));
  if (s.method == SweepSpec::Method::Random) {
    if (!total)
      root.fail("a random sweep needs \"samples\": how many samples to draw");
    s.samples = count(*total);
    for (std::size_t i = 0; i < s.axes.size(); ++i)
      if (const auto n = members[i].second.optional("samples"))
        n->fail("a random sweep draws the top-level \"samples\"; a count per parameter is for a grid");
    return s;
  }
  // A grid: each range's own count, else the top-level one; the product.
  std::size_t product = 1;
  for (std::size_t i = 0; i < s.axes.size(); ++i) {
    SweepAxis& a = s.axes[i];
    const JsonView& v = members[i].second;
    if (a.range) {
      const auto own = v.optional("samples");
      if (!own && !total)
        v.fail("a grid needs the number of samples of this range: \"samples\": n (here or at the top level)");
      const std::size_t n = own ? count(*own) : count(*total);
      const auto [lo, hi] = *a.range;
      if (n == 1 && lo != hi)
        (own ? *own : *total).fail("a range of more than one value needs at least 2 samples (both ends are taken)");
      for (std::size_t k = 0; k < n; ++k)
        a.values.push_back(k + 1 == n ? hi : lo + (hi - lo) * static_cast<double>(k) / static_cast<double>(n - 1));
    }
    if (product > kMaxSweepSamples / a.values.size())
      params.fail("the grid has more than " + std::to_string(kMaxSweepSamples) +
                  " samples; sample fewer values or use \"method\": \"random\"");
    product *= a.values.size();
  }
  s.samples = product;
  return s;
}

SweepSpec loadSweep(const std::string& path, const ModelDocument& model) {
  return readSweep(readJsonFile(path), path, model);
}

std::vector<double> sampleValues(const SweepSpec& spec, std::size_t k) {
  std::vector<double> out(spec.axes.size());
  if (spec.method == SweepSpec::Method::Grid) {
    std::size_t rest = k; // the last axis fastest
    for (std::size_t i = spec.axes.size(); i-- > 0;) {
      const auto& v = spec.axes[i].values;
      out[i] = v[rest % v.size()];
      rest /= v.size();
    }
    return out;
  }
  std::seed_seq seq{static_cast<std::uint32_t>(spec.seed), static_cast<std::uint32_t>(spec.seed >> 32),
                    static_cast<std::uint32_t>(k), static_cast<std::uint32_t>(static_cast<std::uint64_t>(k) >> 32)};
  std::mt19937_64 rng(seq);
  for (std::size_t i = 0; i < spec.axes.size(); ++i) {
    const SweepAxis& a = spec.axes[i];
    if (a.range)
      out[i] = a.range->first == a.range->second
                   ? a.range->first
                   : std::uniform_real_distribution<double>(a.range->first, a.range->second)(rng);
    else
      out[i] = a.values[std::uniform_int_distribution<std::size_t>(0, a.values.size() - 1)(rng)];
  }
  return out;
}

namespace {

/// Sample k as one operation: a modify per feature (a group when several
/// features are swept), every swept parameter set.
Operation sampleOperation(const SweepSpec& spec, std::size_t k, const std::vector<double>& values) {
  std::vector<Operation> ops;
  for (std::size_t i = 0; i < spec.axes.size(); ++i) {
    const SweepAxis& a = spec.axes[i];
    auto it = std::find_if(ops.begin(), ops.end(), [&](const Operation& o) { return o.feature == a.feature; });
    if (it == ops.end()) {
      Operation o;
      o.kind = Operation::Kind::Modify;
      o.feature = a.feature;
      o.file = spec.file;
      o.pointer = "/samples/" + std::to_string(k);
      ops.push_back(std::move(o));
      it = ops.end() - 1;
    }
    it->params.emplace_back(a.parameter, values[i]);
  }
  return ops.size() == 1 ? ops.front() : groupOf(ops);
}

/// One worker's samples: its session, made at its first sample and kept.
class Worker {
public:
  Worker(const ModelDocument& model, const SweepSpec& spec, SessionOptions options)
      : model_(model), spec_(spec), options_(options) {}

  std::string sample(std::size_t k) {
    std::string error = start();
    const auto t0 = std::chrono::steady_clock::now();
    const std::vector<double> values = sampleValues(spec_, k);
    json out;
    out["index"] = k;
    json params = json::object();
    for (std::size_t i = 0; i < spec_.axes.size(); ++i)
      params[spec_.axes[i].key()] = values[i];
    out["params"] = std::move(params);
    json violations = json::array();
    bool valid = false;
    if (error.empty())
      try {
        const validity::Report r = report(k, values);
        valid = r.valid();
        std::set<std::pair<std::string, std::string>> seen; // (kind, feature), sorted: the same whichever path
        for (const auto& v : r.violations)
          seen.emplace(validity::kindName(v.kind), v.feature);
        for (const auto& [kind, feature] : seen)
          violations.push_back({{"kind", kind}, {"feature", feature.empty() ? json(nullptr) : json(feature)}});
      } catch (const InputError& e) {
        error = e.what();
      } catch (const std::bad_alloc&) {
        error = "out of memory";
      }
    out["valid"] = valid;
    out["violations"] = std::move(violations);
    if (!error.empty())
      out["error"] = error;
    out["seconds"] = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return out.dump();
  }

private:
  /// The worker's session at the model as given, and whether that solves
  /// and is valid (once per worker, not counted in any sample's time); the
  /// error, for every sample, when the model cannot be taken at all.
  std::string start() {
    if (!started_) {
      started_ = true;
      try {
        session_.emplace(model_, options_);
        baseSolvable_ = session_->solvable();
        baseValid_ = baseSolvable_ && session_->checkReport().valid();
      } catch (const InputError& e) {
        startError_ = e.what();
      }
    }
    return startError_;
  }

  /// Sample k's report: one edit from the model as given, then undone.
  validity::Report report(std::size_t k, const std::vector<double>& values) {
    const Operation op = sampleOperation(spec_, k, values);
    if (!baseSolvable_) {
      // Nothing to edit from: the sample's document in a session of its own.
      ModelDocument doc = model_;
      applyToDocument(doc, op);
      Session alone(std::move(doc), options_);
      return alone.checkReport();
    }
    EditOptions eo;
    eo.accept = true; // keep the sample's state, valid or not: its report is the answer
    const EditRun run = session_->edit({op}, eo);
    const OperationResult& result = run.operations.front();
    if (result.status == OperationResult::Status::Refused)
      return result.report; // it does not solve; the session stayed where it was
    // From a valid model the edit's checks over what it changed (its
    // interaction scope, every geometric stage) are the whole answer: the
    // rest is as it was, valid. But an edit the document refuses is checked
    // no further (the stages before solving stop it), and from an invalid
    // model the violations it did not touch count too: then the whole check.
    const bool documentStage =
        std::any_of(result.report.violations.begin(), result.report.violations.end(), [](const auto& v) {
          return v.stage == validity::Stage::Dimension || v.stage == validity::Stage::Algebraic ||
                 v.stage == validity::Stage::ModelConstraint;
        });
    validity::Report r = baseValid_ && !documentStage ? result.report : session_->checkReport();
    session_->undo(); // back to the model as given: the next sample is one edit from it
    return r;
  }

  const ModelDocument& model_;
  const SweepSpec& spec_;
  SessionOptions options_;
  std::optional<Session> session_;
  bool started_ = false, baseSolvable_ = false, baseValid_ = false;
  std::string startError_;
};

} // namespace

std::optional<json> runSweep(const ModelDocument& model, const SweepSpec& spec, SessionOptions options,
                             const validity::Spread& spread, const std::vector<std::size_t>& indices) {
  for (std::size_t i = 0; i < indices.size(); ++i)
    if (indices[i] >= spec.samples || (i > 0 && indices[i] <= indices[i - 1]))
      throw InputError("indices[" + std::to_string(i) + "]", "sample indices are increasing and below the sweep's " +
                                                                 std::to_string(spec.samples) + " samples");
  options.hints = false;
  options.exactTier = false; // validity only: no overlap volumes
  options.historyLimit = 1;  // each sample is undone
  Worker worker(model, spec, options);
  const std::size_t n = indices.empty() ? spec.samples : indices.size();
  const auto texts = spread(n, [&](std::size_t begin, std::size_t end) {
    std::vector<std::string> out;
    out.reserve(end - begin);
    for (std::size_t i = begin; i < end; ++i)
      out.push_back(worker.sample(indices.empty() ? i : indices[i]));
    return out;
  });
  if (!texts)
    return std::nullopt;
  json answer;
  answer["samples"] = json::array();
  std::size_t valid = 0;
  for (const auto& t : *texts) {
    json s = json::parse(t);
    valid += s.at("valid").get<bool>() ? 1 : 0;
    answer["samples"].push_back(std::move(s));
  }
  answer["valid_fraction"] = n == 0 ? 0.0 : static_cast<double>(valid) / static_cast<double>(n);
  return answer;
}

std::string describeSweep(const json& answer) {
  std::ostringstream s;
  std::size_t valid = 0, total = 0;
  for (const auto& x : answer.at("samples")) {
    ++total;
    s << "sample " << x.at("index").get<std::size_t>() << ":";
    bool first = true;
    for (const auto& [k, v] : x.at("params").items()) {
      s << (first ? " " : ", ") << k << " = " << v.get<double>();
      first = false;
    }
    if (x.at("valid").get<bool>()) {
      ++valid;
      s << ": valid\n";
      continue;
    }
    s << ": invalid";
    if (const auto e = x.find("error"); e != x.end())
      s << " (" << e->get<std::string>() << ")";
    std::string sep = " (";
    for (const auto& v : x.at("violations")) {
      s << sep << v.at("kind").get<std::string>();
      if (!v.at("feature").is_null())
        s << " of " << v.at("feature").get<std::string>();
      sep = ", ";
    }
    s << (sep == ", " ? ")" : "") << "\n";
  }
  s << valid << " of " << total << " samples valid\n";
  return s.str();
}

} // namespace semform::session
