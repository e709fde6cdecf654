#include "batchirl/core/settings.h"

#include <gtest/gtest.h>

#include <cmath>

namespace batchirl::settings_test {

enum class Mode { kFast, kExact };
BATCHIRL_ENUM(Mode, {Mode::kFast, "fast"}, {Mode::kExact, "exact"})

struct Inner {
  double lr = 3e-4;
  int batch = 64;
};
BATCHIRL_SETTINGS(Inner, lr, batch)

struct Outer {
  uint64_t seed = 7;
  Mode mode = Mode::kExact;
  std::vector<int> hidden{128, 128};
  double target = std::numeric_limits<double>::quiet_NaN();
  bool flag = false;
  Inner inner;
  int not_serialized = 5;
};
void validate(const Outer& o) { require(o.seed != 13, "seed: 13 is unlucky"); }
BATCHIRL_SETTINGS(Outer, seed, mode, hidden, target, flag, inner)

std::string error_of(const nlohmann::json& j, const std::string& where = "f.toml") {
  try {
    settings_from_json<Outer>(j, where);
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

TEST(Settings, RoundTripAndDefaults) {
  Outer o;
  o.seed = 99;
  o.mode = Mode::kFast;
  o.hidden = {3};
  o.target = 1.5;
  o.inner.batch = 8;
  nlohmann::json j = settings_to_json(o);
  EXPECT_EQ(j["mode"], "fast");
  EXPECT_FALSE(j.contains("not_serialized"));
  Outer back = settings_from_json<Outer>(j, "x");
  EXPECT_EQ(back.seed, 99u);
  EXPECT_EQ(back.mode, Mode::kFast);
  EXPECT_EQ(back.hidden, std::vector<int>{3});
  EXPECT_EQ(back.target, 1.5);
  EXPECT_EQ(back.inner.batch, 8);
  EXPECT_EQ(back.inner.lr, 3e-4);
  // Missing keys keep the defaults, also inside a nested table given in part.
  Outer d = settings_from_json<Outer>(nlohmann::json{{"inner", {{"batch", 2}}}}, "x");
  EXPECT_EQ(d.seed, 7u);
  EXPECT_EQ(d.inner.batch, 2);
  EXPECT_EQ(d.inner.lr, 3e-4);
  // NaN is written as null and read back as NaN.
  const nlohmann::json written = nlohmann::json::parse(settings_to_json(Outer{}).dump());
  EXPECT_TRUE(written["target"].is_null());
  EXPECT_TRUE(std::isnan(settings_from_json<Outer>(written, "x").target));
  // A base other than the defaults.
  Outer base;
  base.seed = 1;
  EXPECT_EQ(settings_from_json<Outer>(nlohmann::json::object(), "x", base).seed, 1u);
}

TEST(Settings, ErrorsNameThePath) {
  EXPECT_EQ(error_of({{"sede", 1}}), "f.toml: unknown key 'sede'");
  EXPECT_EQ(error_of({{"inner", {{"btch", 1}}}}), "f.toml: inner: unknown key 'btch'");
  EXPECT_EQ(error_of({{"inner", {{"lr", "x"}}}}), "f.toml: inner.lr: wrong type (\"x\")");
  EXPECT_EQ(error_of({{"inner", {{"batch", 1.5}}}}),
            "f.toml: inner.batch: wrong type (1.5), expected an integer");
  EXPECT_EQ(error_of({{"seed", -1}}), "f.toml: seed: must be >= 0, got -1");
  EXPECT_EQ(error_of({{"mode", "slow"}}),
            "f.toml: mode: unknown value 'slow' (expected fast or exact)");
  EXPECT_EQ(error_of({{"inner", 3}}), "f.toml: inner: must be a table, got 3");
  EXPECT_EQ(error_of({{"hidden", {1, "a"}}}),
            "f.toml: hidden[1]: wrong type (\"a\"), expected an integer");
  EXPECT_EQ(error_of({{"hidden", {16.7}}}),
            "f.toml: hidden[0]: wrong type (16.7), expected an integer");
  EXPECT_EQ(error_of({{"hidden", 3}}), "f.toml: hidden: wrong type (3), expected a list");
  EXPECT_EQ(error_of({{"inner", {{"batch", 4294967360LL}}}}),
            "f.toml: inner.batch: 4294967360 is out of range (-2147483648 to 2147483647)");
  EXPECT_EQ(error_of({{"seed", 13}}), "f.toml: seed: 13 is unlucky");
  EXPECT_EQ(error_of({{"inner", {{"lr", 1}}}}, "grid.toml: irl"), "");
  EXPECT_EQ(error_of({{"inner", {{"lr", "x"}}}}, "grid.toml: irl"),
            "grid.toml: irl.inner.lr: wrong type (\"x\")");
}

TEST(Settings, EnumHelpers) {
  EXPECT_EQ(enum_name(Mode::kFast), "fast");
  EXPECT_EQ(parse_enum<Mode>("exact", "mode"), Mode::kExact);
  EXPECT_THROW(parse_enum<Mode>("no", "mode"), Error);
}

}  // namespace batchirl::settings_test
