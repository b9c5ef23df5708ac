#include "gvio/core/config.hpp"

#include <gtest/gtest.h>

namespace gvio {
namespace {

struct Sample {
  int cells = 35;
  double sigma = 1.5;
  bool enabled = true;
  std::string mode = "klt";
  std::string name = "x";
  std::vector<double> range{0.1, 20.0};
};

ConfigSchema bind(Sample* s) {
  ConfigSchema c;
  c.add("frontend.grid.cell_px", &s->cells, "cell size");
  c.add("frontend.sigma", &s->sigma, "sigma");
  c.add("backend.enabled", &s->enabled, "switch");
  c.addChoice("frontend.stereo", &s->mode, {"klt", "dense", "searaft"}, "matcher");
  c.add("name", &s->name, "a name");
  c.add("frontend.depth_range", &s->range, "range");
  return c;
}

TEST(Config, DefaultsComeFromTheStruct) {
  Sample s;
  ConfigSchema c = bind(&s);
  EXPECT_EQ(c.get("frontend.grid.cell_px"), "35");
  EXPECT_EQ(c.get("frontend.sigma"), "1.5");
  EXPECT_EQ(c.get("frontend.depth_range"), "[0.1, 20.0]");
}

TEST(Config, YamlAndOverridesApply) {
  Sample s;
  ConfigSchema c = bind(&s);
  c.loadYamlText("frontend:\n  grid:\n    cell_px: 40\n  stereo: dense\nbackend:\n  enabled: false\n",
                 "test.yaml");
  EXPECT_EQ(s.cells, 40);
  EXPECT_EQ(s.mode, "dense");
  EXPECT_FALSE(s.enabled);
  c.applyOverride("frontend.sigma=2.25");
  c.applyOverride("frontend.depth_range=[0.5, 10]");
  EXPECT_DOUBLE_EQ(s.sigma, 2.25);
  ASSERT_EQ(s.range.size(), 2u);
  EXPECT_DOUBLE_EQ(s.range[1], 10.0);
}

TEST(Config, UnknownKeyIsAnErrorNamingIt) {
  Sample s;
  ConfigSchema c = bind(&s);
  try {
    c.loadYamlText("frontend:\n  grid:\n    cel_px: 40\n", "preset.yaml");
    FAIL();
  } catch (const ConfigError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("frontend.grid.cel_px"), std::string::npos);
    EXPECT_NE(m.find("preset.yaml"), std::string::npos);
  }
  try {
    c.applyOverride("stereo=dense");
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("did you mean: frontend.stereo"), std::string::npos);
  }
}

TEST(Config, BadValuesAreErrors) {
  Sample s;
  ConfigSchema c = bind(&s);
  EXPECT_THROW(c.applyOverride("frontend.grid.cell_px=3.5"), ConfigError);
  EXPECT_THROW(c.applyOverride("frontend.sigma=abc"), ConfigError);
  EXPECT_THROW(c.applyOverride("backend.enabled=maybe"), ConfigError);
  EXPECT_THROW(c.applyOverride("frontend.stereo=sift"), ConfigError);
  EXPECT_THROW(c.applyOverride("noequals"), ConfigError);
  EXPECT_THROW(c.loadYamlText("[1, 2]", "x"), ConfigError);
  EXPECT_EQ(s.cells, 35);
}

TEST(Config, PrintedYamlRoundTrips) {
  Sample s;
  ConfigSchema c = bind(&s);
  c.applyOverride("frontend.sigma=0.125");
  c.applyOverride("name=hello world");
  const std::string yaml = c.toYaml();
  Sample t;
  ConfigSchema d = bind(&t);
  d.loadYamlText(yaml, "printed");
  EXPECT_EQ(c.values(), d.values());
  EXPECT_NE(yaml.find("# cell size"), std::string::npos);
}

}  // namespace
}  // namespace gvio

