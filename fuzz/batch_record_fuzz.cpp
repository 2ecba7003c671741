// libFuzzer target: a batch item record (batch::read_record: DIR/<name>/item.json, read by resume
// and by `keypose batch --merge`), then the corpus summary built from it as --merge builds it
// (summary.csv, summary.json, corpus.html). What it accepts must survive record_json unchanged.
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "fuzz_support.hpp"
#include "keypose/batch/run.hpp"
#include "keypose/batch/summary.hpp"
#include "keypose/error.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  namespace kb = keypose::batch;
  const std::string path =
      keypose::fuzz::write_scratch("item/item.json", keypose::fuzz::bytes(data, size));
  kb::ItemRecord record;
  try {
    record = kb::read_record(path);
  } catch (const keypose::InputError&) {
    return 0;
  }
  const std::string text = kb::record_json(record);
  const std::string again_path = keypose::fuzz::write_scratch("again/item.json", text);
  try {
    const kb::ItemRecord again = kb::read_record(again_path);
    if (kb::record_json(again) != text) {
      std::fprintf(stderr, "item.json round trip changed the record\n");
      std::abort();
    }
  } catch (const keypose::InputError& e) {
    std::fprintf(stderr, "record_json wrote what read_record refuses: %s\n", e.what());
    std::abort();
  }
  const std::vector<kb::ItemRecord> records = {record, record};
  (void)kb::summary_csv(records);
  (void)kb::summary_json(records);
  (void)kb::corpus_html(records, "fuzz");
  return 0;
}
