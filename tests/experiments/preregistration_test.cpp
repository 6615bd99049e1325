// Pre-registration: the expectations in force before a folder's first run are recorded once; `pathlab
// check` calls them confirmatory (a comment given later aside), and an expectation added or edited after
// the runs post hoc, which does not decide the exit status unless --include-post-hoc is given.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "config.h"
#include "hash.h"
#include "registration.h"
#include "test_util.h"

namespace pathlab::experiments {

namespace fs = std::filesystem;

namespace {
// v1.1 against v0.75 on a small Cornell box: v1.1 beats it by far (MSE ratio about 0.02), v0.75 never
// beats v1.1.
json config(const json& expectations) {
  return {{"name", "prereg"},
          {"scenes", {test::kSourceDir + "/configs/scenes/cornell-box.json"}},
          {"algorithms", {"v1.1", "v0.75"}},
          {"spp", {4, 8, 16}},
          {"trials", 4},
          {"resolution", 16},
          {"reference", {{"spp", 256}}},
          {"check", {{"expectations", {{"cornell-box", expectations}}}}}};
}

const json kHolds = {{"test", "beats"}, {"a", "v1.1"}, {"b", "v0.75"}};
const json kFails = {{"test", "beats"}, {"a", "v0.75"}, {"b", "v1.1"}};

int check(const fs::path& out, std::string* log, const std::string& flags = "") {
  return test::run_command(test::kBinary + " check " + out.string() + flags, log);
}
}  // namespace

TEST(Preregistration, ExpectationsAddedOrEditedAfterTheRunsArePostHoc) {
  const fs::path dir = test::scratch_dir("prereg");
  const fs::path exp = dir / "exp.json", out = dir / "out";
  const std::string run =
      test::kBinary + " experiment " + exp.string() + " --out " + out.string() + " --cache " + (dir / "c").string();
  std::ofstream(exp) << config(json::array({kHolds})).dump(2);
  ASSERT_EQ(test::run_command(run), 0);
  const std::string registered = test::read_file_bytes((out / "preregistration.json").string());
  const json pre = json::parse(registered);
  EXPECT_TRUE(pre["fixed_before_runs"].get<bool>());
  ASSERT_EQ(pre["expectations"].size(), 1u);
  EXPECT_EQ(pre["expectations"][0]["expectation"], kHolds);
  std::string log;
  EXPECT_EQ(check(out, &log), 0) << log;
  EXPECT_NE(log.find("holds         [confirmatory] cornell-box: v1.1 beats v0.75"), std::string::npos) << log;

  // Added after the runs: the same seed would give the same data, so the render is refused with one line
  // naming the seed and the earlier registration, and the folder is left as it was.
  std::ofstream(exp) << config(json::array({kHolds, kFails})).dump(2);
  std::string refusal;
  EXPECT_EQ(test::run_command(run, &refusal), 2);
  EXPECT_NE(refusal.find("/check/expectations: expected the expectations registered for seed 0 in"), std::string::npos)
      << refusal;
  EXPECT_NE(refusal.find("give the experiment a new \"seed\", or pass --post-hoc"), std::string::npos) << refusal;
  EXPECT_EQ(test::read_file_bytes((out / "preregistration.json").string()), registered);
  ASSERT_EQ(registration_history(out).size(), 1u);
  // With --post-hoc it runs, and the added expectation is reported post hoc; it does not decide unless asked to.
  ASSERT_EQ(test::run_command(run + " --post-hoc"), 0);  // every run reused
  EXPECT_EQ(test::read_file_bytes((out / "preregistration.json").string()), registered);
  EXPECT_EQ(check(out, &log), 0) << log;
  EXPECT_NE(log.find("FAILED        [post hoc] cornell-box: v0.75 beats v1.1"), std::string::npos) << log;
  EXPECT_NE(log.find("confirmatory: 1 of 1 hold; post hoc: 0 of 1 hold, 1 not shown"), std::string::npos) << log;
  EXPECT_EQ(check(out, &log, " --include-post-hoc"), 1) << log;

  // A comment given after the runs changes nothing of what is tested: the render is not refused, and the
  // expectation stays confirmatory.
  json commented = kHolds;
  commented["comment"] = "why v1.1 should win, written after the runs";
  std::ofstream(exp) << config(json::array({commented})).dump(2);
  ASSERT_EQ(test::run_command(run), 0);  // every run reused
  EXPECT_EQ(check(out, &log), 0) << log;
  EXPECT_NE(log.find("holds         [confirmatory] cornell-box: v1.1 beats v0.75"), std::string::npos) << log;

  // Edited after the runs (a factor of 1.2 added), the registered expectation is post hoc too; with no
  // confirmatory one left the check does not pass. --fresh renders again and keeps the registration.
  json edited = kHolds;
  edited["factor"] = 1.2;
  std::ofstream(exp) << config(json::array({edited})).dump(2);
  EXPECT_EQ(test::run_command(run + " --fresh"), 2);
  ASSERT_EQ(test::run_command(run + " --fresh --post-hoc"), 0);
  EXPECT_EQ(test::read_file_bytes((out / "preregistration.json").string()), registered);
  EXPECT_EQ(check(out, &log), 1) << log;
  EXPECT_NE(log.find("[post hoc] cornell-box: v1.1 beats v0.75 in MSE by 1.2x"), std::string::npos) << log;
  EXPECT_NE(log.find("no informative confirmatory expectation"), std::string::npos) << log;
  EXPECT_EQ(check(out, &log, " --include-post-hoc"), 0) << log;

  // The history kept every step: the registration, the post hoc renders and the render of the commented
  // (unchanged) registration, in order, each with its seed and revision.
  const std::vector<json> history = registration_history(out);
  ASSERT_EQ(history.size(), 4u);
  EXPECT_EQ(history[0]["event"], "registered");
  EXPECT_EQ(history[0]["registration"], pre);
  EXPECT_EQ(history[1]["event"], "post hoc");
  EXPECT_EQ(history[2]["event"], "rendered");
  EXPECT_EQ(history[3]["event"], "post hoc");
  for (const json& line : history) {
    EXPECT_EQ(line["seed"], 0);
    EXPECT_FALSE(line["git_revision"].get<std::string>().empty());
  }
  EXPECT_EQ(history[2]["registration_hash"], history[0]["registration_hash"]);
  EXPECT_NE(history[3]["registration_hash"], history[0]["registration_hash"]);

  // A folder whose runs came before any registration (from an older pathlab, without a history): nothing in
  // it is confirmatory.
  fs::remove(out / "preregistration.json");
  fs::remove(out / "registrations.jsonl");
  std::ofstream(exp) << config(json::array({kHolds})).dump(2);
  ASSERT_EQ(test::run_command(run), 0);
  EXPECT_FALSE(load_json_file(out / "preregistration.json")["fixed_before_runs"].get<bool>());
  EXPECT_EQ(check(out, &log), 1) << log;
  EXPECT_NE(log.find("its runs existed before its expectations were registered"), std::string::npos) << log;
  // Rendered afresh on the same seed, it gives the data seen before: still nothing is confirmatory. A new seed
  // registers before its runs.
  ASSERT_EQ(test::run_command(run + " --fresh"), 0);
  EXPECT_FALSE(load_json_file(out / "preregistration.json")["fixed_before_runs"].get<bool>());
  EXPECT_EQ(check(out, &log), 1) << log;
  json reseeded = config(json::array({kHolds}));
  reseeded["seed"] = 5;
  std::ofstream(exp) << reseeded.dump(2);
  ASSERT_EQ(test::run_command(run), 0);
  EXPECT_TRUE(load_json_file(out / "preregistration.json")["fixed_before_runs"].get<bool>());
  EXPECT_EQ(check(out, &log), 0) << log;
}

// A registration is held against the committed folders of the same experiment: a new folder with the same
// seed and changed expectations is refused; with --post-hoc it takes the committed registration as its own,
// so the change is reported post hoc; a new seed registers afresh.
TEST(Preregistration, ACommittedSeedCannotBeRegisteredAgain) {
  const fs::path dir = test::scratch_dir("prereg-committed");
  const fs::path exp = dir / "exp.json", committed = dir / "results", first = committed / "prereg";
  const std::string base = test::kBinary + " experiment " + exp.string() + " --cache " + (dir / "c").string() +
                           " --committed " + committed.string() + " --out ";
  std::ofstream(exp) << config(json::array({kHolds})).dump(2);
  ASSERT_EQ(test::run_command(base + first.string()), 0);

  json changed = config(json::array({kHolds, kFails}));
  std::ofstream(exp) << changed.dump(2);
  std::string log;
  EXPECT_EQ(test::run_command(base + (dir / "again").string(), &log), 2);
  EXPECT_NE(log.find("registered for seed 0 in " + first.string()), std::string::npos) << log;
  ASSERT_EQ(test::run_command(base + (dir / "again").string() + " --post-hoc"), 0);
  const json inherited = load_json_file(dir / "again" / "preregistration.json");
  EXPECT_EQ(inherited["inherited_from"], first.string());
  EXPECT_EQ(inherited["expectations"].size(), 1u);
  EXPECT_EQ(check(dir / "again", &log), 0) << log;
  EXPECT_NE(log.find("[post hoc] cornell-box: v0.75 beats v1.1"), std::string::npos) << log;
  EXPECT_NE(log.find("holds         [confirmatory] cornell-box: v1.1 beats v0.75"), std::string::npos) << log;

  changed["seed"] = 7;
  std::ofstream(exp) << changed.dump(2);
  ASSERT_EQ(test::run_command(base + (dir / "seed7").string()), 0);
  const json fresh = load_json_file(dir / "seed7" / "preregistration.json");
  EXPECT_EQ(fresh["seed"], 7);
  EXPECT_EQ(fresh["expectations"].size(), 2u);
  EXPECT_FALSE(fresh.contains("inherited_from"));
}

// An agreement experiment registers its test too: the config's "agreement" block without its comments.
// `pathlab agreement` calls it confirmatory while the block in force is the registered one (comments
// aside), and post hoc once the test is edited after the runs.
TEST(Preregistration, TheAgreementTestIsRegisteredWithItsRuns) {
  const fs::path dir = test::scratch_dir("prereg_agreement");
  const fs::path exp = dir / "exp.json", out = dir / "out";
  const std::string run =
      test::kBinary + " experiment " + exp.string() + " --out " + out.string() + " --cache " + (dir / "c").string();
  const json test_block = {{"alpha", 0.01},
                           {"tolerance", 1e-5},
                           {"exclude",
                            {{{"scene", "cornell-box"},
                              {"algorithms", {"v0.75"}},
                              {"regions", {"light"}},
                              {"reason", "a reason"},
                              {"comment", "free text"}}}}};
  auto agreement_config = [&](json block) {
    json c = config(json::array({kHolds}));
    c["spp"] = {16};
    c["trials"] = 2;
    c["pixel_filter"] = "point";
    c["agreement"] = std::move(block);
    return c;
  };
  json commented = test_block;
  commented["comment"] = "why this tolerance";
  std::ofstream(exp) << agreement_config(commented).dump(2);
  ASSERT_EQ(test::run_command(run), 0);
  const json pre = load_json_file(out / "preregistration.json");
  json expected = test_block;
  expected["exclude"][0].erase("comment");
  EXPECT_EQ(pre["agreement"], expected);
  std::string log;
  EXPECT_EQ(test::run_command(test::kBinary + " agreement " + out.string(), &log), 0) << log;
  EXPECT_NE(log.find("registration: confirmatory: the test (alpha, tolerance, exclusions) registered before the runs"),
            std::string::npos)
      << log;
  EXPECT_NE(log.find("null: |E d| <= 1e-05 of the region mean"), std::string::npos) << log;

  json edited = test_block;
  edited["tolerance"] = 1e-3;
  std::ofstream(exp) << agreement_config(edited).dump(2);
  ASSERT_EQ(test::run_command(run), 0);  // every run reused: the tolerance changes no render
  EXPECT_EQ(load_json_file(out / "preregistration.json")["agreement"], expected);
  EXPECT_EQ(test::run_command(test::kBinary + " agreement " + out.string(), &log), 0) << log;
  EXPECT_NE(log.find("registration: post hoc: the test differs from the one registered before the runs"),
            std::string::npos)
      << log;
  EXPECT_NE(log.find("(post hoc: see the registration)"), std::string::npos) << log;
}

}  // namespace pathlab::experiments

