// Class validation (thesis §5.3): where in its own parameter space does a
// feature class fail to produce what it declares?

#include "semform/validity/class_validation.h"

#include "semform/kernel/feature_model.h"
#include "semform/nurbs/progress.h"
#include "semform/nurbs/suggest.h"
#include "semform/validity/checker.h"

#include <algorithm>
#include <bit>
#include <cstdint>
#include <random>
#include <set>
#include <sstream>
#include <tbb/parallel_for.h>

namespace semform::validity {

namespace {

/// Parameter values for sample k, inside the ranges and the algebraic constraints.
std::optional<std::vector<double>> sampleValues(const FeatureClass& c, std::uint64_t seed, int k) {
  std::seed_seq seq{static_cast<std::uint32_t>(seed), static_cast<std::uint32_t>(seed >> 32),
                    static_cast<std::uint32_t>(k)};
  std::mt19937_64 rng(seq);
  for (int attempt = 0; attempt < 200; ++attempt) {
    std::vector<double> v;
    for (const auto& p : c.parameters) {
      double lo = p.defaultValue * 0.5, hi = p.defaultValue * 1.5;
      if (p.range)
        lo = p.range->first, hi = p.range->second;
      if (lo > hi)
        std::swap(lo, hi);
      v.push_back(std::uniform_real_distribution<double>(lo, hi)(rng));
    }
    bool ok = true;
    for (const auto& r : c.algebraic)
      ok = ok && r.holds(v.data(), 1e-9);
    if (ok)
      return v;
  }
  return std::nullopt;
}

} // namespace

ClassValidation validateClass(const ModelDocument& library, const std::string& className, int samples,
                              std::uint64_t seed) {
  return *validateClass(library, className, samples, seed, spreadHere);
}

std::optional<ClassValidation> validateClass(const ModelDocument& library, const std::string& className, int samples,
                                             std::uint64_t seed, const Spread& spread) {
  const FeatureClass* c = library.findClass(className);
  if (!c) {
    std::string known;
    for (const auto& [n, k] : library.classes)
      known += (known.empty() ? "" : ", ") + n;
    throw InputError("class '" + className + "'", "no such class in " + library.path +
                                                      didYouMean(className, library.classNames()) + " (it has " +
                                                      known + ")");
  }
  if (c->shape.kind == ShapeDef::Kind::Blend || c->shape.kind == ShapeDef::Kind::Wrap)
    throw InputError("class '" + className + "'",
                     std::string("a ") + shapeKindName(c->shape.kind) +
                         " is built on the faces of other features, so it cannot be sampled on its own; validate "
                         "it in a model with semform check");
  if (samples < 1)
    throw InputError("samples", "the number of samples must be at least 1");
  // Each sample's result as text (what a spread carries between
  // processes): feasible, its values, its violations.
  const ChunkWork work = [&](std::size_t begin, std::size_t end) {
    std::vector<std::string> texts(end - begin);
    ProgressStage progress("validating samples", end - begin);
    tbb::parallel_for(begin, end, [&](std::size_t k) {
      struct Step {
        ProgressStage& p;
        ~Step() { p.step(); }
      } step{progress};
      nlohmann::ordered_json r;
      const auto v = sampleValues(*c, seed, static_cast<int>(k));
      r["feasible"] = v.has_value();
      if (v) {
        // Bit for bit (a range spanning the doubles draws infinities, which JSON cannot hold).
        std::vector<std::uint64_t> bits;
        for (const double x : *v)
          bits.push_back(std::bit_cast<std::uint64_t>(x));
        r["values"] = bits;
        ModelDocument doc;
        doc.path = library.path;
        doc.units = library.units;
        doc.sampling = library.sampling;
        doc.classes = library.classes;
        FeatureInstance f;
        f.id = "sample";
        f.className = className;
        for (std::size_t i = 0; i < c->parameters.size(); ++i)
          f.params.emplace_back(c->parameters[i].name, (*v)[i]);
        f.placement = Placement{};
        doc.features.push_back(f);
        CheckOptions o;
        o.geometryOnly = true;
        o.hints = false;
        Checker checker(o);
        r["violations"] = nlohmann::ordered_json::array();
        for (const auto& x : checkDocument(doc, checker).violations)
          r["violations"].push_back(toJson(x));
      }
      texts[k - begin] = r.dump();
    });
    return texts;
  };
  const auto texts = spread(static_cast<std::size_t>(samples), work);
  if (!texts)
    return std::nullopt;
  struct Result {
    bool feasible = false;
    std::vector<double> values;
    std::vector<Violation> violations;
  };
  std::vector<Result> res;
  res.reserve(texts->size());
  for (const auto& t : *texts) {
    const auto j = nlohmann::ordered_json::parse(t);
    Result& r = res.emplace_back();
    r.feasible = j.at("feasible").get<bool>();
    if (r.feasible) {
      for (const auto& b : j.at("values"))
        r.values.push_back(std::bit_cast<double>(b.get<std::uint64_t>()));
      for (const auto& x : j.at("violations"))
        r.violations.push_back(violationFromJson(x));
    }
  }
  ClassValidation out;
  out.className = className;
  std::map<std::string, std::vector<char>> fails; // kind -> per feasible sample
  std::vector<const Result*> feasible;
  for (const auto& r : res)
    if (r.feasible)
      feasible.push_back(&r);
  out.samples = static_cast<int>(feasible.size());
  for (std::size_t s = 0; s < feasible.size(); ++s) {
    const Result& r = *feasible[s];
    if (r.violations.empty()) {
      ++out.valid;
      continue;
    }
    std::set<std::string> kinds;
    for (const auto& v : r.violations)
      kinds.insert(kindName(v.kind));
    for (const auto& k : kinds) {
      auto& f = fails[k];
      f.resize(feasible.size(), 0);
      f[s] = 1;
      ++out.failures[k];
    }
    if (out.examples.size() < 5) {
      ClassFailure cf;
      for (std::size_t i = 0; i < c->parameters.size(); ++i)
        cf.parameters.emplace_back(c->parameters[i].name, r.values[i]);
      cf.violations = r.violations;
      out.examples.push_back(std::move(cf));
    }
  }
  // The failure rate over each parameter: ten bins over its sampled range.
  constexpr int kBins = 10;
  for (std::size_t i = 0; i < c->parameters.size(); ++i) {
    ParameterHistogram h;
    h.parameter = c->parameters[i].name;
    h.samples.assign(kBins, 0);
    h.failures.assign(kBins, 0);
    if (!feasible.empty()) {
      h.lo = h.hi = feasible.front()->values[i];
      for (const Result* r : feasible)
        h.lo = std::min(h.lo, r->values[i]), h.hi = std::max(h.hi, r->values[i]);
      const double w = h.hi > h.lo ? (h.hi - h.lo) / kBins : 1;
      for (const Result* r : feasible) {
        const int b = std::clamp(static_cast<int>((r->values[i] - h.lo) / w), 0, kBins - 1);
        ++h.samples[static_cast<std::size_t>(b)];
        if (!r->violations.empty())
          ++h.failures[static_cast<std::size_t>(b)];
      }
    }
    out.histograms.push_back(std::move(h));
  }
  // Per kind, the single threshold on one parameter that best separates
  // failing from passing samples (a decision stump).
  for (const auto& [kind, f] : fails) {
    FailureRegion best;
    double bestScore = -1;
    for (std::size_t i = 0; i < c->parameters.size(); ++i) {
      std::vector<std::pair<double, char>> pts;
      for (std::size_t s = 0; s < feasible.size(); ++s)
        pts.emplace_back(feasible[s]->values[i], f[s]);
      std::sort(pts.begin(), pts.end());
      const int total = static_cast<int>(std::count_if(pts.begin(), pts.end(), [](auto& p) { return p.second; }));
      int failBelow = 0, passBelow = 0;
      const int n = static_cast<int>(pts.size());
      for (int cut = 0; cut <= n; ++cut) {
        if (cut > 0)
          (pts[static_cast<std::size_t>(cut - 1)].second ? failBelow : passBelow)++;
        if (cut > 0 && cut < n &&
            pts[static_cast<std::size_t>(cut)].first == pts[static_cast<std::size_t>(cut - 1)].first)
          continue;
        const double t =
            cut == 0 ? pts.front().first
            : cut == n
                ? pts.back().first
                : 0.5 * (pts[static_cast<std::size_t>(cut - 1)].first + pts[static_cast<std::size_t>(cut)].first);
        const int passAbove = (n - total) - passBelow, failAbove = total - failBelow;
        for (bool above : {true, false}) {
          const int fi = above ? failAbove : failBelow, pi = above ? passAbove : passBelow;
          const double score = static_cast<double>(fi) - static_cast<double>(pi); // correct minus wrong
          if (score > bestScore) {
            bestScore = score;
            best = {kind, c->parameters[i].name, above, t, fi, total, pi};
          }
        }
      }
    }
    // Worth saying when it catches most failures and few passing samples,
    // at a threshold inside the sampled range.
    double lo = 1e300, hi = -1e300;
    for (std::size_t i = 0; i < c->parameters.size(); ++i)
      if (c->parameters[i].name == best.parameter)
        for (const Result* r : feasible)
          lo = std::min(lo, r->values[i]), hi = std::max(hi, r->values[i]);
    if (best.failingInside >= 0.8 * best.failingTotal && best.passingInside <= 0.2 * out.samples &&
        best.threshold > lo && best.threshold < hi)
      out.regions.push_back(best);
  }
  return out;
}

nlohmann::ordered_json toJson(const ClassValidation& v) {
  nlohmann::ordered_json j;
  j["class"] = v.className;
  j["samples"] = v.samples;
  j["valid"] = v.valid;
  j["failures"] = nlohmann::ordered_json::object();
  for (const auto& [k, n] : v.failures)
    j["failures"][k] = n;
  j["regions"] = nlohmann::ordered_json::array();
  for (const auto& r : v.regions)
    j["regions"].push_back({{"kind", r.kind},
                            {"parameter", r.parameter},
                            {"where", r.above ? ">" : "<"},
                            {"threshold", r.threshold},
                            {"failing_inside", r.failingInside},
                            {"failing_total", r.failingTotal},
                            {"passing_inside", r.passingInside}});
  j["examples"] = nlohmann::ordered_json::array();
  for (const auto& e : v.examples) {
    nlohmann::ordered_json p = nlohmann::ordered_json::object();
    for (const auto& [n, x] : e.parameters)
      p[n] = x;
    nlohmann::ordered_json vs = nlohmann::ordered_json::array();
    for (const auto& x : e.violations)
      vs.push_back(toJson(x));
    j["examples"].push_back({{"parameters", p}, {"violations", vs}});
  }
  j["histograms"] = nlohmann::ordered_json::array();
  for (const auto& h : v.histograms)
    j["histograms"].push_back(
        {{"parameter", h.parameter}, {"range", {h.lo, h.hi}}, {"samples", h.samples}, {"failures", h.failures}});
  return j;
}

std::string describe(const ClassValidation& v) {
  std::ostringstream s;
  s << v.className << ": " << v.valid << " of " << v.samples << " samples valid\n";
  for (const auto& [k, n] : v.failures)
    s << "  " << k << ": fails in " << n << " samples\n";
  for (const auto& r : v.regions)
    s << "  " << r.kind << " where " << r.parameter << (r.above ? " > " : " < ") << r.threshold << " ("
      << r.failingInside << " of its " << r.failingTotal << " failing samples, " << r.passingInside
      << " passing ones): restrict the range of " << r.parameter << " or relax the class\n";
  for (const auto& e : v.examples) {
    s << "  e.g.";
    for (const auto& [n, x] : e.parameters)
      s << " " << n << "=" << x;
    s << ": " << (e.violations.empty() ? "" : e.violations[0].message) << "\n";
  }
  return s.str();
}

} // namespace semform::validity
