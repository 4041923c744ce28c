#include "cli/cli_common.h"

#include <cmath>
#include <cstdlib>

namespace travsim::cli {

std::array<double, 2> parsePair(const std::string& flag, const std::string& text) {
  const auto comma = text.find(',');
  auto number = [&](const std::string& part) {
    char* end = nullptr;
    const double v = std::strtod(part.c_str(), &end);
    if (part.empty() || end != part.c_str() + part.size() || !std::isfinite(v)) {
      throw UsageError(flag + " expects two numbers A,B; got '" + text + "'");
    }
    return v;
  };
  if (comma == std::string::npos) throw UsageError(flag + " expects two numbers A,B; got '" + text + "'");
  return {number(text.substr(0, comma)), number(text.substr(comma + 1))};
}

void addRasterLoadOptions(CLI::App& cmd, terrain::RasterLoadOptions& options) {
  cmd.add_option("--nodata", options.nodata,
                 "Treat this value as unknown (for rasters that do not declare their nodata value)");
  cmd.add_option("--height-scale", options.height_scale_m,
                 "Metres per raster unit (required for 16-bit PNG heightmaps)")
      ->check(CLI::PositiveNumber);
  cmd.add_option("--height-offset-m", options.height_offset_m, "Added to every height after scaling")
      ->capture_default_str();
  cmd.add_option("--input-resolution-m", options.resolution_m,
                 "Cell size in m for rasters without a geotransform (PNG)")
      ->check(CLI::PositiveNumber);
  cmd.add_option("--band", options.band, "1-based band holding the heights")->capture_default_str();
}

}  // namespace travsim::cli
