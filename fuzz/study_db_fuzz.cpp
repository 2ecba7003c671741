// libFuzzer target: a study's votes database (SQLite) as `keypose study results --db FILE` reads
// it: the study id stored in it, the Store opened on the existing file, every vote and
// participant, the progress, and the summary in text and JSON. SQLite itself is fuzzed upstream;
// this is about what our schema checks and row readers let through.
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "fuzz_support.hpp"
#include "keypose/error.hpp"
#include "keypose/study/results.hpp"
#include "keypose/study/store.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  namespace st = keypose::study;
  namespace fz = keypose::fuzz;
  // A fresh file per input: no -wal or -shm of the previous input's database beside it.
  fz::remove_scratch("votes.sqlite-wal");
  fz::remove_scratch("votes.sqlite-shm");
  const std::string path = fz::write_scratch("votes.sqlite", fz::bytes(data, size));
  try {
    const std::string id = st::Store::study_id_of(path);
    const st::Store store(path, id, st::OpenMode::existing);
    const std::vector<st::Vote> votes = store.all_votes();
    (void)store.participants();
    (void)store.progress();
    std::vector<std::string> conditions;
    for (const st::Vote& v : votes) {
      for (const std::string& c : {v.condition_a, v.condition_b}) {
        bool seen = false;
        for (const std::string& k : conditions) seen = seen || k == c;
        if (!seen) conditions.push_back(c);
      }
    }
    if (conditions.size() < 2) conditions = {"keypose", "uniform"};
    conditions.resize(2);  // summarise compares two; votes on others are InputErrors
    const st::Summary summary = st::summarise(votes, conditions, {});
    (void)st::results_text(summary);
    (void)st::results_json(summary);
    (void)st::votes_csv(votes);
  } catch (const keypose::InputError&) {
  }
  return 0;
}
