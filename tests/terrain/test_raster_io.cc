#include "terrain/features.h"
#include "terrain/raster_io.h"
#include "test_util.h"

#include <gdal_priv.h>
#include <ogr_spatialref.h>
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <limits>
#include <vector>

#include <unistd.h>

namespace travsim::terrain {
namespace {

using travsim::testing::dataFile;
using travsim::testing::scratchDir;

// Writes a raster with any geotransform, type and nodata through GDAL, as third-party tools would.
void writeRaw(const std::string& path, const char* driver, int rows, int cols,
              const std::vector<float>& values, const std::array<double, 6>& gt,
              GDALDataType type = GDT_Float32, std::optional<double> nodata = {},
              const char* wkt = nullptr, int bands = 1) {
  GDALAllRegister();
  GDALDriver* drv = GetGDALDriverManager()->GetDriverByName(driver);
  ASSERT_NE(drv, nullptr);
  GDALDriver* mem = GetGDALDriverManager()->GetDriverByName("MEM");
  GDALDataset* ds = mem->Create("", cols, rows, bands, type, nullptr);
  double g[6];
  std::copy(gt.begin(), gt.end(), g);
  ds->SetGeoTransform(g);
  if (wkt) ds->SetProjection(wkt);
  for (int b = 1; b <= bands; ++b) {
    GDALRasterBand* band = ds->GetRasterBand(b);
    if (nodata) band->SetNoDataValue(*nodata);
    ASSERT_EQ(band->RasterIO(GF_Write, 0, 0, cols, rows, const_cast<float*>(values.data()), cols,
                             rows, GDT_Float32, 0, 0, nullptr),
              CE_None);
  }
  GDALDataset* out = drv->CreateCopy(path.c_str(), ds, FALSE, nullptr, nullptr, nullptr);
  ASSERT_NE(out, nullptr);
  GDALClose(out);
  GDALClose(ds);
  // PNG has no geotransform of its own; GDAL would keep ours in a side-car we do not want.
  if (std::string(driver) == "PNG") std::filesystem::remove(path + ".aux.xml");
}

std::vector<float> ramp(int rows, int cols) {
  std::vector<float> v(static_cast<size_t>(rows) * cols);
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < cols; ++c) v[static_cast<size_t>(r) * cols + c] = static_cast<float>(10 * r + c);
  return v;
}

void expectLoadError(const std::string& path, const std::string& fragment,
                     const RasterLoadOptions& opts = {}) {
  try {
    loadRaster(path, opts);
    ADD_FAILURE() << "no error for " << path;
  } catch (const TerrainError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find(fragment), std::string::npos) << msg;
    EXPECT_NE(msg.find(path), std::string::npos) << "message must name the file: " << msg;
  }
}

bool hasSentinel(const Heightmap& m) {
  for (Eigen::Index i = 0; i < m.elevation_m.size(); ++i) {
    const float v = m.elevation_m.data()[i];
    if (!std::isnan(v) && (std::abs(v) > 1e4f || v == -9999.0f)) return true;
  }
  return false;
}

TEST(SharedData, DroneDsmLoadsWithoutItsNodataSentinel) {
  const Heightmap m = loadRaster(dataFile("drone_dsm_crops_1cm.tif"));
  EXPECT_EQ(m.rows(), 640);
  EXPECT_EQ(m.cols(), 957);
  EXPECT_NEAR(m.resolution(), 0.00979, 1e-5);
  EXPECT_FALSE(hasSentinel(m));
  const HeightStats s = heightStats(m);
  EXPECT_NEAR(s.max_m - s.min_m, 0.33, 0.15);
  EXPECT_NE(crsName(m.geometry.crs_wkt).find("32616"), std::string::npos);
}

TEST(SharedData, UrbanDsmLoads) {
  const Heightmap m = loadRaster(dataFile("urban_dsm_1m.tif"));
  EXPECT_EQ(m.rows(), 175);
  EXPECT_EQ(m.cols(), 223);
  EXPECT_DOUBLE_EQ(m.resolution(), 1.0);
  EXPECT_FALSE(hasSentinel(m));
}

