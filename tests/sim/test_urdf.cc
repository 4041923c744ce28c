// URDF import: a skid-steer robot with COLLADA meshes behind package:// paths becomes a model
// directory that drives and runs campaigns; bad URDFs get clear errors (exit 2).
#include "sim/sim.h"
#include "sim/urdf_import.h"
#include "test_util.h"

#include <gtest/gtest.h>

#include <cstring>
#include <fstream>
#include <regex>
#include <set>

namespace travsim::sim {
namespace {

namespace fs = std::filesystem;

const fs::path kDemoBot = fs::path(__FILE__).parent_path().parent_path() / "data" / "demo_bot";
const std::string kUrdf = (kDemoBot / "urdf" / "demo_bot.urdf").string();

TEST(UrdfImport, TheDemoBotImportsWithUniqueMeshesDrivesAndHoldsItsMass) {
  const fs::path out = testing::scratchDir("urdf_demo_bot") / "demo_bot";
  UrdfImportOptions o;
  o.package_roots["demo_bot"] = kDemoBot.string();
  const UrdfImportReport r = importUrdf(kUrdf, out.string(), o);
  EXPECT_EQ(r.name, "demo_bot");
  EXPECT_EQ(r.links, 6);
  ASSERT_EQ(r.wheels.size(), 4u);
  int left = 0;
  for (const auto& w : r.wheels) {
    EXPECT_NEAR(w.radius_m, 0.08, 0.002) << w.joint;
    EXPECT_TRUE(w.driven);
    left += w.left;
  }
  EXPECT_EQ(left, 2);
  // Two body meshes share the stem "body" and four wheels one file: every STL is its own file.
  std::set<std::string> stems;
  for (const auto& e : fs::directory_iterator(out / "meshes")) stems.insert(e.path().stem().string());
  EXPECT_EQ(stems.size(), 10u);
  EXPECT_EQ(r.meshes, 10);

  const RobotSpec spec = loadRobot(out.string());
  EXPECT_EQ(spec.left_actuators.size(), 2u);
  EXPECT_NEAR(spec.mass_kg, 10.4, 0.01);  // 8 + 0.4 + 4 x 0.5 from the URDF's inertials
  EXPECT_NEAR(spec.spawn_height_m, 0.11, 0.005);  // wheel centres 0.03 m below the base, r 0.08
  EXPECT_NEAR(spec.track_width_m, 0.38, 1e-6);

  const ImportCheck c = checkImportedRobot(out.string());
  EXPECT_TRUE(c.settled);
  EXPECT_TRUE(c.drove) << c.detail;
  EXPECT_NEAR(c.base_height_m, 0.11, 0.02);
}

TEST(UrdfImport, TheImportedRobotRunsACampaignLikeABuiltInOne) {
  const fs::path dir = testing::scratchDir("urdf_campaign");
  // No --package-root: the URDF sits in demo_bot/urdf/, so the package folder is found above it.
  auto r = testing::runTravsim("import-urdf '" + kUrdf + "' -o '" + (dir / "bot").string() + "'");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("check: settled yes"), std::string::npos) << r.output;
  r = testing::runTravsim("terrain generate --kind rough --size-m 4,4 --seed 2 -o '" + (dir / "t.tif").string() + "'");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  r = testing::runTravsim("campaign --robot '" + (dir / "bot").string() + "' --terrain '" + (dir / "t.tif").string() +
                          "' --trials 8 --threads 2 -o '" + (dir / "c").string() + "'");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const std::string csv = testing::slurp(dir / "c" / "trials.csv");
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 9);
  EXPECT_NE(csv.find(",demo_bot,"), std::string::npos);
  EXPECT_NE(csv.find(",success,"), std::string::npos) << csv;
}

// A copy of the demo URDF with one substitution, next to the real meshes.
std::string variant(const fs::path& dir, const std::string& name, const std::string& from, const std::string& to) {
  std::string text = testing::slurp(kUrdf);
  text = std::regex_replace(text, std::regex(from), to);
  const fs::path p = dir / name;
  std::ofstream(p) << text;
  return p.string();
}

