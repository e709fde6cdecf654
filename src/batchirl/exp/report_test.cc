// The report on hand-made eval.json files: grouping, order, mean and standard error, nulls,
// temporary directories ignored, and the gnuplot script's content.
#include "batchirl/exp/report.h"

#include <fmt/format.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <map>
#include <nlohmann/json.hpp>

#include "batchirl/core/atomic_file.h"
#include "batchirl/core/error.h"

namespace batchirl {
namespace {
namespace fs = std::filesystem;
using nlohmann::json;

TEST(Report, MeanAndStandardError) {
  const MeanSe m = mean_se({1.0, 2.0, 6.0});
  EXPECT_DOUBLE_EQ(m.mean, 3.0);
  // sample variance ((4 + 1 + 9) / 2) = 7; se = √7 / √3
  EXPECT_NEAR(m.se, std::sqrt(7.0 / 3.0), 1e-15);
  EXPECT_EQ(m.count, 3);
  EXPECT_EQ(mean_se({5.0}).se, 0.0);
  EXPECT_TRUE(std::isnan(mean_se({}).mean));
}

class ReportDir : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("batchirl_report_" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  void cell(const std::string& rel, const std::string& env, int n, const std::string& method,
            json normalized, double ret, double top1) {
    write_text_atomically(dir_ / rel / "eval.json", json{{"env", env},
                                                         {"n", n},
                                                         {"method", method},
                                                         {"normalized_return", normalized},
                                                         {"mean_return", ret},
                                                         {"top1", top1},
                                                         {"top3", 1.0}}
                                                        .dump());
  }
  fs::path dir_;
};

TEST_F(ReportDir, GroupsInGridOrderAndSkipsTemporaryCells) {
  cell("B-v0/10/zeta/seed-0", "B-v0", 10, "zeta", 0.5, 10, 0.1);
  cell("B-v0/10/zeta/seed-1", "B-v0", 10, "zeta", 0.7, 20, 0.3);
  cell("B-v0/10/zeta/seed-2", "B-v0", 10, "zeta", nullptr, 30, 0.5);  // no normalised value
  cell("B-v0/2/alpha/seed-0", "B-v0", 2, "alpha", 1.0, 5, 0.9);
  cell("A-v0/2/alpha/seed-0", "A-v0", 2, "alpha", 0.0, 1, 0.2);
  cell("B-v0/10/zeta/.seed-3.partial.77", "B-v0", 10, "zeta", 99.0, 99, 0.9);  // unfinished
  cell("demos/x/seed-0", "B-v0", 10, "zeta", 99.0, 99, 0.9);                   // not a cell
  // The grid's order: B before A, zeta before alpha.
  write_text_atomically(dir_ / "experiment.json",
                        json{{"envs", {"B-v0", "A-v0"}}, {"methods", {"zeta", "alpha"}}}.dump());
  const std::vector<ReportRow> rows = aggregate_runs(dir_);
  ASSERT_EQ(rows.size(), 3u);
  EXPECT_EQ(rows[0].env, "B-v0");
  EXPECT_EQ(rows[0].n, 2);
  EXPECT_EQ(rows[1].method, "zeta");
  EXPECT_EQ(rows[2].env, "A-v0");
  const ReportRow& z = rows[1];
  EXPECT_EQ(z.cells, 3);
  EXPECT_EQ(z.normalized.count, 2);
  EXPECT_NEAR(z.normalized.mean, 0.6, 1e-15);
  EXPECT_NEAR(z.normalized.se, 0.1, 1e-15);  // |0.5 − 0.7| / 2
  EXPECT_DOUBLE_EQ(z.mean_return.mean, 20.0);
  EXPECT_NEAR(z.mean_return.se, 10.0 / std::sqrt(3.0), 1e-12);
  EXPECT_NEAR(z.top1.mean, 0.3, 1e-15);

  const std::string csv = summary_csv(rows);
  EXPECT_NE(csv.find("\nB-v0,10,zeta,3,0.6,0.09999999999999998,20,5.773502691896"),
            std::string::npos)
      << csv;

  const std::string gp = figure_script(rows, "f.png", "f.svg", "T");
  EXPECT_NE(gp.find("set multiplot layout 1,2"), std::string::npos);
  EXPECT_NE(gp.find("set logscale x"), std::string::npos);
  EXPECT_NE(gp.find("set output 'f.png'"), std::string::npos);
  EXPECT_NE(gp.find("set output 'f.svg'"), std::string::npos);
  EXPECT_NE(gp.find("yerrorlines"), std::string::npos);
  EXPECT_NE(gp.find("title 'zeta' noenhanced"), std::string::npos);
  EXPECT_NE(gp.find("$d_0_0 << EOD\n10 0.6 0.09999999999999998\nEOD"), std::string::npos) << gp;
}

// Top-k with k ≥ |A| is null in eval.json: means are over the cells that define it, and a group
// where none does gets empty fields (n/a), not "nan" or 1.
TEST_F(ReportDir, UndefinedTopKCellsAreLeftOut) {
  auto write = [&](const std::string& rel, int n, json top1, json top3) {
    write_text_atomically(dir_ / rel / "eval.json", json{{"env", "E-v0"},
                                                         {"n", n},
                                                         {"method", "m"},
                                                         {"normalized_return", 0.5},
                                                         {"mean_return", 1.0},
                                                         {"top1", top1},
                                                         {"top3", top3}}
                                                        .dump());
  };
  write("E-v0/1/m/seed-0", 1, 0.25, nullptr);
  write("E-v0/1/m/seed-1", 1, 0.75, nullptr);
  write("E-v0/2/m/seed-0", 2, 0.5, 0.9);
  write("E-v0/2/m/seed-1", 2, nullptr, nullptr);
  const std::vector<ReportRow> rows = aggregate_runs(dir_);
  ASSERT_EQ(rows.size(), 2u);
  EXPECT_EQ(rows[0].cells, 2);
  EXPECT_EQ(rows[0].top1.count, 2);
  EXPECT_DOUBLE_EQ(rows[0].top1.mean, 0.5);
  EXPECT_EQ(rows[0].top3.count, 0);
  EXPECT_EQ(rows[1].cells, 2);
  EXPECT_EQ(rows[1].top1.count, 1);
  EXPECT_DOUBLE_EQ(rows[1].top1.mean, 0.5);
  EXPECT_EQ(rows[1].top3.count, 1);
  EXPECT_DOUBLE_EQ(rows[1].top3.mean, 0.9);
  EXPECT_EQ(
      summary_csv(rows),
      "env,n,method,cells,normalized_mean,normalized_se,return_mean,return_se,test_top1_mean,"
      "test_top1_se,test_top3_mean,test_top3_se,variant,stop_reasons,mean_iterations,returned_pi0,"
      "value_error_mean,value_error_se\n"
      "E-v0,1,m,2,0.5,0,1,0,0.5,0.25,,,,,,,,\n"
      "E-v0,2,m,2,0.5,0,1,0,0.5,0,0.9,0,,,,,,\n");
  // The figure draws normalised returns only: undefined top-k does not reach it.
  const std::string gp = figure_script(rows, "f.png", "f.svg", "T");
  EXPECT_NE(gp.find("$d_0_0 << EOD\n1 0.5 0\n2 0.5 0\nEOD"), std::string::npos) << gp;
  EXPECT_EQ(gp.find("nan"), std::string::npos) << gp;
}

// Past 8 series (a grid of variants) the figure has one panel per (env, method), that method's
// variants in it with their own legend, 4 panels a row (an empty slot skipped); up to 8, one
// panel per env with one legend.
TEST(FigureScript, ManyVariantsGetOnePanelPerMethod) {
  std::vector<ReportRow> rows;
  int rank = 0;
  auto add = [&](const std::string& env, const std::string& method, const std::string& variant) {
    ReportRow r;
    r.env = env;
    r.n = 3;
    r.method = method;
    r.variant = variant;
    r.method_rank = rank++;
    r.cells = 1;
    r.normalized.count = 1;
    r.normalized.mean = 0.5;
    rows.push_back(r);
  };
  for (const char* v : {"a", "b", "c", "d"}) add("E-v0", "bc", v);
  for (const char* v : {"a", "b", "c", "d"}) add("E-v0", "tril", v);
  add("E-v0", "avril", "");
  add("E-v0", "iq-learn", "raw");
  add("E-v0", "iq-learn", "zscore");
  const std::string gp = figure_script(rows, "f.png", "f.svg", "T");
  EXPECT_NE(gp.find("set multiplot layout 1,4 rowsfirst"), std::string::npos) << gp;
  for (const char* t : {"'bc'", "'tril'", "'avril'", "'iq-learn'"})
    EXPECT_NE(gp.find(fmt::format("set title {} font ',12' noenhanced", t)), std::string::npos)
        << t;
  // The tril panel draws tril's four series, first to last, and no other.
  const std::size_t tril = gp.find("set title 'tril'"), avril = gp.find("set title 'avril'");
  ASSERT_LT(tril, avril);
  const std::string panel = gp.substr(tril, avril - tril);
  for (int m = 4; m < 8; ++m)
    EXPECT_NE(panel.find(fmt::format("$d_0_{} using", m)), std::string::npos) << m;
  EXPECT_EQ(panel.find("$d_0_3 using"), std::string::npos);
  EXPECT_EQ(panel.find("$d_0_8 using"), std::string::npos);
  EXPECT_NE(panel.find("title 'a' noenhanced"), std::string::npos);  // the variant alone
  EXPECT_EQ(panel.find("title 'tril@a'"), std::string::npos);
  EXPECT_NE(gp.find("title '(defaults)' noenhanced"), std::string::npos);  // avril: its defaults
  EXPECT_EQ(gp.find("set multiplot next"), std::string::npos);             // 4 methods fill the row
  // Two envs and five methods: two rows of 4 per env, three empty slots skipped each.
  const std::vector<ReportRow> one_env = rows;
  for (ReportRow r : one_env) {
    r.env = "F-v0";
    rows.push_back(r);
  }
  add("E-v0", "edm", "");
  const std::string two = figure_script(rows, "f.png", "f.svg", "T");
  EXPECT_NE(two.find("set multiplot layout 4,4 rowsfirst"), std::string::npos) << two;
  EXPECT_NE(two.find("set title 'F-v0: tril'"), std::string::npos);
  std::size_t skipped = 0;
  for (std::size_t at = two.find("set multiplot next"); at != std::string::npos;
       at = two.find("set multiplot next", at + 1))
    ++skipped;
  EXPECT_EQ(skipped, 2u * 2u * 3u);  // twice per picture (png, svg), 3 per env
  // Up to 8 series: the one-panel-per-env layout, with one legend.
  rows.resize(8);
  const std::string few = figure_script(rows, "f.png", "f.svg", "T");
  EXPECT_NE(few.find("set multiplot layout 1,1 title"), std::string::npos) << few;
  EXPECT_NE(few.find("set key center right"), std::string::npos);
}

// bc cells that returned their untrained network are counted and named in summary.md.
TEST_F(ReportDir, BcUntrainedColumnCountsTheFallback) {
  auto write = [&](const std::string& rel, const std::string& method, json irl) {
    json e = {
        {"env", "E-v0"},      {"n", 1},          {"method", method}, {"normalized_return", 0.5},
        {"mean_return", 1.0}, {"top1", nullptr}, {"top3", nullptr},  {"irl", irl}};
    write_text_atomically(dir_ / rel / "eval.json", e.dump());
  };
  auto bc = [](bool untrained) {
    return json{
        {"stop_reason", "n/a"},
        {"iterations", 0},
        {"chosen", 0},
        {"bc", {{"best_iteration", untrained ? 0 : 500}, {"returned_untrained", untrained}}}};
  };
  write("E-v0/1/bc/seed-0", "bc", bc(true));
  write("E-v0/1/bc/seed-1", "bc", bc(false));
  write("E-v0/1/bc/seed-2", "bc", bc(true));
  write("E-v0/1/gmmil/seed-0", "gmmil", json{{"stop_reason", "n/a"}, {"iterations", 0}});
  write_text_atomically(dir_ / "experiment.json",
                        json{{"envs", {"E-v0"}}, {"methods", {"gmmil", "bc"}}}.dump());
  const std::vector<ReportRow> rows = aggregate_runs(dir_);
  ASSERT_EQ(rows.size(), 2u);
  EXPECT_EQ(rows[1].method, "bc");
  EXPECT_EQ(rows[1].bc_cells, 3);
  EXPECT_EQ(rows[1].bc_untrained, 2);
  EXPECT_EQ(rows[0].bc_cells, 0);
  const std::string md = summary_markdown(rows, "T");
  EXPECT_NE(md.find("Untrained: BC or TRIL cells that returned the untrained network"),
            std::string::npos)
      << md;
  EXPECT_NE(md.find("| returned π0 | untrained |"), std::string::npos) << md;
  EXPECT_NE(md.find("| E-v0 | 1 | bc | 3 |"), std::string::npos) << md;
  EXPECT_NE(md.find("| n/a | n/a | 2/3 |\n"), std::string::npos) << md;
  EXPECT_NE(md.find("| n/a | n/a | n/a |\n"), std::string::npos) << md;  // gmmil: no bc record
  // TRIL's record counts in the same column.
  write("E-v0/1/tril/seed-0", "tril",
        json{{"stop_reason", "n/a"},
             {"iterations", 0},
             {"chosen", 0},
             {"tril", {{"best_iteration", 0}, {"returned_untrained", true}}}});
  write_text_atomically(dir_ / "experiment.json",
                        json{{"envs", {"E-v0"}}, {"methods", {"gmmil", "bc", "tril"}}}.dump());
  const std::vector<ReportRow> with_tril = aggregate_runs(dir_);
  ASSERT_EQ(with_tril.size(), 3u);
  EXPECT_EQ(with_tril[2].method, "tril");
  EXPECT_EQ(with_tril[2].bc_cells, 1);
  EXPECT_EQ(with_tril[2].bc_untrained, 1);
  fs::remove_all(dir_ / "E-v0/1/tril");
  // A malformed record names the file and the field.
  write("E-v0/1/bc/seed-3", "bc",
        json{{"stop_reason", "n/a"}, {"bc", {{"returned_untrained", "yes"}}}});
  try {
    aggregate_runs(dir_);
    ADD_FAILURE() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("seed-3/eval.json: irl.bc.returned_untrained"),
              std::string::npos)
        << e.what();
  }
}

// Cells that selected online (result.json "online_selection", not batch) are counted and their
// selection return averaged; a grid without any keeps its files as they were.
TEST_F(ReportDir, OnlineSelectionColumnsNameTheCellsThatAreNotBatch) {
  cell("E-v0/1/iq-learn@online/seed-0", "E-v0", 1, "iq-learn", 0.5, 100.0, 0.9);
  cell("E-v0/1/iq-learn@online/seed-1", "E-v0", 1, "iq-learn", 0.5, 120.0, 0.9);
  cell("E-v0/1/iq-learn@batch/seed-0", "E-v0", 1, "iq-learn", 0.5, 90.0, 0.9);
  const std::string before_csv = summary_csv(aggregate_runs(dir_));
  EXPECT_EQ(before_csv.find("online"), std::string::npos);
  for (const auto& [seed, ret] : {std::pair{0, 300.0}, std::pair{1, 500.0}}) {
    const fs::path d = dir_ / fmt::format("E-v0/1/iq-learn@online/seed-{}", seed);
    json e = json::parse(read_text_file(d / "eval.json"));
    e["variant"] = "online";
    write_text_atomically(d / "eval.json", e.dump());
    write_text_atomically(
        d / "result.json",
        json{{"online_selection", {{"batch", false}, {"selected_return", ret}}}}.dump());
  }
  {
    const fs::path d = dir_ / "E-v0/1/iq-learn@batch/seed-0";
    json e = json::parse(read_text_file(d / "eval.json"));
    e["variant"] = "batch";
    write_text_atomically(d / "eval.json", e.dump());
    write_text_atomically(d / "result.json", json{{"method", "iq-learn"}}.dump());
  }
  const std::vector<ReportRow> rows = aggregate_runs(dir_);
  ASSERT_EQ(rows.size(), 2u);
  const ReportRow& on = rows[0].variant == "online" ? rows[0] : rows[1];
  const ReportRow& off = rows[0].variant == "online" ? rows[1] : rows[0];
  EXPECT_EQ(on.online_cells, 2);
  EXPECT_DOUBLE_EQ(on.online_selected_return.mean, 400.0);
  EXPECT_EQ(off.online_cells, 0);
  const std::string md = summary_markdown(rows, "T");
  EXPECT_NE(md.find("| online selection (not batch) |"), std::string::npos) << md;
  EXPECT_NE(md.find(" 2/2, selection return 400.0 ± 100.0 |"), std::string::npos) << md;
  EXPECT_NE(md.find(" no |\n"), std::string::npos) << md;
  const std::string csv = summary_csv(rows);
  EXPECT_NE(csv.find(",online_selection_cells,online_selected_return_mean,"), std::string::npos);
  EXPECT_NE(csv.find(",2,400,100\n"), std::string::npos) << csv;
  write_text_atomically(dir_ / "E-v0/1/iq-learn@online/seed-1/result.json",
                        json{{"online_selection", {{"selected_return", "x"}}}}.dump());
  EXPECT_THROW(aggregate_runs(dir_), Error);
}

// What the IRL loop did and reward transfer, per group: stop reasons counted, iterations and π0
// over loop cells only, transfer means over the cells that have it, variants grouped apart.
TEST_F(ReportDir, LoopAndTransferColumns) {
  auto write = [&](const std::string& rel, const std::string& method, json irl, json transfer,
                   const std::string& variant = "") {
    json e = {{"env", "E-v0"},      {"n", 1},      {"method", method}, {"normalized_return", 0.5},
              {"mean_return", 1.0}, {"top1", 0.5}, {"top3", nullptr},  {"irl", irl}};
    if (!transfer.is_null()) e["transfer"] = transfer;
    if (!variant.empty()) e["variant"] = variant;
    write_text_atomically(dir_ / rel / "eval.json", e.dump());
  };
  auto loop = [](const char* reason, int iterations, int chosen) {
    return json{{"stop_reason", reason}, {"iterations", iterations}, {"chosen", chosen}};
  };
  auto tr = [](json learned, json random) {
    return json{{"learned", {{"normalized_return", learned}, {"mean_return", 1.0}}},
                {"random", {{"normalized_return", random}, {"mean_return", 0.0}}}};
  };
  // irl: 3 loop cells (one returned π0 by chosen 0, one by no iteration, one a mixture: not π0).
  write("E-v0/1/irl/seed-0", "irl", loop("margin", 3, 0), tr(0.2, 0.1));
  write("E-v0/1/irl/seed-1", "irl", loop("margin", 0, 0), tr(0.4, nullptr));
  write("E-v0/1/irl/seed-2", "irl", loop("max_iterations", 6, -1), nullptr);  // no transfer
  // bc: no loop, no reward.
  write("E-v0/1/bc/seed-0", "bc", loop("n/a", 0, 0), nullptr);
  write("E-v0/1/bc/seed-1", "bc", loop("n/a", 0, 0), nullptr);
  // irl@v: its own group; no transfer kind "random" there.
  write("E-v0/1/irl@v/seed-0", "irl", loop("max_iterations", 2, 2),
        json{{"learned", {{"normalized_return", 0.9}}}}, "v");
  write_text_atomically(
      dir_ / "experiment.json",
      json{{"envs", {"E-v0"}}, {"methods", {"irl", "bc"}}, {"variants", {{"v", json::object()}}}}
          .dump());
  const std::vector<ReportRow> rows = aggregate_runs(dir_);
  ASSERT_EQ(rows.size(), 3u);
  const ReportRow &irl = rows[0], &irl_v = rows[1], &bc = rows[2];
  EXPECT_EQ(irl.series(), "irl");
  EXPECT_EQ(irl_v.series(), "irl@v");
  EXPECT_EQ(bc.series(), "bc");
  EXPECT_EQ(irl.cells, 3);
  EXPECT_EQ(irl.stop_reasons, (std::map<std::string, int>{{"margin", 2}, {"max_iterations", 1}}));
  EXPECT_EQ(irl.loop_cells, 3);
  EXPECT_DOUBLE_EQ(irl.iterations.mean, 3.0);
  EXPECT_EQ(irl.returned_pi0, 2);
  ASSERT_TRUE(irl.transfer_normalized.contains("learned"));
  EXPECT_EQ(irl.transfer_normalized.at("learned").count, 2);
  EXPECT_NEAR(irl.transfer_normalized.at("learned").mean, 0.3, 1e-15);
  EXPECT_EQ(irl.transfer_normalized.at("random").count, 1);  // one null
  EXPECT_EQ(bc.loop_cells, 0);
  EXPECT_EQ(bc.stop_reasons.at("n/a"), 2);
  EXPECT_TRUE(bc.transfer_normalized.empty());
  EXPECT_EQ(irl_v.returned_pi0, 0);

  EXPECT_EQ(
      summary_csv(rows),
      "env,n,method,cells,normalized_mean,normalized_se,return_mean,return_se,test_top1_mean,"
      "test_top1_se,test_top3_mean,test_top3_se,variant,stop_reasons,mean_iterations,returned_pi0,"
      "transfer_learned_normalized_mean,transfer_learned_normalized_se,"
      "transfer_random_normalized_mean,transfer_random_normalized_se,value_error_mean,"
      "value_error_se\n"
      "E-v0,1,irl,3,0.5,0,1,0,0.5,0,,,,margin:2;max_iterations:1,3,2,"
      "0.30000000000000004,0.1,0.1,0,,\n"
      "E-v0,1,irl,1,0.5,0,1,0,0.5,0,,,v,max_iterations:1,2,0,0.9,0,,,,\n"
      "E-v0,1,bc,2,0.5,0,1,0,0.5,0,,,,n/a:2,,,,,,,,\n");

  std::string md = summary_markdown(rows, "T");
  EXPECT_NE(md.find("| env | n | method | variant | cells | normalised return | top-1 | top-3 | "
                    "stop reasons | mean iterations | returned π0 | transfer learned | transfer "
                    "random |"),
            std::string::npos)
      << md;
  EXPECT_NE(md.find("| E-v0 | 1 | irl | — | 3 | 0.500 ± 0.000 | 0.500 ± 0.000 | n/a | margin: 2, "
                    "max_iterations: 1 | 3.00 | 2/3 | 0.300 ± 0.100 | 0.100 ± 0.000 |"),
            std::string::npos)
      << md;
  EXPECT_NE(
      md.find("| E-v0 | 1 | bc | — | 2 | 0.500 ± 0.000 | 0.500 ± 0.000 | n/a | n/a: 2 | n/a | "
              "n/a | n/a | n/a |"),
      std::string::npos)
      << md;
  // The figure draws one line per (method, variant).
  const std::string gp = figure_script(rows, "f.png", "f.svg", "T");
  // Verbatim: in gnuplot's enhanced text '@' would overprint "v" on "irl".
  EXPECT_NE(gp.find("title 'irl@v' noenhanced"), std::string::npos) << gp;

  write_report(dir_);
  EXPECT_EQ(read_text_file(dir_ / "summary.csv"), summary_csv(rows));
  EXPECT_EQ(read_text_file(dir_ / "summary.md"), md.replace(2, 1, "Grid summary"));
}

// A grid without transfer or variants gets no transfer columns and an empty variant field; a cell
// recorded before eval.json had "irl" counts in no loop column.
TEST_F(ReportDir, OldCellsWithoutIrlOrTransfer) {
  cell("E-v0/1/m/seed-0", "E-v0", 1, "m", 0.5, 1, 0.5);
  const std::vector<ReportRow> rows = aggregate_runs(dir_);
  ASSERT_EQ(rows.size(), 1u);
  EXPECT_EQ(
      summary_csv(rows),
      "env,n,method,cells,normalized_mean,normalized_se,return_mean,return_se,test_top1_mean,"
      "test_top1_se,test_top3_mean,test_top3_se,variant,stop_reasons,mean_iterations,returned_pi0,"
      "value_error_mean,value_error_se\n"
      "E-v0,1,m,1,0.5,0,1,0,0.5,0,1,0,,,,,,\n");
}

TEST_F(ReportDir, BrokenEvalJsonIsAnError) {
  write_text_atomically(dir_ / "E/1/m/seed-0/eval.json", "{not json");
  EXPECT_THROW(aggregate_runs(dir_), Error);
  EXPECT_THROW(write_report(dir_ / "nope"), Error);
}

}  // namespace
}  // namespace batchirl
