// A model file from arbitrary bytes: loaded, then asked for one prediction, as `travsim map` does.
#include "fuzz_util.h"
#include "label/label.h"

#include <cstdlib>

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace travsim;
  const std::string path = fuzz::writeInput("model.json", data, size);
  try {
    const label::Model m = label::loadModel(path);
    const double p = m.predict({std::vector<double>(m.feature_names.size(), 0.0)}).at(0);
    if (!(p >= 0 && p <= 1)) std::abort();  // a loaded model predicts probabilities
  } catch (const std::exception&) {
  }
  return 0;
}