namespace gvio {
namespace {

std::string errorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

TEST(ConfigRange, ValuesOutsideTheDeclaredRangeAreErrorsNamingKeyValueAndRange) {
  int cell = 35, win = 9;
  double ratio = 0.9, eps = 0.005;
  ConfigSchema c;
  c.add("detector.cell_px", &cell, "cell", Range::between(4, 4096));
  c.add("klt.win_px", &win, "window", Range::between(3, 101));
  c.add("ratio", &ratio, "ratio", Range::between(0, 1));
  c.add("eps_geo", &eps, "threshold", Range::above(0));
  EXPECT_EQ(errorOf([&] { c.applyOverride("detector.cell_px=0"); }),
            "--set: bad value for 'detector.cell_px': 0 is out of range (expected [4, 4096])");
  EXPECT_EQ(errorOf([&] { c.applyOverride("klt.win_px=-3"); }),
            "--set: bad value for 'klt.win_px': -3 is out of range (expected [3, 101])");
  // Too large for an int (and for a long on some platforms): still a range error, no wrap.
  EXPECT_EQ(errorOf([&] { c.applyOverride("klt.win_px=99999999999"); }),
            "--set: bad value for 'klt.win_px': 99999999999 is out of range (expected [3, 101])");
  EXPECT_EQ(errorOf([&] { c.applyOverride("klt.win_px=999999999999999999999999"); }),
            "--set: bad value for 'klt.win_px': 999999999999999999999999 is out of range "
            "(expected [3, 101])");
  EXPECT_EQ(errorOf([&] { c.applyOverride("ratio=5"); }),
            "--set: bad value for 'ratio': 5 is out of range (expected [0, 1])");
  EXPECT_EQ(errorOf([&] { c.applyOverride("eps_geo=0"); }),
            "--set: bad value for 'eps_geo': 0 is out of range (expected > 0)");
  EXPECT_EQ(errorOf([&] { c.loadYamlText("klt:\n  win_px: 100000\n", "p.yaml"); }),
            "p.yaml: bad value for 'klt.win_px': 100000 is out of range (expected [3, 101])");
  // Nothing was changed by the rejected values; the bounds themselves are accepted.
  EXPECT_EQ(cell, 35);
  EXPECT_EQ(win, 9);
  c.applyOverride("klt.win_px=3");
  c.applyOverride("detector.cell_px=4096");
  c.applyOverride("ratio=1");
  c.applyOverride("eps_geo=1e-9");
  EXPECT_EQ(win, 3);
  EXPECT_EQ(cell, 4096);
  EXPECT_DOUBLE_EQ(ratio, 1.0);
  EXPECT_DOUBLE_EQ(eps, 1e-9);
}

TEST(ConfigRange, TextRangeListingAndYamlComment) {
  EXPECT_EQ(Range::between(3, 101).text(), "[3, 101]");
  EXPECT_EQ(Range::atLeast(0).text(), ">= 0");
  EXPECT_EQ(Range::above(0).text(), "> 0");
  EXPECT_EQ(Range::above(0, 1).text(), "(0, 1]");
  EXPECT_FALSE(Range::above(0).contains(0.0));
  EXPECT_TRUE(Range::atLeast(0).contains(0.0));
  int a = 1, b = 2;
  double x = 0.5;
  ConfigSchema c;
  c.add("a", &a, "ranged", Range::atLeast(1));
  c.add("b", &b, "no range");
  c.add("x", &x, "any", Range::any());
  EXPECT_EQ(c.keysWithoutRange(), std::vector<std::string>{"b"});
  EXPECT_EQ(c.range("a"), ">= 1");
  EXPECT_NE(c.toYaml().find("a: 1  # ranged; range >= 1\n"), std::string::npos);
  // An int without a declared range still refuses what an int cannot hold.
  EXPECT_NE(errorOf([&] { c.applyOverride("b=4000000000"); }).find("out of range"),
            std::string::npos);
  // The printed YAML (with the range comments) reads back.
  c.loadYamlText(c.toYaml(), "round trip");
}

TEST(ConfigRange, FolderGivenAsConfigFileIsAnError) {
  ConfigSchema c;
  const std::string dir = ::testing::TempDir();
  const std::string e = errorOf([&] { c.loadYamlFile(dir); });
  EXPECT_NE(e.find("is a folder, not a config file"), std::string::npos) << e;
  EXPECT_EQ(e.rfind(dir, 0), 0u) << e;
}

}  // namespace
}  // namespace gvio
