// The raster loader on arbitrary bytes (GeoTIFF, PNG, ESRI ASCII grid: GDAL identifies the format by
// content). Any exception is a refusal, which is the point; a crash or a hang is a finding.
#include "fuzz_util.h"
#include "terrain/terrain.h"

#include <cmath>
#include <cstdlib>

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace travsim;
  const std::string path = fuzz::writeInput("in.raster", data, size);
  try {
    terrain::RasterLoadOptions options;
    if (size > 0 && data[0] == 0x89) options.height_scale_m = 0.001, options.resolution_m = 0.05;  // PNG
    const terrain::Heightmap map = terrain::loadRaster(path, options);
    // What loadRaster promises: a grid of at least 3 x 3 finite-or-NaN heights with a positive cell size.
    if (map.geometry.rows < 3 || map.geometry.cols < 3 || !(map.geometry.resolution_m > 0)) std::abort();
    for (int r = 0; r < map.geometry.rows; ++r)
      for (int c = 0; c < map.geometry.cols; ++c)
        if (std::isinf(map.elevation_m(r, c))) std::abort();
  } catch (const std::exception&) {
  }
  return 0;
}
