// The size limits of the readers (docs/formats.md, "Limits"): a file past its kind's limit is an
// InputError naming the file, its size and the limit, before anything is allocated for it. The
// files are sparse (their size without their bytes on disk); where the filesystem cannot make
// one, the test says so and skips.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cstdint>
#include <filesystem>
#include <string>

#include "keypose/beat/evaluate.hpp"
#include "keypose/error.hpp"
#include "keypose/io/dance_folder.hpp"
#include "keypose/io/motion_file.hpp"
#include "keypose/pause/weights.hpp"
#include "support/test_data.hpp"

namespace keypose {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;
using test::TempDir;
using test::write_text;

constexpr std::uint64_t kGiB = std::uint64_t{1} << 30;

// A file of `size` bytes that takes no room: true when the filesystem made it sparse.
bool sparse_file(const fs::path& p, std::uint64_t size) {
  write_text(p, "");
  std::error_code ec;
  fs::resize_file(p, size, ec);
  return !ec && fs::file_size(p) == size;
}

TEST(ReadLimits, AMotionFilePastFourGibibytesIsRefusedByItsSize) {
  TempDir tmp;
  for (const char* name : {"big.c3d", "big.trc", "big.bvh", "big.csv"}) {
    const fs::path p = tmp / name;
    if (!sparse_file(p, 4 * kGiB + 1)) GTEST_SKIP() << "SKIPPED: no sparse files here";
    EXPECT_THAT(test::input_error([&] { (void)io::read_motion(p.string()); }),
                HasSubstr(p.string() + ": 4294967297 bytes, more than keypose reads in a motion file "
                                       "(4096 MiB; docs/formats.md, \"Limits\")"));
    fs::remove(p);
  }
}

TEST(ReadLimits, ADanceFoldersJsonPastOneGibibyteIsRefused) {
  TempDir tmp;
  const fs::path dir = tmp / "dance";
  fs::create_directories(dir);
  write_text(dir / "config.json", "{\"fps\": 60}");
  if (!sparse_file(dir / "skeletons.json", kGiB + 1)) GTEST_SKIP() << "SKIPPED: no sparse files here";
  EXPECT_THAT(test::input_error([&] { (void)io::read_dance_folder(dir.string()); }),
              HasSubstr("skeletons.json: 1073741825 bytes, more than keypose reads in a dance folder's "
                        "JSON file (1024 MiB"));
}

TEST(ReadLimits, SmallFilesPastAQuarterGibibyteAreRefused) {
  TempDir tmp;
  const fs::path w = tmp / "weights.txt";
  const fs::path b = tmp / "beats.txt";
  if (!sparse_file(w, kGiB / 4 + 1) || !sparse_file(b, kGiB / 4 + 1)) {
    GTEST_SKIP() << "SKIPPED: no sparse files here";
  }
  EXPECT_THAT(test::input_error([&] { (void)pause::read_weights(w.string(), {"A"}); }),
              HasSubstr(w.string() + ": 268435457 bytes, more than keypose reads in a settings, "
                                     "skeleton, annotation or list file (256 MiB"));
  EXPECT_THAT(test::input_error([&] { (void)beat::read_beat_annotations(b.string()); }),
              HasSubstr(b.string() + ": 268435457 bytes"));
}

TEST(ReadLimits, AFileAtTheLimitIsStillRead) {
  // The limit is inclusive: a weights file of exactly 256 MiB is read (and refused for what it
  // holds, NUL bytes, not for its size).
  TempDir tmp;
  const fs::path w = tmp / "weights.txt";
  if (!sparse_file(w, kGiB / 4)) GTEST_SKIP() << "SKIPPED: no sparse files here";
  const std::string e = test::input_error([&] { (void)pause::read_weights(w.string(), {"A"}); });
  EXPECT_THAT(e, ::testing::Not(HasSubstr("more than keypose reads")));
  EXPECT_THAT(e, HasSubstr(w.string()));
}

}  // namespace
}  // namespace keypose
