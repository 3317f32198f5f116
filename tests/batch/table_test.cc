// The paper's table against hand-made summaries with known means and standard deviations.
#include "batch/table.h"

#include <gtest/gtest.h>

#include <cmath>

#include "core/atomic_file.h"
#include "core/error.h"
#include "batch/sweep.h"
#include "sweep_test_util.h"

namespace cb::batch {
namespace {

using testing::FreshDir;
using testing::ReadCsv;
using testing::ShortScenario;
using testing::WriteText;

/// A summary with checkpoints at 100 and 300 s.
nlohmann::json Summary(const std::string& planner, int seed, double res, double v100, double d100, double v300,
                       double d300) {
  return {{"planner", planner},
          {"world", "paper_cave"},
          {"seed", seed},
          {"voxel_res_m", res},
          {"mission_duration_s", 300.0},
          {"status", "time_limit"},
          {"checkpoints",
           {{{"t_s", 100.0}, {"explored_volume_m3", v100}, {"distance_m", d100}, {"reached", true}},
            {{"t_s", 300.0}, {"explored_volume_m3", v300}, {"distance_m", d300}, {"reached", true}}}}};
}

TEST(PaperTable, MeanAndSampleStddevOverSeedsPerPlanner) {
  const auto dir = FreshDir("table_runs");
  // ref-paper, three seeds: volume at 100 s 100/200/300 (mean 200, sd 100), distance 10/20/60
  // (mean 30, sd sqrt(700)); at 300 s volume 1000 each (sd 0), distance 1/2/3 (mean 2, sd 1).
  WriteText(dir / "r1/summary.json", Summary("ref-paper", 1, 0.5, 100, 10, 1000, 1).dump());
  WriteText(dir / "r2/summary.json", Summary("ref-paper", 2, 0.5, 200, 20, 1000, 2).dump());
  WriteText(dir / "r3/summary.json", Summary("ref-paper", 3, 0.5, 300, 60, 1000, 3).dump());
  // mbplanner, one seed: no standard deviation.
  WriteText(dir / "m1/summary.json", Summary("mbplanner", 1, 0.5, 50, 5, 500, 7).dump());

  const PaperTable t = BuildPaperTable(dir);
  EXPECT_EQ(t.group_keys, std::vector<std::string>{"planner"});  // world, res, duration constant
  EXPECT_EQ(t.times, (std::vector<double>{100, 300}));
  ASSERT_EQ(t.groups.size(), 2u);
  // Sorted paths: m1 first.
  const auto& mb = t.groups[0];
  const auto& ref = t.groups[1];
  EXPECT_EQ(mb.label, "mbplanner");
  EXPECT_EQ(ref.label, "ref-paper");
  EXPECT_EQ(ref.seeds, (std::vector<std::string>{"1", "2", "3"}));
  EXPECT_EQ(ref.volume[0].n, 3u);
  EXPECT_DOUBLE_EQ(ref.volume[0].mean, 200.0);
  EXPECT_DOUBLE_EQ(ref.volume[0].stddev, 100.0);
  EXPECT_DOUBLE_EQ(ref.distance[0].mean, 30.0);
  EXPECT_NEAR(ref.distance[0].stddev, std::sqrt(700.0), 1e-12);
  EXPECT_DOUBLE_EQ(ref.volume[1].stddev, 0.0);
  EXPECT_DOUBLE_EQ(ref.distance[1].mean, 2.0);
  EXPECT_DOUBLE_EQ(ref.distance[1].stddev, 1.0);
  EXPECT_EQ(mb.volume[1].n, 1u);
  EXPECT_DOUBLE_EQ(mb.volume[1].mean, 500.0);
  EXPECT_TRUE(std::isnan(mb.volume[1].stddev));

  const std::string md = FormatTableMarkdown(t);
  EXPECT_NE(md.find("| time (s) | volume (m³) mbplanner | volume (m³) ref-paper | distance (m) mbplanner | "
                    "distance (m) ref-paper |"),
            std::string::npos)
      << md;
  EXPECT_NE(md.find("| 100 | 50.0 | 200.0 ± 100.0 | 5.0 | 30.0 ± 26.5 |"), std::string::npos) << md;
  EXPECT_NE(md.find("| 300 | 500.0 | 1000.0 ± 0.0 | 7.0 | 2.0 ± 1.0 |"), std::string::npos) << md;

  WriteText(dir / "table.csv", FormatTableCsv(t));
  const auto csv = ReadCsv(dir / "table.csv");
  EXPECT_EQ(csv.header, (std::vector<std::string>{"time_s", "group", "planner", "n", "explored_volume_m3_mean",
                                                  "explored_volume_m3_std", "distance_m_mean", "distance_m_std",
                                                  "ended_by_failure"}));
  ASSERT_EQ(csv.rows.size(), 4u);
  EXPECT_EQ(csv.rows[1].at("time_s"), "100");
  EXPECT_EQ(csv.rows[1].at("planner"), "ref-paper");
  EXPECT_EQ(csv.rows[1].at("n"), "3");
  EXPECT_EQ(csv.rows[1].at("explored_volume_m3_mean"), "200");
  EXPECT_EQ(csv.rows[1].at("explored_volume_m3_std"), "100");
  EXPECT_NEAR(std::stod(csv.rows[1].at("distance_m_std")), std::sqrt(700.0), 1e-12);
  EXPECT_EQ(csv.rows[0].at("explored_volume_m3_std"), "");  // one seed
}

TEST(PaperTable, SweepDirectoryGroupsByEverySweptKeyButTheSeed) {
  const auto dir = FreshDir("table_sweep");
  const std::string path =
      WriteText(dir / "s.yaml", ShortScenario("sweep: {map.resolution_m: [0.5, 0.7], seed: [1, 2]}"));
  const SweepPlan p = PlanSweep(path);
  WriteFileAtomic(dir / "plan.json", PlanToJson(p).dump(2));
  // Cells in order: (0.5, 1), (0.5, 2), (0.7, 1), (0.7, 2); the last one failed.
  WriteText(CellDir(dir, p.cells[0]) / "summary.json", Summary("waypoints", 1, 0.5, 10, 1, 20, 2).dump());
  WriteText(CellDir(dir, p.cells[1]) / "summary.json", Summary("waypoints", 2, 0.5, 30, 3, 40, 4).dump());
  WriteText(CellDir(dir, p.cells[2]) / "summary.json", Summary("waypoints", 1, 0.7, 7, 0.5, 8, 0.25).dump());
  WriteCellFailure(CellDir(dir, p.cells[3]), p.cells[3], "boom", 1, false);
  const PaperTable t = BuildPaperTable(dir);
  EXPECT_EQ(t.group_keys, (std::vector<std::string>{"planner", "map.resolution_m"}));
  ASSERT_EQ(t.groups.size(), 2u);
  EXPECT_EQ(t.groups[0].label, "waypoints map.resolution_m=0.5");
  EXPECT_DOUBLE_EQ(t.groups[0].volume[0].mean, 20.0);
  EXPECT_NEAR(t.groups[0].volume[0].stddev, std::sqrt(200.0), 1e-12);
  EXPECT_EQ(t.groups[1].label, "waypoints map.resolution_m=0.7");
  EXPECT_EQ(t.groups[1].volume[1].n, 1u);
  EXPECT_DOUBLE_EQ(t.groups[1].distance[1].mean, 0.25);
  ASSERT_EQ(t.skipped.size(), 1u);
  EXPECT_EQ(t.skipped[0], p.cells[3].id + " (failed)");
  EXPECT_NE(FormatTableMarkdown(t).find("Not included (no summary.json): " + p.cells[3].id), std::string::npos);
}

TEST(PaperTable, RunOutcomesAreListedAndValuesAfterAFailureAreMarked) {
  const auto dir = FreshDir("table_outcomes");
  // mbplanner seed 1 collided at 71.3 s: its 100 s and 300 s values are frozen at the collision.
  auto crashed = Summary("mbplanner", 1, 0.5, 400, 40, 400, 40);
  crashed["status"] = "collision";
  crashed["status_reason"] = "collision at t=71.3 s";
  crashed["duration_s"] = 71.3;
  crashed["collisions"] = 1;
  crashed["explored_volume_m3"] = 400.0;
  crashed["distance_m"] = 40.0;
  // mbplanner seed 2 completed at 200 s and homed: its 300 s value is final, not a failure.
  auto done = Summary("mbplanner", 2, 0.5, 500, 50, 900, 90);
  done["status"] = "completed";
  done["status_reason"] = "exploration finished and homed";
  done["duration_s"] = 200.0;
  done["homed"] = true;
  done["explored_volume_m3"] = 900.0;
  done["distance_m"] = 90.0;
  // ref-paper ran to the time limit.
  auto full = Summary("ref-paper", 1, 0.5, 600, 60, 1200, 120);
  full["duration_s"] = 300.0;
  WriteText(dir / "a/summary.json", crashed.dump());
  WriteText(dir / "b/summary.json", done.dump());
  WriteText(dir / "c/summary.json", full.dump());

  const PaperTable t = BuildPaperTable(dir);
  ASSERT_EQ(t.groups.size(), 2u);
  const auto& mb = t.groups[0];
  ASSERT_EQ(mb.outcomes.size(), 2u);
  EXPECT_EQ(mb.outcomes[0].status, "collision");
  EXPECT_EQ(mb.outcomes[0].collisions, 1);
  EXPECT_DOUBLE_EQ(mb.outcomes[0].duration_s, 71.3);
  EXPECT_EQ(mb.outcomes[1].status, "completed");
  EXPECT_TRUE(mb.outcomes[1].homed);
  // One failed run before both checkpoints; the completed run does not count.
  EXPECT_EQ(mb.ended_by_failure, (std::vector<size_t>{1, 1}));
  EXPECT_EQ(t.groups[1].ended_by_failure, (std::vector<size_t>{0, 0}));

  const std::string md = FormatTableMarkdown(t);
  EXPECT_NE(md.find("| 100 | 450.0 ± 70.7 † | 600.0 | 45.0 ± 7.1 † | 60.0 |"), std::string::npos) << md;
  EXPECT_NE(md.find("| mbplanner | 1 | collision | 71.3 | 400.0 | 40.0 | no | collision at t=71.3 s |"),
            std::string::npos)
      << md;
  EXPECT_NE(md.find("| mbplanner | 2 | completed | 200.0 | 900.0 | 90.0 | yes | exploration finished and homed |"),
            std::string::npos)
      << md;

  WriteText(dir / "runs.csv", FormatRunsCsv(t));
  const auto runs = ReadCsv(dir / "runs.csv");
  ASSERT_EQ(runs.rows.size(), 3u);
  EXPECT_EQ(runs.rows[0].at("status"), "collision");
  EXPECT_EQ(runs.rows[0].at("collisions"), "1");
  EXPECT_EQ(runs.rows[2].at("group"), "ref-paper");
  EXPECT_EQ(runs.rows[2].at("status"), "time_limit");
  WriteText(dir / "table.csv", FormatTableCsv(t));
  const auto csv = ReadCsv(dir / "table.csv");
  EXPECT_EQ(csv.rows[0].at("ended_by_failure"), "1");
  EXPECT_EQ(csv.rows[1].at("ended_by_failure"), "0");
}

TEST(PaperTable, RefIsComparedWithTheMbplannerRunsOfTheSameWorldBesideThePapersRatio) {
  const auto dir = FreshDir("table_ratios");
  auto in_world = [](nlohmann::json s, const std::string& world) {
    s["world"] = world;
    return s;
  };
  // Cave a: ref-paper's mean volume at 100 s is 300 (200, 400) against mbplanner's 150: 2; at
  // 300 s 900 / 600 = 1.5; distances 30 / 20 = 1.5 and 45 / 90 = 0.5. Cave b: ref-paper 100 and
  // ref-code 200 against mbplanner 400 at 100 s: 0.25 and 0.5 (cave a's mbplanner is not theirs).
  WriteText(dir / "a1/summary.json", in_world(Summary("ref-paper", 1, 0.5, 200, 20, 800, 40), "a").dump());
  WriteText(dir / "a2/summary.json", in_world(Summary("ref-paper", 2, 0.5, 400, 40, 1000, 50), "a").dump());
  WriteText(dir / "a3/summary.json", in_world(Summary("mbplanner", 1, 0.5, 150, 20, 600, 90), "a").dump());
  WriteText(dir / "b1/summary.json", in_world(Summary("ref-paper", 1, 0.5, 100, 10, 100, 10), "b").dump());
  WriteText(dir / "b2/summary.json", in_world(Summary("ref-code", 1, 0.5, 200, 10, 200, 10), "b").dump());
  WriteText(dir / "b3/summary.json", in_world(Summary("mbplanner", 1, 0.5, 400, 10, 400, 10), "b").dump());
  // A planner that is neither REF nor mbplanner is not paired.
  WriteText(dir / "b4/summary.json", in_world(Summary("nearest-frontier", 1, 0.5, 1, 1, 1, 1), "b").dump());

  const PaperTable t = BuildPaperTable(dir);
  ASSERT_EQ(t.ratios.size(), 3u);
  EXPECT_EQ(t.ratios[0].ref_group, "ref-paper world=a");
  EXPECT_EQ(t.ratios[0].baseline_group, "mbplanner world=a");
  EXPECT_DOUBLE_EQ(t.ratios[0].volume[0], 2.0);
  EXPECT_DOUBLE_EQ(t.ratios[0].volume[1], 1.5);
  EXPECT_DOUBLE_EQ(t.ratios[0].distance[0], 1.5);
  EXPECT_DOUBLE_EQ(t.ratios[0].distance[1], 0.5);
  EXPECT_EQ(t.ratios[1].ref_group, "ref-paper world=b");
  EXPECT_EQ(t.ratios[1].baseline_group, "mbplanner world=b");
  EXPECT_DOUBLE_EQ(t.ratios[1].volume[0], 0.25);
  EXPECT_EQ(t.ratios[2].ref_group, "ref-code world=b");
  EXPECT_DOUBLE_EQ(t.ratios[2].volume[0], 0.5);

  // The paper's table: REF 3578 against mbplanner 3840 m³ at 100 s, 7854 against 6958 m³ at 300 s;
  // distances 163 against 154 m and 284 against 236 m.
  const std::string md = FormatTableMarkdown(t);
  EXPECT_NE(md.find("| 100 | ref-paper world=a | mbplanner world=a | 2.00 | 0.93 | 1.50 | 1.06 |"), std::string::npos)
      << md;
  EXPECT_NE(md.find("| 300 | ref-paper world=a | mbplanner world=a | 1.50 | 1.13 | 0.50 | 1.20 |"), std::string::npos)
      << md;
  WriteText(dir / "table_ratios.csv", FormatRatiosCsv(t));
  const auto csv = ReadCsv(dir / "table_ratios.csv");
  EXPECT_EQ(csv.header, (std::vector<std::string>{"time_s", "ref_group", "baseline_group", "volume_ratio",
                                                  "paper_volume_ratio", "distance_ratio", "paper_distance_ratio"}));
  ASSERT_EQ(csv.rows.size(), 6u);  // two checkpoints, three pairs
  EXPECT_EQ(csv.rows[0].at("volume_ratio"), "2");
  EXPECT_NEAR(std::stod(csv.rows[0].at("paper_volume_ratio")), 3578.0 / 3840.0, 1e-12);
  EXPECT_NEAR(std::stod(csv.rows[3].at("paper_distance_ratio")), 284.0 / 236.0, 1e-12);
}

TEST(PaperTable, NoReferenceOrBaselineGivesNoRatio) {
  const auto dir = FreshDir("table_no_ratio");
  WriteText(dir / "r1/summary.json", Summary("ref-paper", 1, 0.5, 100, 10, 1000, 1).dump());
  const PaperTable t = BuildPaperTable(dir);
  EXPECT_TRUE(t.ratios.empty());
  EXPECT_EQ(FormatTableMarkdown(t).find("REF against mbplanner"), std::string::npos);
  EXPECT_EQ(FormatRatiosCsv(t),
            "time_s,ref_group,baseline_group,volume_ratio,paper_volume_ratio,distance_ratio,paper_distance_ratio\n");
}

TEST(PaperTable, NoSummariesIsAnInputError) {
  const auto dir = FreshDir("table_empty");
  EXPECT_THROW(BuildPaperTable(dir), InputError);
}

}  // namespace
}  // namespace cb::batch
