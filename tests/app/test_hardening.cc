// Files that lie, flags that are NaN or absurd, input errors that must be exit 2: each defect of the
// hardening issue (items 6-10) against the real executable, on a real small campaign, model and maps.
#include "label/label.h"
#include "test_util.h"

#include <gdal_priv.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <chrono>
#include <cstring>
#include <filesystem>
#include <functional>
#include <fstream>
#include <regex>
#include <thread>

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

namespace travsim {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using testing::runTravsim;
using testing::scratchDir;
using testing::slurp;

std::string q(const fs::path& p) { return "'" + p.string() + "'"; }

testing::CommandResult runCommand(const std::string& cmd) {
  testing::CommandResult result;
  FILE* pipe = popen((cmd + " 2>&1").c_str(), "r");
  if (!pipe) return result;
  char buf[4096];
  size_t n;
  while ((n = fread(buf, 1, sizeof buf, pipe)) > 0) result.output.append(buf, n);
  const int status = pclose(pipe);
  result.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  return result;
}

// A 12 m mixed terrain, 80 summit_xl trials, an MLP and its maps: made once for the suite.
class Hardening : public ::testing::Test {
 protected:
  // ctest runs every test in its own process, maybe two at once: the first makes the inputs under a
  // lock, the others reuse them.
  static void SetUpTestSuite() {
    const fs::path base = fs::path(TEST_TMP_DIR) / "hardening_inputs";
    fs::create_directories(base);
    const int lock = ::open((base / "lock").c_str(), O_CREAT | O_RDWR, 0644);
    ::flock(lock, LOCK_EX);
    // Inputs an older build left (other features) are made again.
    std::string stamp;
    for (const std::string& f : label::modelFeatureNames()) stamp += f + ",";
    if (slurp((base / "done").string()) != stamp) {
      auto run = [](const std::string& args) {
        const auto r = runTravsim(args);
        ASSERT_EQ(r.exit_code, 0) << args << "\n" << r.output;
      };
      fs::remove_all(base / "c");
      run("terrain generate --kind mixed --size-m 12,12 --seed 1 -o " + q(base / "t.tif"));
      run("campaign --robot summit_xl --terrain " + q(base / "t.tif") + " --trials 80 --threads 2 --seed 1 -o " + q(base / "c"));
      run("train --data " + q(base / "c") + " --repeats 2 -o " + q(base / "model.json"));
      run("map --model " + q(base / "model.json") + " --terrain " + q(base / "t.tif") + " -o " + q(base / "maps.tif"));
      std::ofstream(base / "done") << stamp;
    }
    ::flock(lock, LOCK_UN);
    ::close(lock);
    inputs_ = new fs::path(base);
  }
  static void TearDownTestSuite() { delete inputs_; }

  void SetUp() override { out_ = scratchDir(std::string("hardening_") + ::testing::UnitTest::GetInstance()->current_test_info()->name()); }

  /// The shared inputs: t.tif, c/ (the campaign), model.json, maps.tif.
  static fs::path input(const std::string& name) { return *inputs_ / name; }
  /// This test's own files.
  fs::path path(const std::string& name) const { return out_ / name; }

  // Exit 2 within `limit_s`, and a message holding `fragment`.
  static void expectBadInput(const std::string& args, const std::string& fragment, double limit_s = 60) {
    // `timeout` bounds the test: a hang (the defect of several items) is exit 124, not a stuck suite.
    const auto r = runCommand("timeout " + std::to_string(static_cast<int>(limit_s)) + " '" TRAVSIM_EXE "' " + args);
    EXPECT_EQ(r.exit_code, 2) << args << "\n" << r.output;
    EXPECT_NE(r.output.find(fragment), std::string::npos) << args << "\n" << r.output;
    EXPECT_EQ(r.output.find("failed:"), std::string::npos) << "an internal failure, not an input error: " << r.output;
  }

  // A copy of maps.tif with band 1, tile (2, 2) set to `value`, or the pixel size scaled by `resample`.
  fs::path corruptMaps(const std::string& name, float value, double resample = 1) const {
    const fs::path out = path(name);
    fs::copy_file(input("maps.tif"), out, fs::copy_options::overwrite_existing);
    GDALAllRegister();
    auto* ds = static_cast<GDALDataset*>(GDALOpen(out.c_str(), GA_Update));
    EXPECT_NE(ds, nullptr);
    if (resample != 1) {
      double gt[6];
      ds->GetGeoTransform(gt);
      gt[1] *= resample, gt[5] *= resample;
      ds->SetGeoTransform(gt);
    } else {
      EXPECT_EQ(ds->GetRasterBand(1)->RasterIO(GF_Write, 2, 2, 1, 1, &value, 1, 1, GDT_Float32, 0, 0, nullptr), CE_None);
    }
    GDALClose(ds);
    return out;
  }

