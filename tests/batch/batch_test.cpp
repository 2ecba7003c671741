// keypose::batch: discovery and pairing, the manifest, the run (failure isolation, resume, force,
// staging left by a killed run, jobs), merge, and the aggregation against hand-computed values.
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <limits>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "keypose/batch/items.hpp"
#include "keypose/batch/progress.hpp"
#include "keypose/batch/run.hpp"
#include "keypose/batch/summary.hpp"
#include "keypose/demo/synth.hpp"
#include "keypose/error.hpp"
#include "support/test_data.hpp"

namespace keypose::batch {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;
using ::testing::Not;
using test::TempDir;

// Writes a file, making its folders.
void write_text(const fs::path& path, const std::string& text) {
  fs::create_directories(path.parent_path());
  test::write_text(path, text);
}

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
// Sums of a handful of doubles: exact to a few ulps.
constexpr double kSumTol = 1e-12;

std::map<std::string, Item> by_name(const std::vector<Item>& items) {
  std::map<std::string, Item> m;
  for (const auto& it : items) m[it.name] = it;
  return m;
}

// --------------------------------------------------------------------------------------------
// Discovery

TEST(BatchDiscover, PairsSongsByStemAndSkipsWhatIsNotInput) {
  TempDir tmp;
  const fs::path in = tmp / "in";
  write_text(in / "DANCE_1" / "skeletons.json", "{}");
  write_text(in / "DANCE_1" / "inner.csv", "x");  // inside a dance folder: not an item
  write_text(in / "x.c3d", "");
  write_text(in / "x.mp3", "");
  write_text(in / "x.wav", "");  // .wav is preferred to .mp3
  write_text(in / "y.BVH", "");
  write_text(in / "y.MP3", "");  // extensions match whatever their case
  write_text(in / "sub" / "x.c3d", "");  // collides with x.c3d
  write_text(in / "sub" / "z.trc", "");  // no song
  write_text(in / "sub" / "deeper" / "w.amc", "");
  write_text(in / "sub" / "deeper" / "w.flac", "");
  write_text(in / "notes.txt", "");
  write_text(in / ".hidden" / "q.c3d", "");
  write_text(in / "prev" / "result.json", "{}");  // an analysis's output
  write_text(in / "prev" / "energy.csv", "");
  write_text(in / "out" / "k.csv", "");  // the batch's own output folder
  fs::create_directory_symlink(in / "sub", in / "link");  // followed: the same folder as sub

  DiscoverOptions o;
  o.exclude.push_back((in / "out").string());
  const Discovery d = discover_items(in.string(), o);
  ASSERT_EQ(d.skipped.size(), 1U);
  EXPECT_EQ(d.skipped[0].path, (in / "link").string());
  EXPECT_EQ(d.skipped[0].reason, "duplicate target: " + fs::canonical(in / "sub").string() +
                                     " is already searched, as " + (in / "sub").string());
  const auto& items = d.items;
  std::vector<std::string> names;
  for (const auto& it : items) names.push_back(it.name);
  // The exact set and order (sorted by name): names collide → relative path; unique ones keep the stem.
  EXPECT_EQ(names, (std::vector<std::string>{"DANCE_1", "sub__x.c3d", "w", "x.c3d", "y", "z"}));
  const auto m = by_name(items);
  EXPECT_EQ(m.at("DANCE_1").motion, (in / "DANCE_1").string());
  EXPECT_EQ(m.at("DANCE_1").audio, "");
  EXPECT_EQ(m.at("x.c3d").audio, (in / "x.wav").string());
  EXPECT_EQ(m.at("sub__x.c3d").audio, "");
  EXPECT_EQ(m.at("y").audio, (in / "y.MP3").string());
  EXPECT_EQ(m.at("z").audio, "");
  EXPECT_EQ(m.at("w").audio, (in / "sub" / "deeper" / "w.flac").string());

  DiscoverOptions flat = o;
  flat.recursive = false;
  std::vector<std::string> top;
  for (const auto& it : discover(in.string(), flat)) top.push_back(it.name);
  EXPECT_EQ(top, (std::vector<std::string>{"DANCE_1", "x", "y"}));
}

TEST(BatchDiscover, StillCollidingNamesGetANumberInPathOrder) {
  TempDir tmp;
  const fs::path in = tmp / "in";
  write_text(in / "a__b" / "x.c3d", "");  // both become a__b__x.c3d
  write_text(in / "a" / "b" / "x.c3d", "");
  const auto items = discover(in.string());
  ASSERT_EQ(items.size(), 2U);
  EXPECT_EQ(items[0].name, "a__b__x.c3d");
  EXPECT_EQ(items[0].motion, (in / "a" / "b" / "x.c3d").string());  // "a/b/x.c3d" < "a__b/x.c3d"
  EXPECT_EQ(items[1].name, "a__b__x.c3d~2");
  EXPECT_EQ(items[1].motion, (in / "a__b" / "x.c3d").string());
}

TEST(BatchDiscover, AFolderThatIsADanceFolderIsOneItem) {
  TempDir tmp;
  write_text(tmp / "D" / "skeletons.json", "{}");
  const auto items = discover((tmp / "D").string());
  ASSERT_EQ(items.size(), 1U);
  EXPECT_EQ(items[0].name, "D");
}

// Issue 20: a dataset linked into a working folder is ordinary. Links are followed; a loop, a
// second link to the same place and a link to nothing are skipped, each named with its reason.
TEST(BatchDiscover, SymbolicLinksAreFollowedAndWhatIsSkippedIsNamed) {
  TempDir tmp;
  const fs::path data = tmp / "data", in = tmp / "in", out = tmp / "out";
  write_text(data / "DANCE_A" / "skeletons.json", "{}");
  write_text(data / "DANCE_B" / "skeletons.json", "{}");
  write_text(data / "takes" / "t.c3d", "");
  write_text(data / "takes" / "t.wav", "");
  write_text(in / "sub" / "keep.bvh", "");
  write_text(out / "summary.csv", "");
  fs::create_directory_symlink(data / "DANCE_A", in / "A");
  fs::create_directory_symlink(data / "DANCE_B", in / "B");
  fs::create_directory_symlink(data / "DANCE_A", in / "A_again");  // the same dance twice
  fs::create_directory_symlink(in, in / "loop");                   // the folder itself
  fs::create_directory_symlink("..", in / "sub" / "up");           // its parent, relatively
  fs::create_directory_symlink(tmp / "nowhere", in / "dangling");
  fs::create_symlink(in / "ping", in / "pong");                   // two links that lead to
  fs::create_symlink(in / "pong", in / "ping");                   // each other
  fs::create_symlink(data / "takes" / "t.c3d", in / "take.c3d");  // a link to a file
  fs::create_symlink(data / "takes" / "t.c3d", in / "take_again.c3d");
  fs::create_directory_symlink(out, in / "results");           // the batch's own output
  fs::create_directory_symlink(data / "takes", in / "takes");  // a folder of takes

  DiscoverOptions o;
  o.exclude.push_back(out.string());
  const Discovery d = discover_items(in.string(), o);
  std::vector<std::string> names;
  for (const auto& it : d.items) names.push_back(it.name);
  // t.c3d is met first through the file link take.c3d (links are followed in name order).
  EXPECT_EQ(names, (std::vector<std::string>{"A", "B", "keep", "take"}));
  const auto m = by_name(d.items);
  EXPECT_EQ(m.at("A").motion, (in / "A").string());
  EXPECT_EQ(m.at("take").motion, (in / "take.c3d").string());

  std::map<std::string, std::string> why;
  for (const auto& s : d.skipped) why[fs::path(s.path).lexically_relative(in).string()] = s.reason;
  const std::string real_a = fs::canonical(data / "DANCE_A").string();
  const std::string real_t = fs::canonical(data / "takes" / "t.c3d").string();
  EXPECT_EQ(why["A_again"],
            "duplicate target: " + real_a + " is already an item, found as " + (in / "A").string());
  EXPECT_EQ(why["loop"], "link loop: it leads to " + fs::canonical(in).string() +
                             ", a folder that holds the link");
  EXPECT_EQ(why["sub/up"], "link loop: it leads to " + fs::canonical(in).string() +
                               ", a folder that holds the link");
  EXPECT_EQ(why["dangling"],
            "dangling link: its target " + (tmp / "nowhere").string() + " does not exist");
  EXPECT_THAT(why["ping"], HasSubstr("link loop: links that lead to each other"));
  EXPECT_THAT(why["pong"], HasSubstr("link loop: links that lead to each other"));
  EXPECT_EQ(why["take_again.c3d"], "duplicate target: " + real_t +
                                       " is already an item, found as " +
                                       (in / "take.c3d").string());
  EXPECT_EQ(why["results"],
            "it leads to an excluded folder (the batch's --out): " + fs::canonical(out).string());
  // takes/t.c3d: already an item through the file link.
  EXPECT_EQ(why["takes/t.c3d"], "duplicate target: " + real_t + " is already an item, found as " +
                                    (in / "take.c3d").string());
  EXPECT_EQ(d.skipped.size(), 9U);
  // discover() gives the same items.
  EXPECT_EQ(discover(in.string(), o).size(), d.items.size());
}

// A folder reached both directly and through a link is taken at its real place, whatever the
// names' order; --no-recursive still takes linked dance folders (they are items, not searched).
TEST(BatchDiscover, RealFoldersWinOverLinksToThem) {
  TempDir tmp;
  const fs::path in = tmp / "in";
  write_text(in / "real" / "DANCE_C" / "skeletons.json", "{}");
  write_text(tmp / "elsewhere" / "DANCE_D" / "skeletons.json", "{}");
  fs::create_directory_symlink(in / "real" / "DANCE_C", in / "a_link");  // sorts before "real"
  fs::create_directory_symlink(tmp / "elsewhere" / "DANCE_D", in / "D");
  const Discovery d = discover_items(in.string());
  ASSERT_EQ(d.items.size(), 2U);
  EXPECT_EQ(d.items[0].name, "D");
  EXPECT_EQ(d.items[1].name, "DANCE_C");
  EXPECT_EQ(d.items[1].motion, (in / "real" / "DANCE_C").string());
  ASSERT_EQ(d.skipped.size(), 1U);
  EXPECT_EQ(d.skipped[0].path, (in / "a_link").string());
  EXPECT_THAT(d.skipped[0].reason, HasSubstr("found as " + (in / "real" / "DANCE_C").string()));
  DiscoverOptions flat;
  flat.recursive = false;
  const Discovery top = discover_items(in.string(), flat);
  ASSERT_EQ(top.items.size(), 2U);  // a_link (DANCE_C is not searched for) and D
  EXPECT_EQ(top.items[0].name, "D");
  EXPECT_EQ(top.items[1].name, "a_link");
  EXPECT_TRUE(top.skipped.empty());
}

// The shared dances linked one by one into a working folder: the same items as the folder itself.
TEST(BatchDiscover, LinkedSharedDancesAreTheSameItems) {
  KEYPOSE_REQUIRE_SHARED(dances, "dance");
  TempDir tmp;
  const auto direct = discover(dances.string());
  ASSERT_FALSE(direct.empty());
  for (const auto& it : direct) fs::create_directory_symlink(it.motion, tmp / it.name);
  const Discovery linked = discover_items(tmp.path().string());
  ASSERT_EQ(linked.items.size(), direct.size());
  for (std::size_t k = 0; k < direct.size(); ++k) {
    EXPECT_EQ(linked.items[k].name, direct[k].name);
    EXPECT_EQ(fs::canonical(linked.items[k].motion), fs::canonical(direct[k].motion));
  }
  EXPECT_TRUE(linked.skipped.empty());
}

TEST(BatchDiscover, NotAFolderIsAnInputError) {
  TempDir tmp;
  EXPECT_THAT(test::input_error([&] { discover((tmp / "nope").string()); }), HasSubstr("nope: not a folder"));
}

// --------------------------------------------------------------------------------------------
// Manifest

TEST(BatchManifest, ReadsColumnsInAnyOrderQuotesCommentsAndRelativePaths) {
  TempDir tmp;
  const fs::path m = tmp / "m" / "items.csv";
  write_text(m,
             "# a comment\n"
             "motion,name,audio,audio_offset_s,rate_hz,asf\n"
             "\n"
             "a/walk.c3d,walk,a/walk.wav,1.5,,\n"
             "\"/abs/with,comma.bvh\",\"q\"\"x\",,,120,\n"
             "  b/DANCE_2 , ,,,,\n"
             "c/run.amc,run,/s.mp3,,60,c/run.asf\r\n");
  // "q\"x" is not a valid name: the line is reported.
  EXPECT_THAT(test::input_error([&] { read_manifest(m.string()); }), HasSubstr(m.string() + ":5: item name 'q\"x'"));
  write_text(m,
             "# a comment\n"
             "motion,name,audio,audio_offset_s,rate_hz,asf\n"
             "\n"
             "a/walk.c3d,walk,a/walk.wav,1.5,,\n"
             "\"/abs/with,comma.bvh\",\"q.x\",,,120,\n"
             "  b/DANCE_2 , ,,,,\n"
             "c/run.amc,run,/s.mp3,,60,c/run.asf\r\n");
  const auto items = read_manifest(m.string());
  ASSERT_EQ(items.size(), 4U);
  const fs::path base = tmp / "m";
  EXPECT_EQ(items[0].name, "walk");
  EXPECT_EQ(items[0].motion, (base / "a/walk.c3d").string());
  EXPECT_EQ(items[0].audio, (base / "a/walk.wav").string());
  ASSERT_TRUE(items[0].audio_offset_s.has_value());
  EXPECT_EQ(*items[0].audio_offset_s, 1.5);
  EXPECT_FALSE(items[0].rate_hz.has_value());
  EXPECT_EQ(items[0].origin, m.string() + ":4");
  EXPECT_EQ(items[1].motion, "/abs/with,comma.bvh");
  EXPECT_EQ(items[1].name, "q.x");
  EXPECT_EQ(*items[1].rate_hz, 120.0);
  EXPECT_EQ(items[2].name, "DANCE_2");  // empty name: the motion's folder name
  EXPECT_EQ(items[2].motion, (base / "b/DANCE_2").string());
  EXPECT_EQ(items[3].asf, (base / "c/run.asf").string());
  EXPECT_EQ(items[3].audio, "/s.mp3");

  // manifest_csv → read_manifest: the same items.
  const fs::path again = tmp / "again.csv";
  write_text(again, manifest_csv(items));
  const auto back = read_manifest(again.string());
  ASSERT_EQ(back.size(), items.size());
  for (std::size_t i = 0; i < items.size(); ++i) {
    EXPECT_EQ(back[i].name, items[i].name);
    EXPECT_EQ(back[i].motion, items[i].motion);
    EXPECT_EQ(back[i].audio, items[i].audio);
    EXPECT_EQ(back[i].audio_offset_s, items[i].audio_offset_s);
    EXPECT_EQ(back[i].rate_hz, items[i].rate_hz);
    EXPECT_EQ(back[i].asf, items[i].asf);
  }
}

// Issue 23, item 11: Excel's "CSV UTF-8" starts with a byte-order mark, which made the header
// "unknown column '\xEF\xBB\xBFmotion'".
TEST(BatchManifest, AByteOrderMarkIsSkipped) {
  TempDir tmp;
  const fs::path m = tmp / "items.csv";
  write_text(m, "\xEF\xBB\xBFmotion,name\r\na/walk.c3d,walk\r\n");
  const auto items = read_manifest(m.string());
  ASSERT_EQ(items.size(), 1U);
  EXPECT_EQ(items[0].name, "walk");
}

// Issue 23, item 17: `--merge A A` said that an item of A "is also in" A, as if two runs shared it.
TEST(BatchMerge, AFolderGivenTwiceIsSaidSo) {
  TempDir tmp;
  fs::create_directories(tmp / "run");
  try {
    (void)collect({(tmp / "run").string(), (tmp / "run" / "." ).string()});
    ADD_FAILURE() << "a folder given twice was merged";
  } catch (const OptionError& e) {
    EXPECT_THAT(e.what(), HasSubstr("is given twice"));
    EXPECT_THAT(e.what(), HasSubstr("merge: "));
  }
}

TEST(BatchManifest, EveryErrorNamesTheFileAndLine) {
  TempDir tmp;
  const fs::path m = tmp / "bad.csv";
  const std::string f = m.string();
  const auto err = [&](const std::string& text) {
    write_text(m, text);
    return test::input_error([&] { read_manifest(f); });
  };
  EXPECT_THAT(err("name,motion,tempo\n"), HasSubstr(f + ":1: unknown column 'tempo'"));
  EXPECT_THAT(err("# c\nname,motion,name\n"), HasSubstr(f + ":2: column 'name' given twice"));
  EXPECT_THAT(err("name,audio\n"), HasSubstr(f + ":1: the header has no 'motion' column"));
  EXPECT_THAT(err("name,motion\na,x.c3d\nb,y.c3d,extra\n"), HasSubstr(f + ":3: expected 2 fields"));
  EXPECT_THAT(err("name,motion,rate_hz\na,x.c3d,12x\n"),
              HasSubstr(f + ":2: column 'rate_hz': expected a number, found '12x'"));
  EXPECT_THAT(err("name,motion,audio_offset_s\na,x.c3d,nan\n"), HasSubstr(f + ":2: column 'audio_offset_s'"));
  EXPECT_THAT(err("name,motion\na,x.c3d\n\n# gap\na,y.c3d\n"),
              HasSubstr(f + ":5: item name 'a' already used on line 2"));
  EXPECT_THAT(err("name,motion\na b,x.c3d\n"), HasSubstr(f + ":2: item name 'a b'"));
  EXPECT_THAT(err("name,motion\n.a,x.c3d\n"), HasSubstr(f + ":2: item name '.a' starts with '.'"));
  EXPECT_THAT(err("name,motion\nsummary.csv,x.c3d\n"), HasSubstr(f + ":2: item name 'summary.csv'"));
  EXPECT_THAT(err("name,motion\na,\n"), HasSubstr(f + ":2: the motion field is empty"));
  EXPECT_THAT(err("name,motion\na,\"x.c3d\n"), HasSubstr(f + ":2: a quoted field is not closed"));
  EXPECT_THAT(err("# only a comment\n"), HasSubstr(f + ": empty manifest"));
  // FuzzRegression (manifest): a line break inside a quoted path lost its CR when the manifest
  // was written and read again; control characters are not paths.
  EXPECT_THAT(err("name,motion\na,\"x\r\r\ny.c3d\"\n"),
              HasSubstr(f + ":2: the motion field holds a control character (byte 0x0D): not a path"));
  EXPECT_THAT(err(std::string("motion,audio\nx.c3d,s\0ng.wav\n", 28)),
              HasSubstr(f + ":2: the audio field holds a control character (byte 0x00)"));
  write_text(m, "motion\n\"a\tb.c3d\"\n");  // a tab is a character of some paths
  EXPECT_NO_THROW(read_manifest(f));
  EXPECT_THAT(test::input_error([&] { read_manifest((tmp / "missing.csv").string()); }), HasSubstr("missing.csv: no such file"));
}

// --------------------------------------------------------------------------------------------
// Statistics, by hand

TEST(BatchStats, KnownSampleAgainstHandComputedValues) {
  // {4, 1, 3, 2, NaN}: n = 4, mean 2.5, sample variance (2.25 + .25 + .25 + 2.25) / 3 = 5/3,
  // type-7 quartiles at h = 0.75, 1.5, 2.25 of the sorted 1 2 3 4: 1.75, 2.5, 3.25.
  const Stats s = stats({4.0, 1.0, 3.0, 2.0, kNaN});
  EXPECT_EQ(s.n, 4U);
  EXPECT_DOUBLE_EQ(s.mean, 2.5);
  EXPECT_NEAR(s.std, std::sqrt(5.0 / 3.0), kSumTol);
  EXPECT_DOUBLE_EQ(s.q1, 1.75);
  EXPECT_DOUBLE_EQ(s.median, 2.5);
  EXPECT_DOUBLE_EQ(s.q3, 3.25);
  EXPECT_EQ(s.min, 1.0);
  EXPECT_EQ(s.max, 4.0);
  const Stats one = stats({7.0});
  EXPECT_EQ(one.median, 7.0);
  EXPECT_TRUE(std::isnan(one.std));
  EXPECT_TRUE(std::isnan(stats({}).mean));
}

TEST(BatchStats, HistogramBinsAlignOnTheWidth) {
  const auto bins = histogram({101.0, 104.9, 105.0, 119.0, kNaN, 120.0}, 5.0);
  ASSERT_EQ(bins.size(), 5U);  // [100,105) [105,110) [110,115) [115,120) [120,125)
  EXPECT_EQ(bins[0].lo, 100.0);
  EXPECT_EQ(bins[0].count, 2U);
  EXPECT_EQ(bins[1].count, 1U);
  EXPECT_EQ(bins[2].count, 0U);
  EXPECT_EQ(bins[3].count, 1U);
  EXPECT_EQ(bins[4].lo, 120.0);
  EXPECT_EQ(bins[4].count, 1U);
  EXPECT_TRUE(histogram({kNaN}, 5.0).empty());
  EXPECT_THROW(histogram({1.0}, 0.0), OptionError);
}

ItemRecord record(const std::string& name, double rho1, double dk, double du, double tempo) {
  ItemRecord r;
  r.name = name;
  r.status = "ok";
  for (std::size_t d = 0; d < 5; ++d) {
    r.rho_keypose[d] = rho1 + 0.01 * static_cast<double>(d);
    r.rho_uniform[d] = rho1 - 0.1 + 0.01 * static_cast<double>(d);
  }
  r.error_keypose_m = dk;
  r.error_uniform_m = du;
  r.error_ratio = (du - dk) / dk;
  r.tempo_bpm = tempo;
  return r;
}

TEST(BatchAggregate, Table1OverRecordsMatchesHandComputedValues) {
  std::vector<ItemRecord> rs = {record("a", 0.5, 10.0, 12.0, 100.0), record("b", 0.7, 20.0, 30.0, 120.0),
                                record("c", 0.6, 8.0, 6.0, 98.0)};
  ItemRecord fewer = record("d", 0.0, 1.0, 1.0, 130.0);  // no bases: counts for tempo only
  for (auto& v : fewer.rho_keypose) v = kNaN;
  for (auto& v : fewer.rho_uniform) v = kNaN;
  fewer.error_keypose_m = fewer.error_uniform_m = fewer.error_ratio = kNaN;
  rs.push_back(fewer);
  ItemRecord bad;
  bad.name = "e";
  bad.status = "failed";
  bad.error = "e.c3d: broken";
  rs.push_back(bad);

  const Corpus c = aggregate(rs);
  EXPECT_EQ(c.items, 5U);
  EXPECT_EQ(c.ok, 4U);
  EXPECT_EQ(c.failed, 1U);
  EXPECT_EQ(c.with_bases, 3U);
  // ρ_keypose(1) = {0.5, 0.7, 0.6}: mean 0.6, std 0.1, median 0.6, Q1 0.55, Q3 0.65.
  EXPECT_NEAR(c.rho_keypose[0].mean, 0.6, kSumTol);
  EXPECT_NEAR(c.rho_keypose[0].std, 0.1, kSumTol);
  EXPECT_NEAR(c.rho_keypose[0].q1, 0.55, kSumTol);
  EXPECT_NEAR(c.rho_keypose[0].q3, 0.65, kSumTol);
  EXPECT_NEAR(c.rho_keypose[4].mean, 0.64, kSumTol);
  EXPECT_NEAR(c.rho_uniform[0].mean, 0.5, kSumTol);
  // Ratios: 0.2, 0.5, −0.25: mean 0.15, sorted −0.25 0.2 0.5 → median 0.2, Q1 −0.025, Q3 0.35.
  EXPECT_NEAR(c.error_ratio.mean, 0.15, kSumTol);
  EXPECT_NEAR(c.error_ratio.median, 0.2, kSumTol);
  EXPECT_NEAR(c.error_ratio.q1, -0.025, kSumTol);
  EXPECT_NEAR(c.error_ratio.q3, 0.35, kSumTol);
  EXPECT_NEAR(c.error_ratio.std, std::sqrt((0.0025 + 0.1225 + 0.16) / 2.0), kSumTol);
  EXPECT_EQ(c.keypose_better, 2U);
  EXPECT_EQ(c.tempo_bpm.n, 4U);
  EXPECT_NEAR(c.tempo_bpm.median, 110.0, kSumTol);
  ASSERT_EQ(c.tempo_histogram.size(), 8U);  // [95,100) … [130,135)
  EXPECT_EQ(c.tempo_histogram.front().lo, 95.0);
  EXPECT_EQ(c.tempo_histogram.front().count, 1U);

  const auto j = nlohmann::json::parse(summary_json(rs));
  EXPECT_EQ(j["counts"]["failed"], 1);
  EXPECT_EQ(j["failures"][0]["name"], "e");
  EXPECT_NEAR(j["corpus"]["error_ratio"]["mean"].get<double>(), 0.15, kSumTol);
  EXPECT_TRUE(j["items"][3]["rho_keypose"][0].is_null());
  const std::string html = corpus_html(rs, "t <&>");
  EXPECT_THAT(html, HasSubstr("t &lt;&amp;&gt;"));
  EXPECT_THAT(html, HasSubstr("60.0 % ± 10.0 %"));
  EXPECT_THAT(html, HasSubstr("id=\"tempo-histogram\""));
  EXPECT_THAT(html, HasSubstr("e.c3d: broken"));
  // Self-contained: nothing loaded from elsewhere (the SVG namespace URI is a name, not a link).
  for (const char* link : {"src=", "href=", "<link", "<script", "@import", "url("}) {
    EXPECT_THAT(html, Not(HasSubstr(link))) << link;
  }
  EXPECT_THAT(html, HasSubstr("<tr class=\"failed\"><td class=\"l\">e</td><td class=\"l\">failed</td><td>–</td>"));
}

TEST(BatchProgress, PlainLinesAndTheTerminalLine) {
  char* buf = nullptr;
  std::size_t len = 0;
  std::FILE* mem = open_memstream(&buf, &len);
  ASSERT_NE(mem, nullptr);
  {
    Progress p(mem, false, 3);
    ItemRecord ok;
    ok.name = "a";
    ok.status = "ok";
    ok.wall_s = 2.0;
    p.item_done(ok);
    ItemRecord bad;
    bad.name = "b";
    bad.status = "failed";
    bad.error = "b.c3d: byte 12: bad header";
    p.item_done(bad);
    p.finish();
    const auto later = Progress::Clock::now() + std::chrono::seconds(100);
    EXPECT_THAT(p.line(later), HasSubstr("2/3  1 failed"));
    EXPECT_GT(p.eta_s(later), 0.0);
  }
  std::fclose(mem);
  const std::string out(buf, len);
  std::free(buf);
  EXPECT_EQ(out, "[1/3] ok a (2.0 s)\n[2/3] failed b: b.c3d: byte 12: bad header\n");
  EXPECT_EQ(clock_text(65), "1:05");
  EXPECT_EQ(clock_text(3723), "1:02:03");
}

// --------------------------------------------------------------------------------------------
// Runs on a corpus of demo dances and one broken file

constexpr double kDemoDurationS = 20.0;

class BatchRun : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new TempDir();
    const fs::path in = corpus();
    for (int k = 0; k < 3; ++k) {
      demo::DemoOptions o;
      o.duration_s = kDemoDurationS;
      o.seed = 100 + static_cast<std::uint64_t>(k);
      o.tempo_bpm = 100.0 + 12.0 * k;
      demo::write_demo_dance((in / ("demo" + std::to_string(k))).string(), o);
    }
    write_text(in / "broken.c3d", "this is not a C3D file at all, not even 512 bytes");
    write_text(in / "broken.wav", "nor a song");
  }
  static void TearDownTestSuite() {
    delete dir_;
    dir_ = nullptr;
  }
  static fs::path corpus() { return dir_->path() / "corpus"; }
  static RunOptions options(const fs::path& out, std::size_t jobs) {
    RunOptions o;
    o.out_dir = out.string();
    o.jobs = jobs;
    o.outputs.html = false;  // the numbers are what is compared
    return o;
  }
  // summary.csv without the columns that depend on the run (resumed, wall_s).
  static std::string stable_csv(std::vector<ItemRecord> rs) {
    for (auto& r : rs) {
      r.resumed = false;
      r.wall_s = 0.0;
    }
    return summary_csv(rs);
  }
  static TempDir* dir_;
};
TempDir* BatchRun::dir_ = nullptr;