TEST(SharedData, LidarDtmLoadsWithoutMinus9999) {
  const Heightmap m = loadRaster(dataFile("lidar_dtm_flat_0p5m.tif"));
  EXPECT_EQ(m.rows(), 100);
  EXPECT_EQ(m.cols(), 100);
  EXPECT_DOUBLE_EQ(m.resolution(), 0.5);
  EXPECT_FALSE(hasSentinel(m));
  const HeightStats s = heightStats(m);
  EXPECT_LT(s.max_m - s.min_m, 5.0);  // nearly flat
}

TEST(SharedData, LasPointCloudIsNotARaster) {
  expectLoadError(dataFile("lidar_ground_points.las"), "not a raster");
}

TEST(RasterIo, GeoTiffRoundTripKeepsGeometryAndNaN) {
  const auto dir = scratchDir("roundtrip");
  Heightmap m;
  m.geometry = localGeometry(5, 7, 0.25);
  m.geometry.geotransform = {300000, 0.25, 0, 5000001.25, 0, -0.25};
  OGRSpatialReference srs;
  srs.importFromEPSG(32633);
  char* wkt = nullptr;
  srs.exportToWkt(&wkt);
  m.geometry.crs_wkt = wkt;
  CPLFree(wkt);
  m.elevation_m.resize(5, 7);
  for (int i = 0; i < 35; ++i) m.elevation_m.data()[i] = 0.5f * i;
  m.elevation_m(2, 3) = std::numeric_limits<float>::quiet_NaN();
  m.layers["slope"] = Grid::Constant(5, 7, 0.1f);
  m.metadata["TRAVSIM_SEED"] = "42";
  const std::string path = (dir / "a.tif").string();
  writeHeightmap(path, m);
  const Heightmap back = loadRaster(path);
  EXPECT_EQ(back.rows(), 5);
  EXPECT_EQ(back.cols(), 7);
  EXPECT_DOUBLE_EQ(back.resolution(), 0.25);
  for (int k = 0; k < 6; ++k) EXPECT_DOUBLE_EQ(back.geometry.geotransform[k], m.geometry.geotransform[k]);
  EXPECT_NE(crsName(back.geometry.crs_wkt).find("32633"), std::string::npos);
  EXPECT_TRUE(std::isnan(back.at(2, 3)));
  EXPECT_FLOAT_EQ(back.at(4, 6), 17.0f);
  RasterLoadOptions band2;
  band2.band = 2;
  EXPECT_FLOAT_EQ(loadRaster(path, band2).at(0, 0), 0.1f);
  EXPECT_FALSE(std::filesystem::exists(path + ".partial"));
}

TEST(RasterIo, SouthUpRasterIsFlippedNorthUp) {
  const auto dir = scratchDir("southup");
  const std::string path = (dir / "s.tif").string();
  // Row 0 of a south-up file is its south edge.
  writeRaw(path, "GTiff", 4, 3, ramp(4, 3), {1000, 1, 0, 2000, 0, 1});
  const Heightmap m = loadRaster(path);
  EXPECT_FLOAT_EQ(m.at(0, 0), 30.0f);  // the file's last row is the north edge
  EXPECT_FLOAT_EQ(m.at(3, 2), 2.0f);
  EXPECT_DOUBLE_EQ(m.geometry.geotransform[3], 2004.0);
  EXPECT_DOUBLE_EQ(m.geometry.geotransform[5], -1.0);
}

TEST(RasterIo, EsriAsciiGridNodataBecomesNaN) {
  const auto dir = scratchDir("asc");
  const std::string path = (dir / "g.asc").string();
  std::ofstream(path) << "ncols 4\nnrows 3\nxllcorner 100\nyllcorner 200\ncellsize 0.5\n"
                         "NODATA_value -9999\n1 2 3 4\n5 -9999 7 8\n9 10 11 12\n";
  const Heightmap m = loadRaster(path);
  EXPECT_EQ(m.rows(), 3);
  EXPECT_EQ(m.cols(), 4);
  EXPECT_DOUBLE_EQ(m.resolution(), 0.5);
  EXPECT_TRUE(std::isnan(m.at(1, 1)));
  EXPECT_FLOAT_EQ(m.at(0, 0), 1.0f);
  EXPECT_FLOAT_EQ(m.at(2, 3), 12.0f);
}

