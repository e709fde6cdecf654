#include "batchirl/core/toml_json.h"

#include <gtest/gtest.h>

#include <cmath>

#include "batchirl/core/error.h"

namespace batchirl {
namespace {

TEST(TomlJsonTest, RoundTripsNestedTablesAndSpecialFloats) {
  nlohmann::json j = {{"method", "tril+dsfn"},
                      {"seed", 3},
                      {"tril", {{"hidden", {128, 128}}, {"lambda", 1.4}, {"adam", {{"lr", 3e-4}}}}},
                      {"dqn", {{"target_return", std::nan("")}, {"quiet", true}, {"gamma", 1.0}}}};
  std::string text = json_to_toml(j);
  nlohmann::json back = parse_toml_as_json(text, "config.toml");
  EXPECT_EQ(back["method"], "tril+dsfn");
  EXPECT_EQ(back["seed"], 3);
  EXPECT_EQ(back["tril"]["hidden"], nlohmann::json({128, 128}));
  EXPECT_DOUBLE_EQ(back["tril"]["lambda"].get<double>(), 1.4);
  EXPECT_DOUBLE_EQ(back["tril"]["adam"]["lr"].get<double>(), 3e-4);
  EXPECT_TRUE(std::isnan(back["dqn"]["target_return"].get<double>()));
  EXPECT_TRUE(back["dqn"]["gamma"].is_number_float());
  EXPECT_EQ(back["dqn"]["quiet"], true);
}

TEST(TomlJsonTest, SyntaxErrorNamesFileAndLine) {
  try {
    parse_toml_as_json("a = 1\nb = [1, 2\n", "bad.toml");
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("bad.toml: line"), std::string::npos) << e.what();
  }
  EXPECT_THROW(load_toml_as_json("/nonexistent/x.toml"), Error);
}

}  // namespace
}  // namespace batchirl
