#include "terrain/raster_io.h"

#include <cpl_conv.h>
#include <cpl_error.h>
#include <gdal_priv.h>
#include <ogr_spatialref.h>

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <filesystem>
#include <limits>
#include <memory>
#include <mutex>
#include <sstream>
#include <system_error>

#include <unistd.h>

namespace fs = std::filesystem;

namespace travsim::terrain {
namespace {

// Heights outside [-11 km, 9 km] are not on Earth; the listed values are the nodata sentinels GIS
// tools write. Either, undeclared, means the file forgot to declare its nodata value.
bool isSentinelValue(float raw) {
  return raw == -9999.0f || raw == -99999.0f || raw == -32768.0f || raw == -32767.0f;
}
bool isOffEarth(double height_m) { return height_m < -11000.0 || height_m > 9000.0; }

void registerGdal() {
  static std::once_flag once;
  std::call_once(once, [] { GDALAllRegister(); });
}

// Silences GDAL's stderr output on this thread and keeps the last message for our exceptions.
class QuietGdal {
 public:
  QuietGdal() {
    CPLPushErrorHandler(CPLQuietErrorHandler);
    CPLErrorReset();
  }
  ~QuietGdal() { CPLPopErrorHandler(); }
  QuietGdal(const QuietGdal&) = delete;
  QuietGdal& operator=(const QuietGdal&) = delete;
  static std::string lastMessage() {
    const char* msg = CPLGetLastErrorMsg();
    return (msg && *msg) ? std::string(": ") + msg : std::string();
  }
};

struct DatasetCloser {
  void operator()(GDALDataset* ds) const { GDALClose(ds); }
};
using DatasetPtr = std::unique_ptr<GDALDataset, DatasetCloser>;

[[noreturn]] void fail(const std::string& path, const std::string& what) {
  throw TerrainError(path + ": " + what);
}

void checkReadableFile(const std::string& path) {
  std::error_code ec;
  const fs::file_status st = fs::status(path, ec);
  if (ec || !fs::exists(st)) fail(path, "no such file");
  if (fs::is_directory(st)) fail(path, "is a directory, not a raster file");
  if (::access(path.c_str(), R_OK) != 0) fail(path, "cannot be read (permission denied)");
}

std::string formatCell(int row, int col) {
  std::ostringstream s;
  s << "row " << row << ", col " << col;
  return s.str();
}

}  // namespace

namespace {

// The band, its shape and the options, checked before any height is read (so a bad option is not
// blamed on a valid raw height).
GDALRasterBand* checkedBand(const std::string& path, GDALDataset* ds, const RasterLoadOptions& options, bool* is_png) {
  const std::string driver = ds->GetDriver() ? ds->GetDriver()->GetDescription() : "";
  const int cols = ds->GetRasterXSize(), rows = ds->GetRasterYSize(), bands = ds->GetRasterCount();
  if (bands < 1) fail(path, "raster has no bands");
  if (options.band < 1 || options.band > bands) {
    fail(path, "band " + std::to_string(options.band) + " requested, file has " +
                   std::to_string(bands));
  }
  if (rows < 3 || cols < 3) {
    fail(path, "raster of " + std::to_string(rows) + " x " + std::to_string(cols) +
                   " cells is degenerate (need at least 3 x 3)");
  }
  const std::int64_t max_cells = std::min(kMaxCells, options.max_cells);
  if (static_cast<std::int64_t>(rows) * cols > max_cells) {
    fail(path, "raster of " + std::to_string(rows) + " x " + std::to_string(cols) +
                   " cells exceeds the limit of " + std::to_string(max_cells) + " cells");
  }
  GDALRasterBand* band = ds->GetRasterBand(options.band);
  // GDAL reads a pixel-interleaved file a block of every band at a time: a 282-byte TIFF declaring
  // 45,136 bands asked for 11.8 GB (found by fuzz_service). Bound the block before reading it.
  int block_x = 0, block_y = 0;
  band->GetBlockSize(&block_x, &block_y);
  const char* interleave = ds->GetMetadataItem("INTERLEAVE", "IMAGE_STRUCTURE");
  const double bands_per_block = interleave && std::string(interleave) == "PIXEL" ? bands : 1;
  const double block_bytes = static_cast<double>(block_x) * block_y * bands_per_block *
                             std::max(1, GDALGetDataTypeSizeBytes(band->GetRasterDataType()));
  if (bands > 4096 || block_bytes > 1024.0 * 1024 * 1024) {
    std::ostringstream m;
    m << "raster blocks of " << block_x << " x " << block_y << " cells x " << bands_per_block << " band(s) need "
      << std::setprecision(3) << block_bytes / (1 << 30) << " GiB to read (" << bands
      << " bands): not a terrain travsim reads; write it with one band (gdal_translate -b " << options.band << ")";
    fail(path, m.str());
  }
  *is_png = driver == "PNG";
  if (*is_png) {
    if (bands != 1 || (band->GetRasterDataType() != GDT_UInt16 &&
                       band->GetRasterDataType() != GDT_Byte)) {
      fail(path, "PNG heightmaps must be single-band grayscale (16-bit); this one has " +
                     std::to_string(bands) + " band(s) of " +
                     GDALGetDataTypeName(band->GetRasterDataType()) +
                     " (a photo is not a heightmap)");
    }
    if (!options.height_scale_m) {
      fail(path, "PNG heights have no unit: give the height scale in metres per PNG unit "
                 "(--height-scale)");
    }
  }
  if (options.height_scale_m && !(*options.height_scale_m > 0 && *options.height_scale_m <= 1e4)) {
    std::ostringstream m;
    m << "height scale " << *options.height_scale_m << " is not a number of metres per unit in (0, 1e4] (--height-scale)";
    fail(path, m.str());
  }
  if (!(std::abs(options.height_offset_m) <= 1e4)) {
    std::ostringstream m;
    m << "height offset " << options.height_offset_m << " m is outside [-1e4, 1e4] m (--height-offset-m)";
    fail(path, m.str());
  }
  return band;
}

// Geometry: north-up, square pixels, metric CRS. `flip_rows`/`flip_cols` say how to turn the stored
// grid north-up.
GridGeometry readGeometry(const std::string& path, GDALDataset* ds, const RasterLoadOptions& options, bool* flip_rows,
                          bool* flip_cols) {
  const int cols = ds->GetRasterXSize(), rows = ds->GetRasterYSize();
  GridGeometry g;
  g.rows = rows;
  g.cols = cols;
  double gt[6];
  if (ds->GetGeoTransform(gt) != CE_None) {
    if (!options.resolution_m) {
      fail(path, "raster has no geotransform, so its cell size is unknown: give it (--input-resolution-m)");
    }
    if (!(*options.resolution_m > 0 && std::isfinite(*options.resolution_m))) {
      fail(path, "resolution must be a positive number of metres");
    }
    const double r = *options.resolution_m;
    const double local[6] = {0.0, r, 0.0, rows * r, 0.0, -r};
    std::copy(local, local + 6, gt);
  }
  if (gt[2] != 0.0 || gt[4] != 0.0) {
    std::ostringstream msg;
    msg << "rotated geotransform (terms " << gt[2] << ", " << gt[4]
        << ") is not supported; warp it north-up first (gdalwarp)";
    fail(path, msg.str());
  }
  if (gt[1] == 0.0 || gt[5] == 0.0) fail(path, "geotransform has a zero pixel size");
  const double px = std::abs(gt[1]), py = std::abs(gt[5]);
  if (std::abs(px - py) > 1e-5 * std::max(px, py)) {
    std::ostringstream msg;
    msg << "non-square pixels (" << px << " x " << py
        << ") are not supported; resample first (gdalwarp -tr R R)";
    fail(path, msg.str());
  }
  double metres_per_unit = 1.0;
  if (const char* wkt = ds->GetProjectionRef(); wkt && *wkt) {
    g.crs_wkt = wkt;
    OGRSpatialReference srs;
    if (srs.importFromWkt(wkt) == OGRERR_NONE) {
      if (srs.IsGeographic()) {
        fail(path, "CRS '" + std::string(srs.GetName() ? srs.GetName() : "?") +
                       "' is geographic (degrees); reproject to a metric CRS first (gdalwarp -t_srs)");
      }
      if (srs.IsProjected() || srs.IsLocal()) metres_per_unit = srs.GetLinearUnits();
    }
  }
  g.resolution_m = px * metres_per_unit;
  *flip_rows = gt[5] > 0;  // south-up: row 0 is the south edge
  *flip_cols = gt[1] < 0;
  if (*flip_rows) {
    gt[3] += rows * gt[5];
    gt[5] = -gt[5];
  }
  if (*flip_cols) {
    gt[0] += cols * gt[1];
    gt[1] = -gt[1];
  }
  std::copy(gt, gt + 6, g.geotransform.begin());

  return g;
}

// Nodata and NaN become NaN, heights are scaled and offset; infinite heights and undeclared nodata
// sentinels are refused naming the cell. Returns the number of valid heights.
std::int64_t cleanHeights(const std::string& path, GDALRasterBand* band, const RasterLoadOptions& options, bool is_png,
                          Grid& heights) {
  const int rows = static_cast<int>(heights.rows()), cols = static_cast<int>(heights.cols());
  int has_nodata = 0;
  double nodata = band->GetNoDataValue(&has_nodata);
  if (options.nodata) {
    has_nodata = 1;
    nodata = *options.nodata;
  }
  const float nodata_f = static_cast<float>(nodata);
  const bool nodata_is_nan = has_nodata && std::isnan(nodata);
  const double scale = options.height_scale_m.value_or(1.0);
  const float kNaN = std::numeric_limits<float>::quiet_NaN();
  std::int64_t valid = 0;
  for (int r = 0; r < rows; ++r) {
    for (int c = 0; c < cols; ++c) {
      float& v = heights(r, c);
      // Huge sentinels (±3.4e38) are often declared with fewer digits than stored: compare relatively.
      const bool is_nodata =
          has_nodata && !nodata_is_nan &&
          (v == nodata_f || (std::abs(nodata) > 1e30 && std::abs(v - nodata) <= 1e-6 * std::abs(nodata)));
      if (std::isnan(v) || is_nodata) {
        v = kNaN;
        continue;
      }
      if (std::isinf(v)) {
        fail(path, std::string("infinite height at ") + formatCell(r, c) +
                       " (declare it nodata or fix the raster)");
      }
      const double h = v * scale + options.height_offset_m;
      if ((!is_png && isSentinelValue(v)) || isOffEarth(h)) {
        std::ostringstream msg;
        msg << "height " << v << " at " << formatCell(r, c)
            << " looks like a nodata sentinel, not an elevation; "
            << (has_nodata ? "it differs from the declared nodata value " + std::to_string(nodata)
                           : std::string("the file declares no nodata value"))
            << " - declare the sentinel with --nodata " << v;
        fail(path, msg.str());
      }
      v = static_cast<float>(h);
      ++valid;
    }
  }
  return valid;
}

}  // namespace

Heightmap loadRaster(const std::string& path, const RasterLoadOptions& options) {
  checkReadableFile(path);
  registerGdal();
  QuietGdal quiet;
  DatasetPtr ds(static_cast<GDALDataset*>(GDALOpen(path.c_str(), GA_ReadOnly)));
  if (!ds) fail(path, "not a raster GDAL can read" + QuietGdal::lastMessage());
  bool is_png = false, flip_rows = false, flip_cols = false;
  GDALRasterBand* band = checkedBand(path, ds.get(), options, &is_png);
  Heightmap map;
  map.geometry = readGeometry(path, ds.get(), options, &flip_rows, &flip_cols);
  const int rows = map.geometry.rows, cols = map.geometry.cols;
  map.elevation_m.resize(rows, cols);
  if (band->RasterIO(GF_Read, 0, 0, cols, rows, map.elevation_m.data(), cols, rows, GDT_Float32, 0,
                     0, nullptr) != CE_None) {
    fail(path, "cannot read the raster data (truncated or corrupt file?)" + QuietGdal::lastMessage());
  }
  if (flip_rows) map.elevation_m = map.elevation_m.colwise().reverse().eval();
  if (flip_cols) map.elevation_m = map.elevation_m.rowwise().reverse().eval();
  if (cleanHeights(path, band, options, is_png, map.elevation_m) == 0)
    fail(path, "raster has no valid height (every cell is nodata)");
  // Provenance written by travsim (generator, seed, labels) travels with the heights.
  for (char** item = ds->GetMetadata(); item && *item; ++item) {
    char* key = nullptr;
    const char* value = CPLParseNameValue(*item, &key);
    if (key && value && std::string(key).rfind("TRAVSIM_", 0) == 0) map.metadata[key] = value;
    CPLFree(key);
  }
  if (!map.metadata.count("TRAVSIM_SOURCE")) map.metadata["TRAVSIM_SOURCE"] = fs::path(path).filename().string();
  return map;
}

void writeGeoTiff(const std::string& path, const GridGeometry& geometry,
                  const std::vector<RasterBand>& bands,
                  const std::map<std::string, std::string>& metadata) {
  if (bands.empty()) fail(path, "nothing to write (no bands)");
  for (const RasterBand& b : bands) {
    if (!b.data || b.data->rows() != geometry.rows || b.data->cols() != geometry.cols) {
      fail(path, "band '" + b.name + "' does not match the grid geometry");
    }
  }
  registerGdal();
  QuietGdal quiet;
  const fs::path target(path);
  std::error_code ec;
  if (target.has_parent_path()) {
    fs::create_directories(target.parent_path(), ec);
    if (ec) fail(path, "cannot create the output directory: " + ec.message());
  }
  if (fs::is_directory(target, ec)) fail(path, "is a directory");
  const std::string partial = path + ".partial";

  GDALDriver* drv = GetGDALDriverManager()->GetDriverByName("GTiff");
  if (!drv) fail(path, "GDAL has no GTiff driver");
  char** create_opts = nullptr;
  create_opts = CSLSetNameValue(create_opts, "COMPRESS", "DEFLATE");
  create_opts = CSLSetNameValue(create_opts, "PREDICTOR", "3");
  create_opts = CSLSetNameValue(create_opts, "TILED", "YES");
  create_opts = CSLSetNameValue(create_opts, "BIGTIFF", "IF_SAFER");
  GDALDataset* raw = drv->Create(partial.c_str(), geometry.cols, geometry.rows,
                                 static_cast<int>(bands.size()), GDT_Float32, create_opts);
  CSLDestroy(create_opts);
  if (!raw) fail(path, "cannot create the file" + QuietGdal::lastMessage());
  bool ok = true;
  {
    DatasetPtr ds(raw);
    double gt[6];
    std::copy(geometry.geotransform.begin(), geometry.geotransform.end(), gt);
    ok = ds->SetGeoTransform(gt) == CE_None;
    if (ok && !geometry.crs_wkt.empty()) ok = ds->SetProjection(geometry.crs_wkt.c_str()) == CE_None;
    for (const auto& [key, value] : metadata) ds->SetMetadataItem(key.c_str(), value.c_str());
    for (size_t i = 0; ok && i < bands.size(); ++i) {
      GDALRasterBand* band = ds->GetRasterBand(static_cast<int>(i) + 1);
      band->SetDescription(bands[i].name.c_str());
      band->SetNoDataValue(std::numeric_limits<double>::quiet_NaN());
      ok = band->RasterIO(GF_Write, 0, 0, geometry.cols, geometry.rows,
                          const_cast<float*>(bands[i].data->data()), geometry.cols, geometry.rows,
                          GDT_Float32, 0, 0, nullptr) == CE_None;
    }
    if (ok) ds->FlushCache(true);
  }  // closing flushes the rest; a failure there shows up as the thread's last error
  if (!ok || CPLGetLastErrorType() >= CE_Failure) {
    const std::string why = QuietGdal::lastMessage();
    fs::remove(partial, ec);
    fail(path, "writing failed (disk full or not writable?)" + why);
  }
  fs::rename(partial, target, ec);
  if (ec) {
    fs::remove(partial, ec);
    fail(path, "cannot move the finished file into place: " + ec.message());
  }
}

void writeHeightmap(const std::string& path, const Heightmap& map) {
  // Never write what loadRaster refuses: a resample or generator too coarse for its extent.
  const GridGeometry& g = map.geometry;
  if (g.rows < 3 || g.cols < 3) {
    std::ostringstream m;
    m << "refusing to write a heightmap of " << g.rows << " x " << g.cols << " cells at " << g.resolution_m
      << " m: travsim reads rasters of at least 3 x 3 cells; choose a smaller resolution";
    fail(path, m.str());
  }
  if (!(std::isfinite(g.resolution_m) && g.resolution_m > 0)) fail(path, "refusing to write a heightmap without a positive cell size");
  std::vector<RasterBand> bands{{"elevation_m", &map.elevation_m}};
  for (const auto& [name, grid] : map.layers) bands.push_back({name, &grid});
  writeGeoTiff(path, map.geometry, bands, map.metadata);
}

namespace {
std::string nameWithCode(const char* name, const char* auth, const char* code) {
  std::string out = name ? name : "unnamed";
  if (auth && code) out += std::string(" (") + auth + ":" + code + ")";
  return out;
}
}  // namespace

std::string crsName(const std::string& crs_wkt) {
  if (crs_wkt.empty()) return "local";
  OGRSpatialReference srs;
  if (srs.importFromWkt(crs_wkt.c_str()) != OGRERR_NONE) return "unknown";
  if (srs.IsCompound()) {
    // Projected + vertical (a DTM in ETRS89 / UTM with heights in DHHN2016): name both parts.
    OGRSpatialReference horizontal(srs);
    horizontal.StripVertical();
    const std::string h = nameWithCode(horizontal.GetName(), horizontal.GetAuthorityName(nullptr),
                                       horizontal.GetAuthorityCode(nullptr));
    const std::string v = nameWithCode(srs.GetAttrValue("VERT_CS"), srs.GetAuthorityName("VERT_CS"),
                                       srs.GetAuthorityCode("VERT_CS"));
    return h + ", heights " + v;
  }
  return nameWithCode(srs.GetName(), srs.GetAuthorityName(nullptr), srs.GetAuthorityCode(nullptr));
}

std::string horizontalCrs(const std::string& crs_wkt) {
  if (crs_wkt.empty()) return crs_wkt;
  OGRSpatialReference srs;
  if (srs.importFromWkt(crs_wkt.c_str()) != OGRERR_NONE || !srs.IsCompound()) return crs_wkt;
  srs.StripVertical();
  char* wkt = nullptr;
  if (srs.exportToWkt(&wkt) != OGRERR_NONE) {
    CPLFree(wkt);
    return crs_wkt;
  }
  std::string out = wkt;
  CPLFree(wkt);
  return out;
}

}  // namespace travsim::terrain
