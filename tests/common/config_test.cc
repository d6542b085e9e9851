#include "common/config.h"

#include <gtest/gtest.h>

namespace surgym::common {
namespace {

struct Demo {
  int steps = 10;
  double scale = 0.5;
  bool lens = true;
  std::string colon = "C0";
  std::string path = "";
  static const ConfigSchema<Demo>& schema() {
    static const auto s = ConfigSchema<Demo>("Demo-v0")
                              .integer("steps", &Demo::steps, 1, 100, "episode length")
                              .real("scale", &Demo::scale, 0, 1, "a scale")
                              .boolean("lens", &Demo::lens, "lens effects")
                              .choice("colon", &Demo::colon, {"C0", "C1"}, "colon preset")
                              .text("path", &Demo::path, "a file path", "model file");
    return s;
  }
};

std::string error_of(const KeyValues& args) {
  try {
    Demo::schema().parse(args);
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

TEST(ConfigTest, DefaultsAndOverrides) {
  const Demo d = Demo::schema().parse({});
  EXPECT_EQ(d.steps, 10);
  const Demo e = Demo::schema().parse(
      {{"steps", "20"}, {"scale", "0.25"}, {"lens", "false"}, {"colon", "C1"}, {"path", "a.xml"}});
  EXPECT_EQ(e.steps, 20);
  EXPECT_EQ(e.scale, 0.25);
  EXPECT_FALSE(e.lens);
  EXPECT_EQ(e.colon, "C1");
  EXPECT_EQ(e.path, "a.xml");
}

TEST(ConfigTest, UnknownKeyListsTheKnownOnes) {
  EXPECT_EQ(error_of({{"stesp", "3"}}),
            "Demo-v0: unknown argument 'stesp'; known arguments: steps, scale, lens, colon, path");
}

TEST(ConfigTest, BadValuesNameKeyAndAllowedValues) {
  EXPECT_EQ(error_of({{"steps", "0"}}),
            "Demo-v0: bad value '0' for 'steps': expected integer in [1, 100]");
  EXPECT_EQ(error_of({{"steps", "5x"}}),
            "Demo-v0: bad value '5x' for 'steps': expected integer in [1, 100]");
  EXPECT_EQ(error_of({{"scale", "nan"}}),
            "Demo-v0: bad value 'nan' for 'scale': expected number in [0, 1]");
  EXPECT_NE(error_of({{"scale", "inf"}}), "");
  EXPECT_NE(error_of({{"scale", "1e400"}}), "");
  EXPECT_NE(error_of({{"steps", " 5"}}), "");
  EXPECT_NE(error_of({{"steps", "99999999999"}}), "");
  EXPECT_NE(error_of({{"steps", ""}}), "");
  EXPECT_EQ(error_of({{"lens", "yes"}}),
            "Demo-v0: bad value 'yes' for 'lens': expected true or false");
  EXPECT_EQ(error_of({{"colon", "C9"}}),
            "Demo-v0: bad value 'C9' for 'colon': expected one of: C0, C1");
}

TEST(ConfigTest, DescribeAndRoundTrip) {
  const auto fields = Demo::schema().describe();
  ASSERT_EQ(fields.size(), 5u);
  EXPECT_EQ(fields[1].name, "scale");
  EXPECT_EQ(fields[1].default_value, "0.5");
  EXPECT_EQ(fields[1].doc, "a scale");
  Demo d;
  d.steps = 42;
  const Demo back = Demo::schema().parse(Demo::schema().to_key_values(d));
  EXPECT_EQ(back.steps, 42);
}

TEST(ConfigTest, SplitKeyValue) {
  EXPECT_EQ(split_key_value("colon=C2"), std::make_pair(std::string("colon"), std::string("C2")));
  EXPECT_EQ(split_key_value("a=b=c").second, "b=c");
  EXPECT_THROW(split_key_value("colon"), ConfigError);
  EXPECT_THROW(split_key_value("=C2"), ConfigError);
}

}  // namespace
}  // namespace surgym::common
