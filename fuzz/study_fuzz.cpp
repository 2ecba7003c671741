// libFuzzer target: the JSON files `keypose study serve` and `study results` read. One input
// holds STUDY.json, then kFileSeparator, then the player file dances/d1.player.json (without a
// separator the fixture's player is used; dances/d2.player.json and the song d1.mp3 are always
// there). STUDY.json is read by read_study; a study it accepts must write out and read back to
// the same text, gives every participant their trials (assign), and has its player files loaded
// by a Server (not started) over a vote store of the fixture's id.
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <string>

#include "fuzz_support.hpp"
#include "keypose/error.hpp"
#include "keypose/study/server.hpp"
#include "keypose/study/store.hpp"
#include "keypose/study/study.hpp"
#include "study_fixture_internal.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace keypose;
  static const study::Study fixture = fuzz::write_fixture_study("study");
  static study::Store store(fuzz::scratch_dir() / "study" / "votes.sqlite", fixture.id);

  const auto parts = fuzz::split_files(fuzz::bytes(data, size), 2);
  const std::string path = fuzz::write_scratch("study/STUDY.json", parts[0]);
  fuzz::write_scratch("study/dances/d1.player.json",
                      parts.size() == 2 ? std::string(parts[1]) : fuzz::player_json(true));
  try {
    study::Study s = study::read_study(path);
    const std::string text = study::study_json(s);
    const std::string again =
        study::study_json(study::read_study(fuzz::write_scratch("study/AGAIN.json", text)));
    if (again != text) {
      std::fprintf(stderr, "STUDY.json does not read back as written:\n%s\n---\n%s\n", text.c_str(),
                   again.c_str());
      std::abort();
    }
    for (std::size_t p = 0; p < 3; ++p) (void)study::assign(s, p);
    s.id = fixture.id;  // the store's: the player files are what is fuzzed here, not the match
    study::ServeOptions options;
    options.admin_token = "fuzz-admin-token-0123456789";
    const study::Server server(s, store, options);
  } catch (const InputError&) {
    // A refusal naming the file and the JSON path: the expected answer to a malformed input.
  }
  return 0;
}