TEST_F(BatchRun, BrokenFileFailsTheOthersSucceedThenResumeForceAndChangedOptions) {
  TempDir tmp;
  const fs::path out = tmp / "out";
  const auto items = discover(corpus().string());
  ASSERT_EQ(items.size(), 4U);
  std::vector<std::string> seen;
  RunOptions o = options(out, 2);
  o.on_item = [&](const ItemRecord& r) { seen.push_back(r.name); };
  const auto rs = run(items, o);
  ASSERT_EQ(rs.size(), 4U);
  EXPECT_EQ(seen.size(), 4U);
  EXPECT_EQ(rs[0].name, "broken");
  EXPECT_EQ(rs[0].status, "failed");
  EXPECT_EQ(rs[0].error_kind, "input");
  EXPECT_THAT(rs[0].error, HasSubstr("broken.c3d"));
  for (std::size_t i = 1; i < 4; ++i) {
    EXPECT_EQ(rs[i].name, "demo" + std::to_string(i - 1));
    EXPECT_EQ(rs[i].status, "ok") << rs[i].error;
    EXPECT_FALSE(rs[i].resumed);
    EXPECT_GT(rs[i].keyposes, 1U);
    EXPECT_NEAR(rs[i].duration_s, kDemoDurationS, 0.5);
    EXPECT_TRUE(fs::exists(out / rs[i].name / "result.json"));
    // The record's numbers are result.json's.
    const auto j = nlohmann::json::parse(test::read_text(out / rs[i].name / "result.json"));
    EXPECT_EQ(rs[i].keyposes, j["keyposes"].size());
    EXPECT_EQ(rs[i].rho_keypose[2], j["pca"]["keypose"]["contribution"][2].get<double>());
    EXPECT_EQ(rs[i].error_uniform_m, j["pca"]["uniform"]["error_total_m"].get<double>());
    const double dk = j["pca"]["keypose"]["error_total_m"].get<double>();
    EXPECT_EQ(rs[i].error_ratio, (rs[i].error_uniform_m - dk) / dk);
    EXPECT_EQ(rs[i].tempo_bpm, j["tempo_bpm"].get<double>());
    // The clock and the evidence are result.json's too; a demo dance is beat-locked.
    EXPECT_EQ(rs[i].tempo_music_bpm, j["tempo_music_bpm"].get<double>());
    EXPECT_EQ(rs[i].rate_hz, j["rate_hz"].get<double>());
    EXPECT_EQ(rs[i].sync_applied, j["sync"]["applied"].get<bool>());
    EXPECT_EQ(rs[i].lock_bar, j["sync"]["lock_bar"].get<double>());
    EXPECT_EQ(rs[i].beats_per_bar, j["sync"]["beats_per_bar"].get<std::size_t>());
    EXPECT_EQ(rs[i].evidence_p, j["keypose_evidence"]["p_value"].get<double>());
    EXPECT_EQ(rs[i].chance_share, j["keypose_evidence"]["chance_share"].get<double>());
    EXPECT_TRUE(rs[i].locked);
    // ... and survive the record's round trip.
    const ItemRecord back = read_record((out / rs[i].name / "item.json").string());
    EXPECT_EQ(back.evidence_p, rs[i].evidence_p);
    EXPECT_EQ(back.locked, rs[i].locked);
    EXPECT_EQ(back.lock_beat, rs[i].lock_beat);
    EXPECT_EQ(back.sync_drift_ppm, rs[i].sync_drift_ppm);
  }
  {
    const std::string csv = summary_csv(rs);
    const std::string header = csv.substr(0, csv.find('\n'));
    EXPECT_THAT(header, HasSubstr(",error_ratio,tempo_music_bpm,rate_hz,sync_applied,sync_offset_change_ms,"
                                  "sync_drift_ppm,lock_beat,lock_bar,beats_per_bar,evidence_p,observed_share,"
                                  "chance_share,locked,bas_fact,bas_bailando,keypose_candidate_within_1_frame_share,"
                                  "warnings,wall_s"));
    const std::string html = corpus_html(rs, "t");
    EXPECT_THAT(html, HasSubstr("Beat-locked: 3 of 3 items"));
  }
  EXPECT_TRUE(fs::exists(out / "broken" / "item.json"));
  EXPECT_FALSE(fs::exists(out / "broken" / "result.json"));
  // The inputs' times in item.json are Unix times (ns), what `stat` shows, not the file clock's.
  {
    const auto j = nlohmann::json::parse(test::read_text(out / "demo0" / "item.json"));
    const auto& files = j["inputs"]["files"];
    ASSERT_FALSE(files.empty());
    struct stat st {};
    const std::string path = files[0]["path"].get<std::string>();
    ASSERT_EQ(::stat(path.c_str(), &st), 0) << path;
    const std::int64_t stat_ns = static_cast<std::int64_t>(st.st_mtim.tv_sec) * 1000000000 + st.st_mtim.tv_nsec;
    EXPECT_EQ(files[0]["mtime_ns"].get<std::int64_t>(), stat_ns) << path;
  }
  EXPECT_TRUE(fs::is_empty(out / ".keypose-batch")) << "staging is cleaned up";
  EXPECT_EQ(item_state(items[1], o), ItemState::finished);
  EXPECT_EQ(item_state(items[0], o), ItemState::failed);

  // Rerun: the finished items are skipped, the failed one is retried.
  const auto again = run(items, o);
  EXPECT_FALSE(again[0].resumed);
  for (std::size_t i = 1; i < 4; ++i) EXPECT_TRUE(again[i].resumed) << again[i].name;
  EXPECT_EQ(stable_csv(again), stable_csv(rs));

  // --force reruns everything.
  RunOptions forced = o;
  forced.force = true;
  for (const auto& r : run(items, forced)) EXPECT_FALSE(r.resumed) << r.name;

  // A changed option reruns: the items are "changed", not "finished".
  RunOptions changed = o;
  changed.settings.dim = 2;
  EXPECT_EQ(item_state(items[1], changed), ItemState::changed);
  const auto rerun = run(items, changed);
  for (std::size_t i = 1; i < 4; ++i) {
    EXPECT_FALSE(rerun[i].resumed);
    EXPECT_EQ(rerun[i].dim, 2U);
  }

  // A changed input file (its size or time) reruns too.
  const fs::path config = fs::path(items[1].motion) / "config.json";
  fs::last_write_time(config, fs::last_write_time(config) + std::chrono::seconds(5));
  EXPECT_EQ(item_state(items[1], changed), ItemState::changed);
  EXPECT_EQ(item_state(items[2], changed), ItemState::finished);
}

