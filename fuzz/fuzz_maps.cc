// A maps file from arbitrary bytes: read, then planned over with Dijkstra between two corners, as
// `travsim plan` does.
#include "fuzz_util.h"
#include "label/label.h"
#include "plan/route.h"

#include <cstdlib>

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace travsim;
  const std::string path = fuzz::writeInput("maps.tif", data, size);
  try {
    const label::TraversabilityMaps maps = label::loadMapsGeoTiff(path);
    plan::RouteRequest r;
    const double w = maps.geometry.cols * maps.tile_m, h = maps.geometry.rows * maps.tile_m;
    r.from = {0.5 * maps.tile_m, 0.5 * maps.tile_m};
    r.to = {w - 0.5 * maps.tile_m, h - 0.5 * maps.tile_m};
    const plan::Route route = plan::planRoute(maps, r);
    if (route.found && !(route.success_probability >= 0 && route.success_probability <= 1)) std::abort();
  } catch (const std::exception&) {
  }
  return 0;
}
