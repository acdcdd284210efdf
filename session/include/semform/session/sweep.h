#pragma once

// `semform sweep MODEL SWEEP.json` (CLI.md §sweep, PYTHON.md `Model.sweep`):
// the model evaluated at many parameter values, each sample valid or not
// with its violations. The samples are independent: a Spread
// (validity/spread.h) runs them in this process or over MPI ranks, each
// worker walking its samples in one incremental session, and the answer
// is the same, sample for sample, however they were spread.

#include "semform/kernel/model_document.h"
#include "semform/session/session.h"
#include "semform/validity/spread.h"

#include <cstdint>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace semform::session {

/// One swept parameter: `<feature>.<parameter>` and where its values come from.
struct SweepAxis {
  std::string feature, parameter;
  std::string pointer;                            ///< its entry in the sweep document
  std::vector<double> values;                     ///< `values`, or a grid's evenly spaced samples of `range`
  std::optional<std::pair<double, double>> range; ///< `range` (a random sweep draws from it)
  std::string key() const { return feature + "." + parameter; }
};

/// A sweep document, read and checked against the model.
struct SweepSpec {
  enum class Method { Grid, Random } method = Method::Grid;
  std::vector<SweepAxis> axes; ///< in the order of their names (as semform reads every JSON object)
  std::size_t samples = 0;     ///< how many samples (a grid: the product of the axes' counts)
  std::uint64_t seed = 1;      ///< random: sample k draws from its own generator seeded with (seed, k)
  std::string file;            ///< for messages
};

/// The most samples one sweep may have (a grid's product included): about
/// what a rank-0 answer of a few GB holds.
inline constexpr std::size_t kMaxSweepSamples = 10'000'000;

/// Reads a sweep document (CLI.md): `{"parameters": {"<feature>.<parameter>":
/// {"range": [a, b], "samples": n} | {"values": [...]}}, "method": "grid" |
/// "random", "samples": N, "seed": S}`. A grid takes each range's own
/// `samples` (else the top-level `samples`) evenly spaced values, ends
/// included, and walks them as nested loops, the first parameter (in the
/// order of the names: a JSON object's members have no order) slowest;
/// a random sweep draws `samples` samples, each parameter uniform in its
/// range or among its values. Every error is a DocumentError naming `file`
/// and the pointer (an unknown feature or parameter with "did you mean").
SweepSpec readSweep(const nlohmann::json& document, const std::string& file, const ModelDocument& model);
SweepSpec loadSweep(const std::string& path, const ModelDocument& model);

/// Sample k's values, one per axis in axis order.
std::vector<double> sampleValues(const SweepSpec& spec, std::size_t k);

/// The sweep's answer, on the process that writes it (nullopt on the
/// others): `{"samples": [{"index", "params", "valid", "violations":
/// [{"kind", "feature"}], "seconds"}...], "valid_fraction"}` in sample
/// order. `indices` (sorted, each < spec.samples) restricts it to those
/// samples (an mpi4py script's share); empty: every sample. A sample the
/// pipeline cannot take (an InputError deep in a feature's geometry, the
/// memory budget) is invalid with its `error`. `options` are each worker
/// session's (hints are never searched).
std::optional<nlohmann::ordered_json> runSweep(const ModelDocument& model, const SweepSpec& spec,
                                               SessionOptions options,
                                               const validity::Spread& spread = validity::spreadHere,
                                               const std::vector<std::size_t>& indices = {});

/// A readable account of a sweep's answer: one line per sample and the valid fraction.
std::string describeSweep(const nlohmann::ordered_json& answer);

} // namespace semform::session
