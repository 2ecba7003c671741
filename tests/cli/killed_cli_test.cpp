// Atomic outputs (issue 9): `keypose analyze` SIGKILLed at moments spread over its run, over an
// output folder holding an earlier run's files. After each kill every file in the folder must be,
// byte for byte, either the earlier run's or the complete new run's: never half of one, never
// gone. A run that is let finish then removes what the killed ones left beside the folder.
#include <gmock/gmock.h>
#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <map>
#include <string>
#include <thread>
#include <vector>

#include "keypose/demo/synth.hpp"
#include "support/test_data.hpp"

extern char** environ;

namespace keypose {
namespace {

namespace fs = std::filesystem;
using test::TempDir;

// Every regular file under dir, by path relative to it, with its bytes.
std::map<std::string, std::string> files_of(const fs::path& dir) {
  std::map<std::string, std::string> out;
  for (const auto& e : fs::recursive_directory_iterator(dir)) {
    if (e.is_regular_file()) out[fs::relative(e.path(), dir).string()] = test::read_text(e.path());
  }
  return out;
}

// Starts `keypose ARGS` with stdout and stderr to /dev/null; returns its pid.
pid_t start(const std::vector<std::string>& args) {
  std::vector<std::string> all = {KEYPOSE_CLI_PATH};
  all.insert(all.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (auto& a : all) argv.push_back(a.data());
  argv.push_back(nullptr);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 1, "/dev/null", O_WRONLY, 0);
  posix_spawn_file_actions_addopen(&actions, 2, "/dev/null", O_WRONLY, 0);
  pid_t pid = -1;
  const int rc = posix_spawn(&pid, argv[0], &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  return rc == 0 ? pid : -1;
}

int finish(pid_t pid) {
  int status = 0;
  ::waitpid(pid, &status, 0);
  return status;
}

TEST(CliKilled, AnalyzeKilledAtAnyMomentLeavesTheOldOrTheNewFiles) {
  TempDir tmp;
  demo::DemoOptions o;
  o.duration_s = 40.0;
  const fs::path dance = tmp / "dance";
  demo::write_demo_dance(dance.string(), o);
  // The earlier run and the new one differ in every file that depends on the dimension.
  const std::vector<std::string> old_args = {"analyze", dance.string(), "--dim", "2", "--out"};
  const std::vector<std::string> new_args = {"analyze", dance.string(), "--dim", "3", "--out"};
  auto with_out = [](std::vector<std::string> a, const fs::path& out) {
    a.push_back(out.string());
    return a;
  };
  ASSERT_EQ(finish(start(with_out(old_args, tmp / "old"))), 0);
  const auto t0 = std::chrono::steady_clock::now();
  ASSERT_EQ(finish(start(with_out(new_args, tmp / "new"))), 0);
  const double run_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const auto old_files = files_of(tmp / "old");
  const auto new_files = files_of(tmp / "new");
  ASSERT_NE(old_files.at("result.json"), new_files.at("result.json"));

  constexpr int kKills = 24;
  int all_old = 0, all_new = 0, mixed = 0;
  const fs::path out = tmp / "out";
  for (int i = 0; i < kKills; ++i) {
    fs::remove_all(out);
    fs::copy(tmp / "old", out, fs::copy_options::recursive);
    const pid_t pid = start(with_out(new_args, out));
    ASSERT_GT(pid, 0);
    std::this_thread::sleep_for(std::chrono::duration<double>(run_s * 1.1 * i / (kKills - 1)));
    ::kill(pid, SIGKILL);
    finish(pid);
    const auto now = files_of(out);
    int from_old = 0, from_new = 0;
    for (const auto& [name, bytes] : old_files) {
      ASSERT_TRUE(now.count(name)) << "kill " << i << ": " << name << " is gone";
    }
    for (const auto& [name, bytes] : now) {
      const bool is_old = old_files.count(name) && old_files.at(name) == bytes;
      const bool is_new = new_files.count(name) && new_files.at(name) == bytes;
      ASSERT_TRUE(is_old || is_new) << "kill " << i << " after " << run_s * 1.1 * i / (kKills - 1)
                                    << " s: " << name << " is neither the old file nor the new one";
      from_old += is_old && !is_new ? 1 : 0;
      from_new += is_new && !is_old ? 1 : 0;
    }
    if (from_new == 0) {
      ++all_old;
    } else if (from_old == 0) {
      ++all_new;
    } else {
      ++mixed;
    }
  }
  // The kills fell before, during and after the writing (else the test proved nothing).
  EXPECT_GT(all_old, 0);
  EXPECT_GT(all_new + mixed, 0);
  std::printf("kills: %d left the old files, %d some of each, %d the new ones (run %.2f s)\n", all_old,
              mixed, all_new, run_s);

  // A run let finish leaves the new files and removes the staging the killed ones left.
  ASSERT_EQ(finish(start(with_out(new_args, out))), 0);
  EXPECT_EQ(files_of(out), new_files);
  for (const auto& e : fs::directory_iterator(tmp.path())) {
    EXPECT_EQ(e.path().filename().string().find(".keypose-tmp"), std::string::npos) << e.path();
  }
  for (const auto& e : fs::recursive_directory_iterator(out)) {
    EXPECT_EQ(e.path().filename().string().find(".keypose-tmp"), std::string::npos) << e.path();
  }
}

}  // namespace
}  // namespace keypose
