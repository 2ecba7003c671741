// `keypose batch` as a user meets it: exit codes, progress lines, the summary files, --list,
// --manifest-out with --item (one array task per item) and --merge.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "support/test_data.hpp"

namespace keypose {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;
using ::testing::Not;
using test::q;
using test::run_cli;
using test::TempDir;

// Two short demo dances (made by `keypose demo`) and one broken file with its song.
class BatchCli : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new TempDir();
    for (int k = 0; k < 2; ++k) {
      const fs::path d = dir_->path() / ("d" + std::to_string(k));
      const auto r = run_cli("demo --out " + q(d) + " --duration-s 16 --seed " + std::to_string(7 + k) +
                             " --report none");
      ASSERT_EQ(r.exit_code, 0) << r.err;
      fs::create_directories(corpus());
      fs::rename(d / "input", corpus() / ("dance" + std::to_string(k)));
    }
    test::write_text(corpus() / "bad.trc", "PathFileType\t4\t(X/Y/Z)\tbad.trc\nnot a header\n");
    test::write_text(corpus() / "bad.wav", "RIFF");
  }
  static void TearDownTestSuite() {
    delete dir_;
    dir_ = nullptr;
  }
  static fs::path corpus() { return dir_->path() / "corpus"; }
  static TempDir* dir_;
};
TempDir* BatchCli::dir_ = nullptr;

// summary.csv without the two run-dependent columns (resumed and wall_s).
std::vector<std::string> stable_rows(const std::string& csv) {
  std::vector<std::string> rows;
  std::istringstream in(csv);
  std::string line;
  while (std::getline(in, line)) {
    // Drop the last field (wall_s) and the third (resumed); error messages hold no newline.
    const auto last = line.rfind(',');
    line = line.substr(0, last);
    const auto a = line.find(',');
    const auto b = line.find(',', a + 1);
    const auto c = line.find(',', b + 1);
    rows.push_back(line.substr(0, b) + line.substr(c));
  }
  return rows;
}

TEST_F(BatchCli, SomeFailedExitsTwoAndTheSummarySaysWhy) {
  TempDir tmp;
  const fs::path out = tmp / "out";
  const auto r = run_cli("batch " + q(corpus()) + " --out " + q(out) + " --jobs 2 --report none");
  EXPECT_EQ(r.exit_code, 2) << r.out << r.err;
  // Not a terminal: one plain line per finished item.
  EXPECT_THAT(r.err, HasSubstr("] ok dance0 ("));
  EXPECT_THAT(r.err, HasSubstr("] ok dance1 ("));
  EXPECT_THAT(r.err, HasSubstr("] failed bad: "));
  EXPECT_THAT(r.err, HasSubstr("bad.trc"));
  EXPECT_THAT(r.out, HasSubstr("batch    3 items: 2 ok (0 finished earlier), 1 failed"));
  EXPECT_THAT(r.out, HasSubstr("corpus   "));
  const auto csv = test::read_text(out / "summary.csv");
  EXPECT_THAT(csv, HasSubstr("\nbad,failed,0,input,"));
  EXPECT_THAT(csv, HasSubstr("\ndance0,ok,0,,,"));
  const auto j = nlohmann::json::parse(test::read_text(out / "summary.json"));
  EXPECT_EQ(j["counts"]["items"], 3);
  EXPECT_EQ(j["counts"]["ok"], 2);
  EXPECT_EQ(j["failures"][0]["name"], "bad");
  EXPECT_THAT(j["failures"][0]["error"].get<std::string>(), HasSubstr("bad.trc"));
  const auto html = test::read_text(out / "corpus.html");
  EXPECT_THAT(html, HasSubstr("Table 1 over the corpus"));
  EXPECT_THAT(html, HasSubstr("<svg"));

  // Resume: nothing finished is rerun; --quiet prints no progress.
  const auto again = run_cli("batch " + q(corpus()) + " --out " + q(out) + " --jobs 2 --report none --quiet");
  EXPECT_EQ(again.exit_code, 2);
  EXPECT_EQ(again.err, "");
  EXPECT_THAT(again.out, HasSubstr("2 ok (2 finished earlier), 1 failed"));
  // --list says what a run would do.
  const auto list = run_cli("batch " + q(corpus()) + " --out " + q(out) + " --report none --list");
  EXPECT_EQ(list.exit_code, 0);
  EXPECT_THAT(list.out, HasSubstr("\tdance0\tfinished\tskip\t"));
  EXPECT_THAT(list.out, HasSubstr("\tbad\tfailed\trun\t"));
  // Other options: the items are "changed" and would run.
  const auto other = run_cli("batch " + q(corpus()) + " --out " + q(out) + " --report none --dim 2 --list");
  EXPECT_THAT(other.out, HasSubstr("\tdance0\tchanged\trun\t"));
}

TEST_F(BatchCli, AllOkExitsZero) {
  TempDir tmp;
  const auto r = run_cli("batch " + q(corpus() / "dance0") + " --out " + q(tmp / "o") + " --jobs 1 --report none");
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(fs::exists(tmp / "o" / "dance0" / "result.json"));
}