TEST(RasterIo, UndeclaredNodataIsCaughtAndCanBeDeclared) {
  const auto dir = scratchDir("undeclared");
  const std::string path = (dir / "u.tif").string();
  auto v = ramp(4, 4);
  v[5] = -9999.0f;
  writeRaw(path, "GTiff", 4, 4, v, {0, 1, 0, 4, 0, -1});
  expectLoadError(path, "--nodata");
  RasterLoadOptions opts;
  opts.nodata = -9999;
  const Heightmap m = loadRaster(path, opts);
  EXPECT_TRUE(std::isnan(m.at(1, 1)));
  EXPECT_FLOAT_EQ(m.at(1, 2), 12.0f);
}

TEST(RasterIo, SixteenBitPngNeedsAnExplicitScale) {
  const auto dir = scratchDir("png");
  const std::string path = (dir / "h.png").string();
  auto v = ramp(5, 5);
  for (float& x : v) x *= 100;
  writeRaw(path, "PNG", 5, 5, v, {0, 1, 0, 0, 0, 1}, GDT_UInt16);
  expectLoadError(path, "--height-scale");
  RasterLoadOptions opts;
  opts.height_scale_m = 0.001;
  opts.resolution_m = 0.1;
  const Heightmap m = loadRaster(path, opts);
  EXPECT_NEAR(m.at(4, 4), 4.4, 1e-6);
  EXPECT_DOUBLE_EQ(m.resolution(), 0.1);
}

TEST(RasterIo, PhotoPngIsNotAHeightmap) {
  const auto dir = scratchDir("photo");
  const std::string path = (dir / "photo.png").string();
  writeRaw(path, "PNG", 8, 8, std::vector<float>(64, 128.0f), {0, 1, 0, 0, 0, 1}, GDT_Byte, {},
           nullptr, 3);
  RasterLoadOptions opts;
  opts.height_scale_m = 1.0;
  expectLoadError(path, "photo is not a heightmap", opts);
}

TEST(BadInputs, MissingDirectoryTextTruncated) {
  const auto dir = scratchDir("bad");
  expectLoadError((dir / "nope.tif").string(), "no such file");
  expectLoadError(dir.string(), "is a directory");
  const std::string text = (dir / "notes.tif").string();
  std::ofstream(text) << "this is not a raster, just a note\n";
  expectLoadError(text, "not a raster");
  // The first KiB of a real GeoTIFF.
  const std::string cut = (dir / "cut.tif").string();
  {
    std::ifstream in(dataFile("drone_dsm_crops_1cm.tif"), std::ios::binary);
    std::vector<char> head(1024);
    in.read(head.data(), 1024);
    std::ofstream(cut, std::ios::binary).write(head.data(), 1024);
  }
  try {
    loadRaster(cut);
    ADD_FAILURE() << "a truncated GeoTIFF loaded";
  } catch (const TerrainError& e) {
    EXPECT_NE(std::string(e.what()).find(cut), std::string::npos);
  }
}

TEST(BadInputs, UnreadableFile) {
  if (geteuid() == 0) GTEST_SKIP() << "root reads any file; permission errors cannot be provoked";
  const auto dir = scratchDir("noperm");
  const std::string path = (dir / "locked.tif").string();
  writeRaw(path, "GTiff", 4, 4, ramp(4, 4), {0, 1, 0, 4, 0, -1});
  std::filesystem::permissions(path, std::filesystem::perms::none);
  expectLoadError(path, "permission denied");
}

