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