// Issue 20, "must show": a folder of symbolically linked dance folders (with a loop and a dangling
// link among them) runs every item, with the same results as the real folders.
TEST_F(BatchRun, SymlinkedDanceFoldersRunEveryItem) {
  TempDir tmp;
  const fs::path in = tmp / "linked";
  fs::create_directories(in);
  for (int k = 0; k < 3; ++k) {
    const std::string name = "demo" + std::to_string(k);
    fs::create_directory_symlink(corpus() / name, in / name);
  }
  fs::create_directory_symlink(in, in / "loop");
  fs::create_directory_symlink(tmp / "gone", in / "gone");
  const Discovery d = discover_items(in.string());
  ASSERT_EQ(d.items.size(), 3U);
  ASSERT_EQ(d.skipped.size(), 2U);
  EXPECT_THAT(d.skipped[0].reason, HasSubstr("dangling link"));
  EXPECT_THAT(d.skipped[1].reason, HasSubstr("link loop"));
  const auto rs = run(d.items, options(tmp / "out", 1));
  ASSERT_EQ(rs.size(), 3U);
  std::vector<Item> real;
  for (const auto& it : discover(corpus().string())) {
    if (it.name.rfind("demo", 0) == 0) real.push_back(it);
  }
  const auto direct = run(real, options(tmp / "direct", 1));
  for (const auto& r : rs) EXPECT_EQ(r.status, "ok") << r.name << ": " << r.error;
  std::vector<ItemRecord> a = rs, b = direct;
  for (auto* v : {&a, &b}) {
    for (auto& r : *v) r.motion = r.audio = "";  // the paths differ: through the link or not
  }
  EXPECT_EQ(stable_csv(a), stable_csv(b));
}

