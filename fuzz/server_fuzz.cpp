// libFuzzer target: the study server's HTTP handling in process (Server::respond: httplib's
// request parsing, the body limit, every route and its error mapping), no socket. One input is
// one raw HTTP request; "@TOKEN@" in it becomes the token of a participant created at start-up,
// "@NEWTOKEN@" that of a participant created for this input (so that trials and votes are
// reached, the first trials too, however many votes the fuzzer has cast), "@ADMIN@" the admin
// token, "@SHOWN0@" … "@SHOWN2@" the `shown` object of a vote of that trial (the new
// participant's when the input has "@NEWTOKEN@", else the start-up one's), so that votes get past
// the check of the tracks shown. The database grows as the fuzzer adds participants and votes, as a
// real one does, up to kNewParticipantsPerDatabase participants made for inputs; then the target
// goes on with a fresh database (the admin pages list every participant: with tens of thousands of
// them most of the target's time went there, 1 365 inputs/s falling to 44). KEYPOSE_FUZZ_VERBOSE=1
// prints each response (to see what a reproduced input did).
//
// Beyond the rule of fuzz_support.hpp: the server catches what a handler throws, so a handler's
// exception other than InputError reaches its log as "internal error" — a bug here.
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <string>

#include "fuzz_support.hpp"
#include "keypose/study/server.hpp"
#include "keypose/study/store.hpp"
#include "keypose/study/study.hpp"
#include "study_fixture_internal.hpp"

namespace {

constexpr const char* kAdminToken = "fuzz-admin-token-0123456789";

void replace_all(std::string& text, const std::string& from, const std::string& to) {
  for (std::size_t at = text.find(from); at != std::string::npos;
       at = text.find(from, at + to.size())) {
    text.replace(at, from.size(), to);
  }
}

constexpr int kNewParticipantsPerDatabase = 2000;

struct Fixture {
  keypose::study::Study study = keypose::fuzz::write_fixture_study("server");
  std::unique_ptr<keypose::study::Store> store;
  std::unique_ptr<keypose::study::Server> server;
  std::string token;           // "@TOKEN@": the participant made with the database
  int new_participants = 0;    // "@NEWTOKEN@" participants in this database

  Fixture() { open_fresh_database(); }

  void open_fresh_database() {
    server.reset();
    store.reset();
    for (const char* suffix : {"", "-wal", "-shm"}) {
      keypose::fuzz::remove_scratch(std::string("server/votes.sqlite") + suffix);
    }
    store = std::make_unique<keypose::study::Store>(
        keypose::fuzz::scratch_dir() / "server" / "votes.sqlite", study.id);
    token = store->add_participant(keypose::study::Consent::given).token;
    new_participants = 0;
    keypose::study::ServeOptions options;
    options.admin_token = kAdminToken;
    options.log = [](const std::string& line) {
      if (line.find("internal error") != std::string::npos) {
        std::fprintf(stderr, "study server: %s\n", line.c_str());
        std::abort();
      }
    };
    server = std::make_unique<keypose::study::Server>(study, *store, options);
  }
};

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static Fixture fx;
  std::string request(keypose::fuzz::bytes(data, size));
  std::string voter = fx.token;
  if (request.find("@NEWTOKEN@") != std::string::npos) {
    if (fx.new_participants == kNewParticipantsPerDatabase) fx.open_fresh_database();
    ++fx.new_participants;
    voter = fx.store->add_participant(keypose::study::Consent::given).token;
    replace_all(request, "@NEWTOKEN@", voter);
  }
  replace_all(request, "@TOKEN@", fx.token);
  for (std::int64_t trial = 0; trial < 3; ++trial) {
    const std::string placeholder = "@SHOWN" + std::to_string(trial) + "@";
    if (request.find(placeholder) == std::string::npos) continue;
    replace_all(request, placeholder,
                R"({"A":")" + keypose::study::trial_track_id(voter, trial, 'A') + R"(","B":")" +
                    keypose::study::trial_track_id(voter, trial, 'B') + R"("})");
  }
  replace_all(request, "@ADMIN@", kAdminToken);
  const std::string response = fx.server->respond(request);
  // KEYPOSE_FUZZ_VERBOSE=1 when reproducing: each request's response on standard error.
  static const bool verbose = std::getenv("KEYPOSE_FUZZ_VERBOSE") != nullptr;
  if (verbose) std::fprintf(stderr, "%s\n----\n", response.c_str());
  return 0;
}