namespace pathlab::experiments {

// What a manifest records of an analysed file is IEEE 802.3's CRC-32 (check value cbf43926 for "123456789"),
// the one Python's zlib.crc32 computes, so that analysis/results.py verifies it.
TEST(FileRecord, IsTheCrc32ThatZlibComputes) {
  const fs::path dir = test::scratch_dir("file-record");
  std::ofstream(dir / "f") << "123456789";
  EXPECT_EQ(file_record(dir / "f"), (json{{"bytes", 9}, {"crc32", "cbf43926"}}));
  EXPECT_TRUE(file_record(dir / "missing").is_null());
}

// The registration hash ignores comments and is the one experiments/backfill_registrations.py computes for
// the histories it writes from git (the same FNV-1a text hash over the same canonical JSON).
TEST(Registration, TheHashIgnoresCommentsAndMatchesTheBackfill) {
  json with = registration_record(config(json::array({kHolds})), 1, true);
  json commented = kHolds;
  commented["comment"] = "a reason";
  json without = registration_record(config(json::array({commented})), 1, true);
  EXPECT_EQ(registration_hash(with), registration_hash(without));
  const fs::path dir = test::scratch_dir("registration-hash");
  std::ofstream(dir / "record.json") << with.dump();
  std::string out;
  ASSERT_EQ(
      test::run_command("cd " + test::kSourceDir +
                            " && /usr/bin/python3 -c 'import json,sys; sys.path.insert(0, "
                            "\"experiments\"); import backfill_registrations as b; print(b.registration_hash(json.load("
                            "open(\"" +
                            (dir / "record.json").string() + "\"))))'",
                        &out),
      0)
      << out;
  EXPECT_EQ(out, registration_hash(with) + "\n");
}

}  // namespace pathlab::experiments