TEST(BadInputs, DegenerateRasters) {
  const auto dir = scratchDir("degenerate");
  const std::string thin = (dir / "thin.tif").string();
  writeRaw(thin, "GTiff", 1, 50, std::vector<float>(50, 1.0f), {0, 1, 0, 1, 0, -1});
  expectLoadError(thin, "degenerate");

  const std::string empty = (dir / "allnodata.tif").string();
  writeRaw(empty, "GTiff", 4, 4, std::vector<float>(16, -9999.0f), {0, 1, 0, 4, 0, -1}, GDT_Float32,
           -9999.0);
  expectLoadError(empty, "no valid height");

  const std::string nan = (dir / "allnan.tif").string();
  writeRaw(nan, "GTiff", 4, 4, std::vector<float>(16, std::nanf("")), {0, 1, 0, 4, 0, -1});
  expectLoadError(nan, "no valid height");

  const std::string inf = (dir / "inf.tif").string();
  auto v = ramp(4, 4);
  v[6] = std::numeric_limits<float>::infinity();
  writeRaw(inf, "GTiff", 4, 4, v, {0, 1, 0, 4, 0, -1});
  expectLoadError(inf, "infinite height at row 1, col 2");

  const std::string rotated = (dir / "rotated.tif").string();
  writeRaw(rotated, "GTiff", 4, 4, ramp(4, 4), {0, 1, 0.2, 4, 0.2, -1});
  expectLoadError(rotated, "rotated");

  const std::string nonsquare = (dir / "nonsquare.tif").string();
  writeRaw(nonsquare, "GTiff", 4, 4, ramp(4, 4), {0, 1, 0, 4, 0, -0.5});
  expectLoadError(nonsquare, "non-square");

  OGRSpatialReference wgs84;
  wgs84.importFromEPSG(4326);
  char* wkt = nullptr;
  wgs84.exportToWkt(&wkt);
  const std::string degrees = (dir / "degrees.tif").string();
  writeRaw(degrees, "GTiff", 4, 4, ramp(4, 4), {10, 1e-5, 0, 50, 0, -1e-5}, GDT_Float32, {}, wkt);
  CPLFree(wkt);
  expectLoadError(degrees, "geographic");
}

TEST(BadInputs, WritingIntoAFileAsDirectoryFails) {
  const auto dir = scratchDir("unwritable");
  const std::string blocker = (dir / "file").string();
  std::ofstream(blocker) << "x";
  Heightmap m;
  m.geometry = localGeometry(3, 3, 1.0);
  m.elevation_m = Grid::Zero(3, 3);
  EXPECT_THROW(writeHeightmap(blocker + "/sub/out.tif", m), TerrainError);
}

}  // namespace
}  // namespace travsim::terrain

namespace travsim::terrain {
namespace {

// Issue 22, item 6: a compound CRS (projected + vertical) was reported as "unknown"; labels and maps
// inherited a vertical unit they do not have.
TEST(RasterCrs, ACompoundCrsNamesItsHorizontalAndVerticalParts) {
  OGRSpatialReference srs;
  ASSERT_EQ(srs.SetFromUserInput("EPSG:25832+7837"), OGRERR_NONE);
  char* wkt = nullptr;
  ASSERT_EQ(srs.exportToWkt(&wkt), OGRERR_NONE);
  const std::string compound = wkt;
  CPLFree(wkt);
  const std::string name = crsName(compound);
  EXPECT_NE(name.find("ETRS89 / UTM zone 32N (EPSG:25832)"), std::string::npos) << name;
  EXPECT_NE(name.find("heights DHHN2016 height (EPSG:7837)"), std::string::npos) << name;
  const std::string horizontal = horizontalCrs(compound);
  OGRSpatialReference h;
  ASSERT_EQ(h.importFromWkt(horizontal.c_str()), OGRERR_NONE);
  EXPECT_FALSE(h.IsCompound());
  EXPECT_TRUE(h.IsProjected());
  EXPECT_EQ(std::string(h.GetAuthorityCode(nullptr)), "25832");
  EXPECT_EQ(horizontalCrs(horizontal), horizontal);  // not compound: unchanged
}

// Found by fuzz_service: 282 bytes of pixel-interleaved TIFF declaring 45,136 bands made GDAL allocate
// 11.8 GB for one block. Refused before reading, naming the cause.
TEST(RasterFuzzFindings, ABlockTooLargeToReadIsRefusedBeforeReading) {
  RasterLoadOptions o;
  o.resolution_m = 0.1;
  try {
    loadRaster(std::string(TEST_DATA_DIR) + "/../fuzz/many_bands_pixel_interleaved.tif", o);
    FAIL() << "loaded";
  } catch (const TerrainError& e) {
    EXPECT_NE(std::string(e.what()).find("45136 bands): not a terrain travsim reads"), std::string::npos) << e.what();
  }
}

TEST(RasterCrs, ATileTooSmallForTheCellsSaysHowToProceed) {
  GridGeometry g = localGeometry(40, 40, 0.5);
  try {
    makeTileGrid(g, 0.65);
    FAIL() << "a 0.65 m tile on 0.5 m cells was accepted";
  } catch (const TerrainError& e) {
    EXPECT_NE(std::string(e.what()).find("--tile-m 1 or larger"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("terrain convert --resolution-m 0.325"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace travsim::terrain