TEST(UrdfImport, BadUrdfsGetClearErrors) {
  const fs::path dir = testing::scratchDir("urdf_bad");
  const std::string roots = " --package-root demo_bot='" + kDemoBot.string() + "' -o '" + (dir / "out").string() + "'";
  auto expect = [&](const std::string& urdf, const std::string& text) {
    const auto r = testing::runTravsim("import-urdf '" + urdf + "'" + roots);
    EXPECT_EQ(r.exit_code, 2) << r.output;
    EXPECT_NE(r.output.find(text), std::string::npos) << r.output;
  };
  expect(variant(dir, "bot.urdf.xacro", "<robot name", "<robot xmlns:xacro=\"http://www.ros.org/wiki/xacro\" name"),
         "xacro file; expand it first");
  expect(variant(dir, "missing.urdf", "meshes/wheel.dae", "meshes/tyre.dae"), "mesh package://demo_bot/meshes/tyre.dae not found");
  expect(variant(dir, "floating.urdf", "name=\"mast_joint\" type=\"fixed\"", "name=\"mast_joint\" type=\"floating\""),
         "joint 'mast_joint' is floating");
  expect(variant(dir, "nowheels.urdf", "type=\"continuous\"", "type=\"fixed\""), "no wheels");
  expect(variant(dir, "nowheels2.urdf", "type=\"continuous\"", "type=\"fixed\""), "wheel_fl_joint (fixed)");
  expect((dir / "absent.urdf").string(), "no such file");
  std::ofstream(dir / "garbage.urdf") << "<robot name=\"x\"><link name=\"a\"><inertial>";
  expect((dir / "garbage.urdf").string(), "not a valid URDF");
  expect(variant(dir, "nopkg.urdf", "package://demo_bot/", "package://other_pkg/"), "--package-root other_pkg=DIR");
}


// Issue 22, item 1: a COLLADA mesh with <lines> beside its <triangles> was written as an STL whose
// header counted the lines too, and the MJCF did not compile.
TEST(UrdfImportDefects, ColladaLinePrimitivesNeverReachTheStl) {
  const fs::path dir = testing::scratchDir("urdf_lines");
  fs::copy(kDemoBot, dir / "demo_bot", fs::copy_options::recursive);
  const fs::path dae = dir / "demo_bot" / "meshes" / "wheel.dae";
  std::string text = testing::slurp(dae);
  const std::string lines = "<lines count=\"22\"><input semantic=\"VERTEX\" source=\"#mesh-vertices\" offset=\"0\"/><p>";
  std::string p;
  for (int i = 0; i < 22; ++i) p += std::to_string(i) + " " + std::to_string(i + 1) + " ";
  const auto at = text.find("</triangles>") + std::string("</triangles>").size();
  text.insert(at, lines + p + "</p></lines>");
  std::ofstream(dae) << text;
  const std::string urdf = (dir / "demo_bot" / "urdf" / "demo_bot.urdf").string();
  const fs::path out = dir / "out";
  const auto r = testing::runTravsim("import-urdf '" + urdf + "' -o '" + out.string() + "'");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  for (const auto& e : fs::directory_iterator(out / "meshes")) {
    const std::string stl = testing::slurp(e.path());
    ASSERT_GE(stl.size(), 84u);
    std::uint32_t n = 0;
    std::memcpy(&n, stl.data() + 80, 4);
    EXPECT_EQ(stl.size(), 84 + 50ull * n) << e.path();  // header count = triangles written
  }
}

// A mesh of lines only has nothing to collide with: refused naming it, and no half-written folder.
TEST(UrdfImportDefects, AMeshWithoutTrianglesIsRefusedAndLeavesNoFolder) {
  const fs::path dir = testing::scratchDir("urdf_only_lines");
  fs::copy(kDemoBot, dir / "demo_bot", fs::copy_options::recursive);
  const fs::path dae = dir / "demo_bot" / "meshes" / "wheel.dae";
  std::string text = testing::slurp(dae);
  text = std::regex_replace(text, std::regex("<triangles count=\"96\">"), "<lines count=\"144\">");
  text = std::regex_replace(text, std::regex("</triangles>"), "</lines>");
  std::ofstream(dae) << text;
  const fs::path out = dir / "out";
  const auto r = testing::runTravsim("import-urdf '" + (dir / "demo_bot" / "urdf" / "demo_bot.urdf").string() + "' -o '" +
                                     out.string() + "'");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("wheel.dae has no triangles"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(out));
}