TEST_F(BatchRun, KilledRunLeavesNoHalfOutputAndItsStagingIsRemoved) {
  TempDir tmp;
  const fs::path out = tmp / "out";
  const auto items = discover(corpus().string());
  const Item& demo0 = items[1];
  char host[256] = {};
  ASSERT_EQ(::gethostname(host, sizeof host - 1), 0);
  // What a run killed while writing demo0 leaves: its staging folder, half full; no out/demo0.
  // A pid above the kernel's maximum is no live process.
  const fs::path left = out / ".keypose-batch" / ("demo0@new@" + std::string(host) + "@2147483646@0");
  write_text(left / "energy.csv", "time_s,energy");
  // Another host's staging (a shared filesystem) is never touched.
  const fs::path other = out / ".keypose-batch" / "demo1@new@other-host@1@0";
  write_text(other / "energy.csv", "x");
  // A folder without its record is not finished (written by hand, or by something else).
  write_text(out / "demo1" / "result.json", "{}");
  RunOptions o = options(out, 1);
  EXPECT_EQ(item_state(demo0, o), ItemState::missing);
  EXPECT_EQ(item_state(items[2], o), ItemState::missing);
  const auto rs = run({demo0, items[2]}, o);
  EXPECT_EQ(rs[0].status, "ok");
  EXPECT_FALSE(rs[0].resumed);
  EXPECT_FALSE(rs[1].resumed);
  EXPECT_FALSE(fs::exists(left));
  EXPECT_TRUE(fs::exists(other));
  EXPECT_TRUE(fs::exists(out / "demo1" / "item.json"));
  EXPECT_NE(test::read_text(out / "demo1" / "result.json"), "{}");
}

