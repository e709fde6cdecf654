#include "batchirl/core/action_space.h"

#include <gtest/gtest.h>

#include <limits>
#include <vector>

#include "batchirl/core/error.h"

namespace batchirl {
namespace {

constexpr float kInf = std::numeric_limits<float>::infinity();

TEST(ActionSpaceTest, DiscreteAndBoxBasics) {
  const ActionSpace d = ActionSpace::discrete(3);
  EXPECT_TRUE(d.is_discrete());
  EXPECT_EQ(d.kind(), ActionKind::kDiscrete);
  EXPECT_EQ(d.n(), 3);
  EXPECT_EQ(d.dim(), 1);
  EXPECT_EQ(d.shape(), std::vector<int>{});
  EXPECT_TRUE(d.low().empty());
  EXPECT_EQ(d.describe(), "Discrete(3)");
  EXPECT_EQ(ActionSpace(), ActionSpace::discrete(0));

  const ActionSpace b = ActionSpace::box(2, -1, 1);
  EXPECT_TRUE(b.is_box());
  EXPECT_EQ(b.kind(), ActionKind::kContinuous);
  EXPECT_EQ(b.n(), 0);
  EXPECT_EQ(b.dim(), 2);
  EXPECT_EQ(b.shape(), std::vector<int>{2});
  EXPECT_EQ(b.low(), (std::vector<float>{-1, -1}));
  EXPECT_EQ(b.high(), (std::vector<float>{1, 1}));
  EXPECT_EQ(b.describe(), "Box(-1, 1, (2,))");
  EXPECT_EQ(ActionSpace::box({-1, -2.5f}, {1, kInf}).describe(), "Box([-1, -2.5], [1, inf], (2,))");
  EXPECT_EQ(ActionSpace::box(1, -kInf, kInf).describe(), "Box(-inf, inf, (1,))");
  EXPECT_EQ(b, ActionSpace::box({-1, -1}, {1, 1}));
  EXPECT_NE(b, ActionSpace::box(2, -1, 2));
  EXPECT_NE(b, d);
}

TEST(ActionSpaceTest, RejectsInvalidSpaces) {
  EXPECT_THROW(ActionSpace::discrete(-1), Error);
  EXPECT_THROW(ActionSpace::box({0, 0}, {1}), Error);
  EXPECT_THROW(ActionSpace::box({2}, {1}), Error);
  EXPECT_THROW(ActionSpace::box({std::numeric_limits<float>::quiet_NaN()}, {1}), Error);
  EXPECT_THROW(ActionSpace::box(-1, 0, 1), Error);
  try {
    ActionSpace::box({0, 3}, {1, 2});
    FAIL();
  } catch (const Error& e) {
    EXPECT_STREQ(e.what(), "action space: Box dimension 1: low 3 is not <= high 2");
  }
}

TEST(ActionSpaceTest, ContainsAndClip) {
  const ActionSpace d = ActionSpace::discrete(3);
  EXPECT_TRUE(d.contains(ActionView::discrete(0)));
  EXPECT_TRUE(d.contains(ActionView::discrete(2)));
  EXPECT_FALSE(d.contains(ActionView::discrete(3)));
  EXPECT_FALSE(d.contains(ActionView::discrete(-1)));
  const float one[] = {0.5f};
  EXPECT_FALSE(d.contains(ActionView::box(one)));

  const ActionSpace b = ActionSpace::box({-1, 0}, {1, kInf});
  const float in[] = {-1, 1e30f}, out[] = {-1.01f, 0}, nan[] = {0, std::nanf("")};
  EXPECT_TRUE(b.contains(ActionView::box(in)));
  EXPECT_FALSE(b.contains(ActionView::box(out)));
  EXPECT_FALSE(b.contains(ActionView::box(nan)));
  EXPECT_FALSE(b.contains(ActionView::box(one)));  // wrong length
  EXPECT_FALSE(b.contains(ActionView::discrete(0)));

  std::vector<float> v = {-3, -2};
  b.clip(v);
  EXPECT_EQ(v, (std::vector<float>{-1, 0}));
  v = {0.25f, 7};
  b.clip(v);
  EXPECT_EQ(v, (std::vector<float>{0.25f, 7}));
  EXPECT_THROW(b.clip(std::span<float>(v.data(), 1)), Error);
  EXPECT_THROW(d.clip(v), Error);

  EXPECT_TRUE(b.same_kind_and_size(ActionSpace::box(2, -kInf, kInf)));
  EXPECT_FALSE(b.same_kind_and_size(ActionSpace::box(1, -1, 1)));
  EXPECT_FALSE(d.same_kind_and_size(ActionSpace::discrete(2)));
  EXPECT_FALSE(ActionSpace::discrete(1).same_kind_and_size(ActionSpace::box(1, 0, 1)));
}

TEST(ActionSpaceTest, ViewsAndBatches) {
  const ActionView a = ActionView::discrete(4);
  EXPECT_TRUE(a.is_discrete());
  EXPECT_EQ(a.index(), 4);
  EXPECT_TRUE(a.values().empty());
  EXPECT_EQ(a.describe(), "4");
  const std::vector<float> values = {0.5f, -1};
  const ActionView v = ActionView::box(values);
  EXPECT_EQ(v.kind(), ActionKind::kContinuous);
  EXPECT_EQ(v.values().data(), values.data());
  EXPECT_EQ(v.values().size(), 2u);
  EXPECT_EQ(v.describe(), "[0.5, -1]");
  // Small enough to pass in two registers.
  static_assert(sizeof(ActionView) == 16);

  ActionBatch discrete{ActionKind::kDiscrete, {2, 0, 1}, {}};
  EXPECT_EQ(discrete.size(), 3);
  EXPECT_EQ(discrete.at(2).index(), 1);
  ActionBatch box{ActionKind::kContinuous, {}, RowMatrixF(2, 3)};
  box.values << 1, 2, 3, 4, 5, 6;
  EXPECT_EQ(box.size(), 2);
  EXPECT_EQ(std::vector<float>(box.at(1).values().begin(), box.at(1).values().end()),
            (std::vector<float>{4, 5, 6}));
}

TEST(ActionSpaceTest, JsonRoundTripInMinariForm) {
  const nlohmann::json d = ActionSpace::discrete(3).to_json();
  EXPECT_EQ(d,
            nlohmann::json::parse(R"({"type": "Discrete", "dtype": "int64", "start": 0, "n": 3})"));
  const ActionSpace b = ActionSpace::box({-kInf, -1}, {kInf, 0.5f});
  const nlohmann::json bj = b.to_json();
  EXPECT_EQ(bj, nlohmann::json::parse(R"({"type": "Box", "dtype": "float32", "shape": [2],
                                          "low": ["-Infinity", -1.0],
                                          "high": ["Infinity", 0.5]})"));
  for (const ActionSpace& s :
       {ActionSpace::discrete(3), b, ActionSpace::box(1, -1, 1), ActionSpace::box(3, 0, 0)}) {
    EXPECT_EQ(ActionSpace::from_json(s.to_json()), s) << s.describe();
  }
  // As Python writes them (after parse_json_allowing_infinity): float64 bounds, nested lists,
  // a scalar for shape (), no start.
  EXPECT_EQ(ActionSpace::from_json(nlohmann::json::parse(
                R"({"type": "Box", "dtype": "float64", "shape": [1, 2], "low": [[-2, -2]],
                    "high": [[2.0, 2.0]]})")),
            ActionSpace::box(2, -2, 2));
  EXPECT_EQ(ActionSpace::from_json(
                nlohmann::json::parse(R"({"type": "Box", "shape": [], "low": -1.0, "high": 1.0})")),
            ActionSpace::box(1, -1, 1));
  EXPECT_EQ(ActionSpace::from_json(nlohmann::json::parse(R"({"type": "Discrete", "n": 2})")),
            ActionSpace::discrete(2));
}

TEST(ActionSpaceTest, BadJsonNamesTheField) {
  auto error_of = [](const char* text) {
    try {
      ActionSpace::from_json(nlohmann::json::parse(text));
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_EQ(error_of(R"({"type": "MultiBinary", "n": 3})"),
            "action space: type 'MultiBinary' is not supported (Discrete or Box only)");
  EXPECT_EQ(error_of(R"({"type": "Discrete", "n": 0})"),
            "action space: Discrete n = 0 must be > 0");
  EXPECT_EQ(error_of(R"({"type": "Discrete", "n": 4, "start": -1})"),
            "action space: Discrete start -1 is not 0 (batchirl's indices start at 0)");
  EXPECT_EQ(error_of(R"({"type": "Discrete"})"),
            R"(action space: Discrete needs an integer "n", got {"type":"Discrete"})");
  EXPECT_EQ(error_of(R"({"type": "Box", "shape": [2], "low": [0], "high": [1]})"),
            "action space: Box shape [2] needs 2 bounds, got 1 low and 1 high");
  EXPECT_EQ(error_of(R"({"type": "Box", "low": [0, "x"], "high": [1, 1]})"),
            R"(action space: Box low: expected a number or "Infinity"/"-Infinity", got "x")");
  EXPECT_EQ(error_of(R"({"type": "Box", "low": [0]})"),
            R"(action space: Box needs "low" and "high")");
  EXPECT_EQ(error_of(R"([1, 2])"), R"(action space: expected an object with a "type", got [1,2])");
}

}  // namespace
}  // namespace batchirl