// Item 2: an expanded URDF that keeps a commented-out macro call is not a xacro file.
TEST(UrdfImportDefects, XacroInsideCommentsIsNotXacro) {
  const fs::path dir = testing::scratchDir("urdf_xacro_comment");
  const std::string urdf = variant(dir, "expanded.urdf", "<link name=\"mast\">",
                                   "<!-- <xacro:sensor_mast parent=\"base_link\"/> -->\n  <link name=\"mast\">");
  UrdfImportOptions o;
  o.package_roots["demo_bot"] = kDemoBot.string();
  EXPECT_NO_THROW(importUrdf(urdf, (dir / "out").string(), o));
  // A real macro call outside comments still is.
  const std::string xacro = variant(dir, "macro.urdf", "<link name=\"mast\">", "<xacro:sensor_mast parent=\"base_link\"/>\n  <link name=\"mast\">");
  EXPECT_THROW(importUrdf(xacro, (dir / "out2").string(), o), UrdfImportError);
}

// Item 3: a link without <inertial> is massless in URDF; it was given its collision box's volume at
// 1000 kg/m^3 (a 56.6 kg robot came out at 175.8 kg).
TEST(UrdfImportDefects, LinksWithoutInertialAreMassless) {
  const fs::path dir = testing::scratchDir("urdf_massless");
  // The mast loses its inertial and gains a large collision box (0.4 x 0.4 x 1 m: 160 kg at 1000 kg/m^3).
  const std::string urdf = variant(
      dir, "massless.urdf",
      "<inertial><origin xyz=\"0 0 0.05\"/><mass value=\"0.4\"/><inertia ixx=\"0.001\" iyy=\"0.001\" izz=\"0.0005\" ixy=\"0\" ixz=\"0\" iyz=\"0\"/></inertial>",
      "<collision><origin xyz=\"0 0 0.6\"/><geometry><box size=\"0.4 0.4 1.0\"/></geometry></collision>");
  UrdfImportOptions o;
  o.package_roots["demo_bot"] = kDemoBot.string();
  const UrdfImportReport r = importUrdf(urdf, (dir / "out").string(), o);
  EXPECT_NEAR(r.mass_kg, 10.0, 0.01);  // 8 + 4 x 0.5, plus MuJoCo's 1 g bound on the massless mast
  bool noted = false;
  for (const std::string& n : r.notes) noted |= n.find("link 'mast' has no inertial: massless") != std::string::npos;
  EXPECT_TRUE(noted);
}


// Item 4: the URDF's <limit effort velocity> sets the wheel servos; the check run prints a mini-envelope.
TEST(UrdfImportDefects, WheelLimitsComeFromTheUrdfAndTheCheckMeasuresAMiniEnvelope) {
  const fs::path dir = testing::scratchDir("urdf_limits");
  std::string text = testing::slurp(kUrdf);
  text = std::regex_replace(text, std::regex("(<joint name=\"wheel_[a-z]+_joint\" type=\"continuous\">)"),
                            "$1<limit effort=\"3\" velocity=\"5\"/>");
  const fs::path urdf = dir / "limits.urdf";
  std::ofstream(urdf) << text;
  const auto r = testing::runTravsim("import-urdf '" + urdf.string() + "' --package-root demo_bot='" + kDemoBot.string() +
                                     "' -o '" + (dir / "out").string() + "'");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("torque limit 3 N m (the URDF's effort limit), speed limit 5 rad/s (the URDF's velocity limit)"),
            std::string::npos)
      << r.output;
  const std::string xml = testing::slurp(dir / "out" / "demo_bot.xml");
  EXPECT_NE(xml.find("ctrlrange=\"-5 5\" forcelimited=\"true\" forcerange=\"-3 3\""), std::string::npos) << xml;
  EXPECT_NE(r.output.find("mini-envelope: flat speed"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("10 deg ramp climbed"), std::string::npos) << r.output;
  // Without limits: the traction rule, said so.
  UrdfImportOptions o;
  o.package_roots["demo_bot"] = kDemoBot.string();
  const UrdfImportReport plain = importUrdf(kUrdf, (dir / "plain").string(), o);
  bool traction = false;
  for (const std::string& n : plain.notes) traction |= n.find("2 x the traction limit") != std::string::npos;
  EXPECT_TRUE(traction);
  const ImportCheck c = checkImportedRobot((dir / "plain").string());
  EXPECT_GT(c.flat_speed_mps, 0.3);  // nominal 0.5 m/s
  EXPECT_GT(c.turn_rate_radps, 0.3);
  EXPECT_TRUE(c.ramp10_passed) << c.ramp10_detail;
}

}  // namespace
}  // namespace travsim::sim
