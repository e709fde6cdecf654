// The record of online selection that train_q_network and train_tril share.
#include "batchirl/il/online_selection.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>

#include "batchirl/core/error.h"

namespace batchirl::il {
namespace {

TEST(SelectionRecord, KeepsTheBestRatingWithTiesToTheLater) {
  SelectionRecord r;
  EXPECT_TRUE(r.empty());
  EXPECT_TRUE(std::isnan(r.selected_score()));
  // The first rating is selected whatever its sign (a negative return must not lose to "none").
  EXPECT_TRUE(r.add(100, {-50.0, 7}, "test"));
  EXPECT_FALSE(r.add(200, {-60.0, 3}, "test"));
  EXPECT_TRUE(r.add(300, {-10.0, 5}, "test"));
  EXPECT_TRUE(r.add(400, {-10.0, 5}, "test"));  // a tie goes to the later step
  EXPECT_FALSE(r.add(500, {-11.0, 1}, "test"));
  EXPECT_FALSE(r.empty());
  EXPECT_EQ(r.steps, (std::vector<int64_t>{100, 200, 300, 400, 500}));
  EXPECT_EQ(r.scores, (std::vector<double>{-50, -60, -10, -10, -11}));
  EXPECT_EQ(r.selected_step, 400);
  EXPECT_EQ(r.selected_score(), -10.0);
  EXPECT_EQ(r.env_steps, 21);
}

TEST(SelectionRecord, RefusesANonFiniteScoreNamingTheStep) {
  SelectionRecord r;
  r.add(100, {1.0, 1}, "iq-learn");
  try {
    r.add(200, {std::numeric_limits<double>::quiet_NaN(), 1}, "iq-learn");
    FAIL() << "a NaN score was recorded";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("iq-learn: online selection: score nan at step 200"),
              std::string::npos)
        << e.what();
  }
  EXPECT_EQ(r.steps.size(), 1u);  // nothing of the refused rating was kept
  EXPECT_EQ(r.selected_step, 100);
}

TEST(SelectionRecord, RoundTripsThroughJsonAndNamesAMalformedOne) {
  SelectionRecord r;
  r.add(1000, {12.5, 400}, "t");
  r.add(2000, {30.0, 500}, "t");
  const nlohmann::json j = selection_to_json(r);
  EXPECT_EQ(j.at("selected_step"), 2000);
  const SelectionRecord back = selection_from_json(j, "m.h5");
  EXPECT_EQ(back.steps, r.steps);
  EXPECT_EQ(back.scores, r.scores);
  EXPECT_EQ(back.selected_step, 2000);
  EXPECT_EQ(back.env_steps, 900);

  // The one-line message each malformed record gets ("" when it loads).
  auto error_of = [](const nlohmann::json& bad, const std::string& where) -> std::string {
    try {
      selection_from_json(bad, where);
    } catch (const Error& e) {
      return e.what();
    }
    return "";
  };
  nlohmann::json short_scores = j;
  short_scores["scores"].erase(0);
  EXPECT_EQ(error_of(short_scores, "m.h5: history"),
            "m.h5: history: online_selection: 2 steps, 1 scores");
  nlohmann::json no_step = j;
  no_step.erase("selected_step");
  EXPECT_EQ(error_of(no_step, "m.h5"), "m.h5: online_selection: malformed");
  EXPECT_EQ(error_of(j, "m.h5"), "");
}

}  // namespace
}  // namespace batchirl::il