TEST_F(BatchRun, TwoJobsGiveTheSameResultsAsOne) {
  TempDir tmp;
  const auto items = discover(corpus().string());
  const auto one = run(items, options(tmp / "one", 1));
  const auto two = run(items, options(tmp / "two", 2));
  EXPECT_EQ(stable_csv(one), stable_csv(two));
  for (const auto& r : one) {
    if (r.status != "ok") continue;
    EXPECT_EQ(test::read_text(tmp / "one" / r.name / "keyposes.csv"), test::read_text(tmp / "two" / r.name / "keyposes.csv"));
  }
}

TEST_F(BatchRun, MergeOfSplitRunsEqualsOneRun) {
  TempDir tmp;
  const auto items = discover(corpus().string());
  const auto whole = run(items, options(tmp / "whole", 2));
  // Split: items 1 and 3 into A, 2 and 4 into B (as two array tasks with --item would).
  run({items[0], items[2]}, options(tmp / "A", 1));
  run({items[1], items[3]}, options(tmp / "B", 1));
  const auto merged = collect({(tmp / "A").string(), (tmp / "B").string()});
  EXPECT_EQ(stable_csv(merged), stable_csv(whole));
  write_summary(merged, (tmp / "M").string());
  for (const char* f : {"summary.csv", "summary.json", "corpus.html"}) EXPECT_TRUE(fs::exists(tmp / "M" / f)) << f;
  // A name in two of the folders is an error naming both.
  run({items[1]}, options(tmp / "C", 1));
  EXPECT_THAT(test::input_error([&] { collect({(tmp / "A").string(), (tmp / "B").string(), (tmp / "C").string()}); }),
              HasSubstr("is also in"));
}