// Issue 20: `keypose batch` over a folder of linked dance folders finishes with every item; what
// it skipped (a loop, a dangling link, a link to its own output) is named on stderr, with --quiet
// too.
TEST_F(BatchCli, SymlinkedDanceFoldersAllRunAndTheSkippedAreNamed) {
  TempDir tmp;
  const fs::path in = tmp / "in", out = tmp / "out";
  fs::create_directories(in);
  fs::create_directories(out);
  fs::create_directory_symlink(corpus() / "dance0", in / "first");
  fs::create_directory_symlink(corpus() / "dance1", in / "second");
  fs::create_directory_symlink(corpus() / "dance1", in / "second_again");
  fs::create_directory_symlink(in, in / "loop");
  fs::create_directory_symlink(tmp / "nowhere", in / "dangling");
  fs::create_directory_symlink(out, in / "runs");
  const auto r = run_cli("batch " + q(in) + " --out " + q(out) + " --jobs 1 --report none --quiet");
  EXPECT_EQ(r.exit_code, 0) << r.out << r.err;
  EXPECT_THAT(r.out, HasSubstr("batch    2 items: 2 ok (0 finished earlier), 0 failed"));
  EXPECT_TRUE(fs::exists(out / "first" / "result.json"));
  EXPECT_TRUE(fs::exists(out / "second" / "result.json"));
  EXPECT_THAT(r.err, HasSubstr("keypose batch: skipped " + (in / "loop").string() + ": link loop"));
  EXPECT_THAT(
      r.err, HasSubstr("keypose batch: skipped " + (in / "dangling").string() + ": dangling link"));
  EXPECT_THAT(r.err, HasSubstr("keypose batch: skipped " + (in / "second_again").string() +
                               ": duplicate target"));
  EXPECT_THAT(r.err, HasSubstr("keypose batch: skipped " + (in / "runs").string() +
                               ": it leads to an excluded folder"));
  // Nothing but links that lead nowhere: "no items found", after naming them.
  const fs::path empty = tmp / "empty";
  fs::create_directories(empty);
  fs::create_directory_symlink(tmp / "nowhere", empty / "dangling");
  const auto none = run_cli("batch " + q(empty) + " --out " + q(tmp / "o2"));
  EXPECT_EQ(none.exit_code, 2);
  EXPECT_THAT(none.err, HasSubstr("skipped " + (empty / "dangling").string() + ": dangling link"));
  EXPECT_THAT(none.err, HasSubstr("no items found (1 entry skipped, named above"));
}

TEST_F(BatchCli, UsageErrorsExitOne) {
  TempDir tmp;
  EXPECT_EQ(run_cli("batch --out " + q(tmp / "o")).exit_code, 1);  // no INPUT
  EXPECT_EQ(run_cli("batch " + q(corpus()) + " --out " + q(tmp / "o") + " --jobs 0").exit_code, 1);
  EXPECT_EQ(run_cli("batch " + q(corpus()) + " --out " + q(tmp / "o") + " --pose hips").exit_code, 1);
  EXPECT_EQ(run_cli("batch " + q(corpus()) + " --out " + q(tmp / "o") + " --item 9").exit_code, 1);
  EXPECT_EQ(run_cli("batch " + q(corpus()) + " --out " + q(tmp / "o") + " --dim 0").exit_code, 1);
  const fs::path m = tmp / "m.csv";
  test::write_text(m, "name,motion,sound\n");
  const auto r = run_cli("batch " + q(m) + " --out " + q(tmp / "o"));
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, HasSubstr(m.string() + ":1: unknown column 'sound'"));
}

// The way out of one machine: a manifest, one task per item (as GNU parallel or a Slurm array
// runs them), then --merge; the merged summary equals a single run's.
TEST_F(BatchCli, ManifestItemTasksAndMergeEqualOneRun) {
  TempDir tmp;
  const fs::path m = tmp / "items.csv";
  const auto w = run_cli("batch " + q(corpus()) + " --out " + q(tmp / "unused") + " --manifest-out " + q(m));
  ASSERT_EQ(w.exit_code, 0) << w.err;
  EXPECT_THAT(w.out, HasSubstr("3 items"));
  EXPECT_FALSE(fs::exists(tmp / "unused" / "summary.csv"));
  for (int k = 1; k <= 3; ++k) {
    // Tasks 1 and 3 into one folder, 2 into another (two partitions of a job).
    const fs::path part = tmp / (k == 2 ? "p2" : "p1");
    const auto t = run_cli("batch " + q(m) + " --out " + q(part) + " --item " + std::to_string(k) + " --report none");
    EXPECT_EQ(t.exit_code, k == 1 ? 2 : 0) << k << t.err;  // item 1 is "bad" (sorted by name)
    EXPECT_FALSE(fs::exists(part / "summary.csv"));
    EXPECT_THAT(t.out, HasSubstr("--merge"));
  }
  const auto merged = run_cli("batch --merge " + q(tmp / "p1") + " " + q(tmp / "p2") + " --out " + q(tmp / "all"));
  EXPECT_EQ(merged.exit_code, 2);  // one of the items failed
  const auto single = run_cli("batch " + q(m) + " --out " + q(tmp / "single") + " --report none --jobs 2");
  EXPECT_EQ(stable_rows(test::read_text(tmp / "all" / "summary.csv")),
            stable_rows(test::read_text(tmp / "single" / "summary.csv")));
  EXPECT_EQ(run_cli("batch " + q(m) + " --merge " + q(tmp / "p1") + " --out " + q(tmp / "x")).exit_code, 1);
}

}  // namespace
}  // namespace keypose
