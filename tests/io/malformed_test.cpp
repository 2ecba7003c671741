// The crafted malformed inputs of tests/data/malformed/ (written by make_malformed.py there): each
// file, read as `keypose analyze` reads it, is an InputError naming the file whose message holds
// the text its line of expected.tsv gives — truncated at each section, lying counts, NaN/Inf,
// negative rates, gigantic dimensions, a wrong processor flag, binary junk with a valid extension.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "keypose/audio/decode.hpp"
#include "keypose/error.hpp"
#include "keypose/io/motion_file.hpp"

namespace keypose::io {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

struct MalformedCase {
  std::string file;      // relative to tests/data/malformed
  std::string expected;  // a part of the message
};

const fs::path& malformed_dir() {
  static const fs::path dir = fs::path(KEYPOSE_SOURCE_DIR) / "tests" / "data" / "malformed";
  return dir;
}

std::vector<MalformedCase> read_table() {
  std::ifstream in(malformed_dir() / "expected.tsv");
  std::vector<MalformedCase> cases;
  for (std::string line; std::getline(in, line);) {
    if (line.empty() || line.front() == '#') continue;
    const auto tab = line.find('\t');
    if (tab == std::string::npos) {
      ADD_FAILURE() << "expected.tsv: a line without a tab: " << line;
      continue;
    }
    cases.push_back({line.substr(0, tab), line.substr(tab + 1)});
  }
  return cases;
}

TEST(Malformed, EveryCraftedFileIsAnInputErrorNamingItAndWhere) {
  const std::vector<MalformedCase> cases = read_table();
  // make_malformed.py writes 58 cases: a table that lost some fails here.
  ASSERT_EQ(cases.size(), 58u);
  for (const MalformedCase& c : cases) {
    SCOPED_TRACE(c.file);
    const fs::path path = malformed_dir() / c.file;
    ASSERT_TRUE(fs::exists(path));
    // An AMC's error may be its ASF's (beside it, in the case's folder); a dance folder's names
    // the JSON file in it.
    const fs::path named = c.file.rfind("amc/", 0) == 0 ? path.parent_path() : path;
    try {
      if (c.file.rfind("audio/", 0) == 0) {
        (void)audio::read_mono(path.string());
      } else {
        (void)read_motion(path.string());
      }
      ADD_FAILURE() << "no error";
    } catch (const InputError& e) {
      EXPECT_THAT(e.what(), HasSubstr(named.string()));
      EXPECT_THAT(e.what(), HasSubstr(c.expected));
    }
  }
}

}  // namespace
}  // namespace keypose::io