// --------------------------------------------------------------------------------------------
// Real dances

TEST(BatchShared, EverySharedDanceAnalysesWithTwoJobs) {
  KEYPOSE_REQUIRE_SHARED(dances, "dance");
  TempDir tmp;
  const auto items = discover(dances.string());
  ASSERT_GE(items.size(), 1U);
  RunOptions o;
  o.out_dir = (tmp / "out").string();
  o.jobs = 2;
  o.outputs.html = false;
  const auto rs = run(items, o);
  for (const auto& r : rs) {
    EXPECT_EQ(r.status, "ok") << r.name << ": " << r.error;
    EXPECT_THAT(r.audio, HasSubstr("audio.mp3"));
    // Ballroom: cha-cha, rumba and waltz are between 60 and 200 BPM whatever the metrical level.
    EXPECT_GE(r.tempo_bpm, 60.0);
    EXPECT_LE(r.tempo_bpm, 200.0);
    EXPECT_GT(r.keyposes, 1U);
    EXPECT_TRUE(std::isfinite(r.error_ratio));
  }
  const Corpus c = aggregate(rs);
  EXPECT_EQ(c.with_bases, rs.size());
  write_summary(rs, o.out_dir);
  const auto j = nlohmann::json::parse(test::read_text(tmp / "out" / "summary.json"));
  EXPECT_EQ(j["items"].size(), rs.size());
}