  fs::path editedModel(const std::string& name, const std::function<void(json&)>& edit) const {
    json m = json::parse(slurp(input("model.json")));
    edit(m);
    std::ofstream(path(name)) << m.dump();
    return path(name);
  }

  static fs::path* inputs_;
  fs::path out_;
};
fs::path* Hardening::inputs_ = nullptr;

// Item 6: maps with P > 1 sent Dijkstra/A* into unbounded allocation and RRT* into a segfault; values in
// (1, 1.65] were reported as P 7.59; a resampled file planned another path with exit 0.
TEST_F(Hardening, MapsThatLieAreRefusedByEveryReader) {
  const std::string route = " --from 3,3 --to 9,9 -o " + q(path("p.geojson"));
  for (const float bad : {2.0f, 1.3f, -0.5f}) {
    const fs::path maps = corruptMaps("bad.tif", bad);
    for (const char* planner : {"dijkstra", "astar", "rrtstar"})
      expectBadInput(std::string("plan --planner ") + planner + " --time-s 0.2 --maps " + q(maps) + route,
                     "band N, tile row 2 col 2: P(success)", 30);
  }
  const fs::path resampled = corruptMaps("resampled.tif", 0, 0.5);
  expectBadInput("plan --maps " + q(resampled) + route, "differs from the tile size");
  expectBadInput("render maps " + q(resampled) + " -o " + q(path("m.png")), "differs from the tile size");
  // The file travsim wrote is still good.
  const auto ok = runTravsim("plan --maps " + q(input("maps.tif")) + " --min-p 0 " + route);
  EXPECT_TRUE(ok.exit_code == 0 || ok.exit_code == 3) << ok.output;
}

// Item 7: a model whose normalisation yields non-finite inputs made evaluate spin and map write a
// constant map.
TEST_F(Hardening, ModelsWithImpossibleNumbersAreRefusedOnLoad) {
  const fs::path zero = editedModel("zero_scale.json", [](json& m) {
    for (auto& s : m["normalisation"]["scale"]) s = 0.0;
  });
  const fs::path huge = editedModel("huge_mean.json", [](json& m) { m["normalisation"]["mean"][0] = 1e300; });
  const fs::path bad_layers = editedModel("bad_layers.json", [](json& m) {
    m["opencv_model"] = std::regex_replace(m["opencv_model"].get<std::string>(), std::regex("layer_sizes: \\[[^\\]]*\\]"),
                                           "layer_sizes: [ 3, 4, 1 ]");
  });
  for (const auto& [model, fragment] : {std::pair{zero, "scale 0"}, std::pair{huge, "mean 1"}}) {
    expectBadInput("evaluate --model " + q(model) + " --data " + q(input("c")), fragment, 30);
    expectBadInput("map --model " + q(model) + " --terrain " + q(input("t.tif")) + " -o " + q(path("x.tif")), fragment, 30);
  }
  expectBadInput("evaluate --model " + q(bad_layers) + " --data " + q(input("c")), "does not match its checksum", 30);
  // Found by fuzz_model: a tree whose stored splits were changed crashed OpenCV's predict (SEGV).
  expectBadInput("evaluate --model '" + std::string(TEST_DATA_DIR) + "/../fuzz/model_tree_bad_split.json' --data " + q(input("c")),
                 "no checksum of its OpenCV model", 30);
  // Found by fuzz_model: a float where an integer belongs was cast (undefined behaviour for 4e71).
  const fs::path float_hidden = editedModel("float_hidden.json", [](json& m) { m["parameters"]["hidden"] = 4.02222e71; });
  expectBadInput("evaluate --model " + q(float_hidden) + " --data " + q(input("c")), "'hidden' must be a whole number", 30);
  // The fuzzer's own input, kept as a regression file.
  expectBadInput("evaluate --model '" + std::string(TEST_DATA_DIR) + "/../fuzz/model_float_hidden.json' --data " + q(input("c")),
                 "must be a whole number", 30);
  std::ofstream(path("config.json")) << R"({"trials": 1e300})";
  expectBadInput("pipeline --config " + q(path("config.json")) + " -o " + q(path("p")), "field 'trials' has the wrong type: expected a whole number");
}

// Item 8: NaN and absurd flags ran to exit 0 (every trial sim_error), ran for minutes, saturated, or
// wrote rasters travsim then refused.
TEST_F(Hardening, NumericFlagsAreFiniteAndInRange) {
  const std::string campaign = "campaign --robot summit_xl --terrain " + q(input("t.tif")) + " --trials 3 -o " + q(path("x"));
  expectBadInput(campaign + " --jitter-deg nan", "--jitter-deg: 'nan' is not a finite number");
  expectBadInput(campaign + " --timestep-s 10", "--timestep-s must be in");
  expectBadInput(campaign + " --jitter-m 1000", "--jitter-m must be in");
  expectBadInput(campaign + " --seed -1", "--seed: '-1' is not a non-negative whole number");
  expectBadInput(campaign + " --seed 123456789012345678901", "is too large");
  expectBadInput(campaign + " --tile-m inf", "not a finite number");
  expectBadInput("terrain features " + q(input("t.tif")) + " --footprint-m 1000,1000 -o " + q(path("f.csv")),
                 "--footprint-m: each side must be in (0, 20] m", 10);
  expectBadInput("settle --robot summit_xl --terrain " + q(input("t.tif")) + " --stride-m 0 --output " + q(path("s.tif")),
                 "--stride-m", 10);
  expectBadInput("terrain generate --kind flat --size-m 10,10 --resolution-m 5 -o " + q(path("r5.tif")),
                 "at least 3 x 3 cells");
  expectBadInput("terrain convert " + q(input("t.tif")) + " " + q(path("r6.tif")) + " --resolution-m 1e6",
                 "at least 3 x 3 cells");
  EXPECT_FALSE(fs::exists(path("r5.tif")));
  EXPECT_FALSE(fs::exists(path("r6.tif")));
  EXPECT_FALSE(fs::exists(path("x") / "trials.sqlite"));
}

// Item 9: exit 1 (or a raw OpenCV error) where the user's input is at fault.
TEST_F(Hardening, InputFaultsAreExitTwoWithAMessage) {
  expectBadInput("train --data " + q(input("c")) + " --hidden 1 -o " + q(path("h.json")), "--hidden");
  expectBadInput("render scene --robot summit_xl --terrain " + q(input("t.tif")) + " --width 0 -o " + q(path("a.png")),
                 "--width");
  expectBadInput("trial --robot summit_xl --terrain " + q(input("t.tif")) + " --tile 3,3 --dir N --height-offset-m nan",
                 "not a finite number");
  // Maps belong to the terrain they were made on: validating them on two is a mistake, not a pool.
  expectBadInput("validate --maps " + q(input("maps.tif")) + " --terrain " + q(input("t.tif")) + " " + q(input("t.tif")) +
                     " -o " + q(path("v")),
                 "--maps belong to one terrain");
  expectBadInput("validate --maps " + q(input("maps.tif")) + " --terrain " + q(input("t.tif")) + " --trial-repeats -1 -o " +
                     q(path("v")),
                 "--trial-repeats");
  // A robot whose MJCF lost its free joint, and one with an include that is not there.
  const std::string models = std::string(TRAVSIM_SOURCE_DIR) + "/models/summit_xl";
  for (const auto& [name, from, to, fragment] :
       {std::tuple{"nofree", "<freejoint name=\"root\"/>", "", "no free joint"},
        std::tuple{"badinclude", "<worldbody>", "<include file=\"missing.xml\"/><worldbody>", "MJCF does not compile"}}) {
    const fs::path robot = path(name);
    fs::remove_all(robot);
    fs::copy(models, robot, fs::copy_options::recursive);
    std::string xml = slurp(robot / "summit_xl.xml");
    ASSERT_NE(xml.find(from), std::string::npos);
    xml.replace(xml.find(from), std::strlen(from), to);
    std::ofstream(robot / "summit_xl.xml") << xml;
    expectBadInput("trial --robot " + q(robot) + " --terrain " + q(input("t.tif")) + " --tile 3,3 --dir N", fragment);
  }
}

// Item 10: messages that point the wrong way.
TEST_F(Hardening, MessagesNameTheRightFlagAndValue) {
  // A PNG (no geotransform) names the flag that exists.
  const fs::path png = path("h.png");
  {
    GDALAllRegister();
    GDALDataset* mem = GetGDALDriverManager()->GetDriverByName("MEM")->Create("", 20, 20, 1, GDT_UInt16, nullptr);
    std::vector<std::uint16_t> v(400, 500);
    ASSERT_EQ(mem->GetRasterBand(1)->RasterIO(GF_Write, 0, 0, 20, 20, v.data(), 20, 20, GDT_UInt16, 0, 0, nullptr), CE_None);
    GDALClose(GetGDALDriverManager()->GetDriverByName("PNG")->CreateCopy(png.c_str(), mem, FALSE, nullptr, nullptr, nullptr));
    GDALClose(mem);
  }
  expectBadInput("terrain info " + q(png) + " --height-scale 0.001", "--input-resolution-m");
  // The option is blamed, not a valid raw height.
  expectBadInput("terrain info " + q(input("t.tif")) + " --height-scale 1e30", "height scale 1e+30");
  expectBadInput("terrain info " + q(input("t.tif")) + " --height-offset-m 1e9", "height offset 1e+09 m");
  // A huge tile index is not printed wrapped to -2147483648.
  const auto wrapped = runTravsim("trial --robot summit_xl --terrain " + q(input("t.tif")) + " --tile 99999999999,3 --dir N");
  EXPECT_EQ(wrapped.exit_code, 2) << wrapped.output;
  EXPECT_EQ(wrapped.output.find("-2147483648"), std::string::npos) << wrapped.output;
  // Two whole campaigns are not "shard 1/1 given twice".
  expectBadInput("merge " + q(input("c")) + " " + q(input("c")) + " -o " + q(path("merged")), "both hold the whole campaign");
}

// Item 10: two concurrent --resume runs on one directory: the second died with a raw "UNIQUE constraint
// failed"; now it is refused, naming the holder, and the first finishes exactly its plan.
TEST_F(Hardening, ASecondRunOnABusyCampaignDirectoryIsRefused) {
  const fs::path c = path("busy");
  const std::string args = "campaign --robot summit_xl --terrain " + q(input("t.tif")) + " --trials 150 --seed 4 -o " + q(c);
  std::thread first([&] {
    const auto r = runTravsim(args);
    EXPECT_EQ(r.exit_code, 0) << r.output;
  });
  // Wait until the first run holds the lock (its store exists), then start the second.
  for (int i = 0; i < 200 && !fs::exists(c / "trials.sqlite"); ++i) std::this_thread::sleep_for(std::chrono::milliseconds(25));
  const auto second = runTravsim(args + " --resume");
  first.join();
  if (second.exit_code == 0) {
    GTEST_SKIP() << "the first run finished before the second started; nothing raced";
  }
  EXPECT_EQ(second.exit_code, 2) << second.output;
  EXPECT_NE(second.output.find("is in use by another travsim run (pid"), std::string::npos) << second.output;
  const auto resumed = runTravsim(args + " --resume");
  EXPECT_EQ(resumed.exit_code, 0) << resumed.output;
  EXPECT_EQ(label::loadDataset(c.string()).x.size(), 150u);
}


// Issue 22, item 6: map warns when the terrain's cells differ from the ones the model was trained on.
using RealTerrainMessages = Hardening;
TEST_F(RealTerrainMessages, MapWarnsWhenTheCellSizeDiffersFromTraining) {
  EXPECT_DOUBLE_EQ(json::parse(slurp(input("model.json")))["data"].value("terrain_resolution_m", 0.0), 0.05);
  const auto same = runTravsim("map --model " + q(input("model.json")) + " --terrain " + q(input("t.tif")) + " -o " +
                               q(path("same.tif")));
  ASSERT_EQ(same.exit_code, 0) << same.output;
  EXPECT_EQ(same.output.find("warning"), std::string::npos) << same.output;
  const auto coarse = runTravsim("terrain convert " + q(input("t.tif")) + " " + q(path("t10.tif")) + " --resolution-m 0.1");
  ASSERT_EQ(coarse.exit_code, 0) << coarse.output;
  EXPECT_NE(coarse.output.find("120 x 120 cells (width x height) at 0.1 m"), std::string::npos) << coarse.output;
  const auto other = runTravsim("map --model " + q(input("model.json")) + " --terrain " + q(path("t10.tif")) + " -o " +
                                q(path("other.tif")));
  ASSERT_EQ(other.exit_code, 0) << other.output;
  EXPECT_NE(other.output.find("map: warning: the model was trained on a terrain of 0.05 m cells, this one has 0.1 m"),
            std::string::npos)
      << other.output;
}

}  // namespace
}  // namespace travsim
