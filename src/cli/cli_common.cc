#include "cli/cli_common.h"

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstring>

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

std::array<int, 2> parseTile(const std::string& text) {
  const auto p = parsePair("--tile", text);
  if (p[0] != std::floor(p[0]) || p[1] != std::floor(p[1]))
    throw UsageError("--tile expects integer ROW,COL; got '" + text + "'");
  // Beyond 1e7 tiles no terrain travsim reads has the row; the cast to int would wrap.
  if (std::abs(p[0]) > 1e7 || std::abs(p[1]) > 1e7) throw UsageError("--tile " + text + " is outside any tile grid");
  return {static_cast<int>(p[0]), static_cast<int>(p[1])};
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

namespace {
// CLI11 reads "nan" and "inf" into a double and saturates "-1" or a 20-digit number into a uint64
// without a word; every numeric flag goes through these first.
CLI::Validator numberCheck(const std::string& type) {
  return CLI::Validator(
      [type](std::string& text) -> std::string {
        errno = 0;
        char* end = nullptr;
        if (type == "FLOAT") {
          const double v = std::strtod(text.c_str(), &end);
          if (end == text.c_str() || *end != '\0') return "'" + text + "' is not a number";
          if (!std::isfinite(v)) return "'" + text + "' is not a finite number";
        } else if (type == "UINT") {
          if (text.empty() || text.find_first_not_of("0123456789") != std::string::npos)
            return "'" + text + "' is not a non-negative whole number";
          std::strtoull(text.c_str(), &end, 10);
          if (errno == ERANGE) return "'" + text + "' is too large (at most 18446744073709551615)";
        } else if (type == "INT") {
          std::strtoll(text.c_str(), &end, 10);
          if (errno == ERANGE) return "'" + text + "' is out of range";
        }
        return {};
      },
      "");
}
}  // namespace

namespace {
std::string& storedCommandLine() {
  static std::string line;
  return line;
}
}  // namespace

void setCommandLine(int argc, char** argv) {
  std::string out;
  for (int i = 0; i < argc; ++i) out += (i ? " " : "") + std::string(argv[i]);
  storedCommandLine() = out;
}

const std::string& commandLine() { return storedCommandLine(); }

void addNumberChecks(CLI::App& app) {
  for (CLI::Option* opt : app.get_options()) {
    const std::string type = opt->get_type_name();
    for (const char* t : {"FLOAT", "UINT", "INT"})
      if (type.rfind(t, 0) == 0 && (type.size() == std::strlen(t) || type[std::strlen(t)] == ':')) {
        opt->check(numberCheck(t));
        break;
      }
  }
  for (CLI::App* sub : app.get_subcommands({})) addNumberChecks(*sub);
}

}  // namespace travsim::cli