// FuzzRegression (batch_record): a count in item.json beyond what a size holds (1.44e45 frames)
// was converted by nlohmann's get — undefined behaviour. Counts are whole numbers from 0 to 2^53,
// else an InputError naming the file and the field; 12 and 12.0 both read as 12.
TEST(BatchRecord, CountsOutOfRangeAreAnInputErrorNamingTheField) {
  TempDir dir;
  const auto record = [](const std::string& frames) {
    return R"({"name": "a", "status": "ok", "frames": )" + frames +
           R"(, "rho_keypose": [0.1, 0.2, 0.3, 0.4, 0.5], "rho_uniform": [0.1, 0.2, 0.3, 0.4, 0.5],
               "error_keypose_m": 1.0, "error_uniform_m": 1.1, "error_ratio": 0.1, "inputs": null})";
  };
  const fs::path path = dir / "a" / "item.json";
  write_text(path, record("12"));
  EXPECT_EQ(read_record(path.string()).frames, 12U);
  write_text(path, record("12.0"));
  EXPECT_EQ(read_record(path.string()).frames, 12U);
  for (const std::string bad : {"1.44444e45", "-1", "2.5", "18446744073709551615"}) {
    SCOPED_TRACE(bad);
    write_text(path, record(bad));
    const std::string e = test::input_error([&] { (void)read_record(path.string()); });
    EXPECT_THAT(e, HasSubstr(path.string() + ": frames "));
    EXPECT_THAT(e, HasSubstr(": expected a whole number from 0 to 2^53"));
  }
}

}  // namespace
}  // namespace keypose::batch
