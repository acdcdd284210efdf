// A solved model's features sampled as the cellular model takes them.

#include "semform/cells/sampling.h"

namespace semform::cells {

std::vector<FeatureInput> sampleFeatures(const FeatureModel& model, const implicit::SamplingOptions& options) {
  std::vector<implicit::SampleItem> items;
  for (const auto& f : model.features())
    items.push_back({&f.brep, f.id});
  const auto sets = implicit::sampleBreps(items, options);
  std::vector<FeatureInput> in;
  for (std::size_t i = 0; i < sets.size(); ++i)
    in.push_back({items[i].name, model.document().findClass(model.features()[i].className)->nature == Nature::Additive,
                  sets[i]});
  return in;
}

} // namespace semform::cells
