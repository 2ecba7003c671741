#include "keypose/report/write.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>

#include "keypose/error.hpp"
#include "support/test_data.hpp"

namespace keypose::report {
namespace {

namespace fs = std::filesystem;

TEST(Number, ShortestExactAndEmptyForNonFinite) {
  EXPECT_EQ(number(0.1), "0.1");
  EXPECT_EQ(number(-2.5e-7), "-2.5e-07");
  EXPECT_EQ(std::stod(number(1.0 / 3.0)), 1.0 / 3.0);
  EXPECT_EQ(number(std::nan("")), "");
  EXPECT_EQ(number(INFINITY), "");
  EXPECT_EQ(beats_txt({0.5, 1.25}), "0.5\n1.25\n");
}

TEST(WriteFiles, CreatesTheFolderWhole) {
  test::TempDir tmp;
  const fs::path out = tmp / "a" / "b";
  const auto written = write_files(out.string(), {{"x.txt", "1"}, {"y.txt", "2"}});
  EXPECT_EQ(written.size(), 2u);
  EXPECT_EQ(test::read_text(out / "x.txt"), "1");
  EXPECT_EQ(test::read_text(out / "y.txt"), "2");
  for (const auto& e : fs::directory_iterator(tmp / "a")) {
    EXPECT_EQ(e.path().filename(), "b") << "staging folder left behind: " << e.path();
  }
}

TEST(WriteFiles, ReplacesFilesInAnExistingFolderAndKeepsOthers) {
  test::TempDir tmp;
  const fs::path out = tmp / "out";
  fs::create_directory(out);
  test::write_text(out / "mine.txt", "user's");
  test::write_text(out / "x.txt", "old");
  write_files(out.string(), {{"x.txt", "new"}});
  EXPECT_EQ(test::read_text(out / "x.txt"), "new");
  EXPECT_EQ(test::read_text(out / "mine.txt"), "user's");
}

TEST(WriteFiles, RefusesAFileInTheWayAndLeavesNothing) {
  test::TempDir tmp;
  const fs::path out = tmp / "out";
  test::write_text(out, "a file");
  EXPECT_THROW(write_files(out.string(), {{"x.txt", "1"}}), InputError);
  EXPECT_EQ(test::read_text(out), "a file");
  std::size_t entries = 0;
  for ([[maybe_unused]] const auto& e : fs::directory_iterator(tmp.path())) ++entries;
  EXPECT_EQ(entries, 1u);
}

TEST(WriteFiles, NamesInSubFoldersAreCreated) {
  test::TempDir tmp;
  const fs::path out = tmp / "out";
  write_files(out.string(), {{"figures/a.svg", "<svg/>"}});
  EXPECT_EQ(test::read_text(out / "figures" / "a.svg"), "<svg/>");
  write_files(out.string(), {{"figures/b.svg", "<svg/>"}});  // into the existing folder
  EXPECT_TRUE(fs::exists(out / "figures" / "a.svg"));
  EXPECT_TRUE(fs::exists(out / "figures" / "b.svg"));
}

TEST(WriteFiles, AFailureMidwayLeavesNoOutputFolder) {
  test::TempDir tmp;
  const fs::path out = tmp / "out";
  // A name that cannot be created inside the staging folder (its folder would be a file written
  // just before).
  EXPECT_THROW(write_files(out.string(), {{"ok.txt", "1"}, {"ok.txt/sub.txt", "2"}}), InputError);
  EXPECT_FALSE(fs::exists(out));
  std::size_t entries = 0;
  for ([[maybe_unused]] const auto& e : fs::directory_iterator(tmp.path())) ++entries;
  EXPECT_EQ(entries, 0u) << "staging folder left behind";
}

}  // namespace
}  // namespace keypose::report
