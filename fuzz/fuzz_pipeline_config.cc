// The pipeline config from arbitrary bytes, as `travsim pipeline --config` reads it.
#include "app/pipeline.h"
#include "fuzz_util.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace travsim;
  const std::string path = fuzz::writeInput("config.json", data, size);
  try {
    const app::PipelineConfig c = app::loadPipelineConfig(path);
    (void)app::pipelineConfigJson(c);
  } catch (const std::exception&) {
  }
  return 0;
}
