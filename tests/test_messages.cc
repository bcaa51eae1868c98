// What a newcomer reads (issue 28, item 5): a typo names the key meant, an unknown command lists
// the commands, --quiet prints only errors, and every command's help shows an example.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "cases/nearest.h"
#include "cli_util.h"

namespace fs = std::filesystem;

using bbm::test::cli;
using bbm::test::fresh_dir;
using bbm::test::Outcome;

TEST(Messages, EditDistanceByHand) {
  EXPECT_EQ(bbm::edit_distance("young", "youngs"), 1u);
  EXPECT_EQ(bbm::edit_distance("spacing", "spaceing"), 1u);
  EXPECT_EQ(bbm::edit_distance("kitten", "sitting"), 3u);  // the textbook pair
  EXPECT_EQ(bbm::edit_distance("", "abc"), 3u);
  EXPECT_EQ(bbm::nearest_name("youngs", {"young", "poisson", "density"}), "young");
  EXPECT_EQ(bbm::nearest_name("colour", {"young", "poisson"}), "");
}

TEST(Messages, ATypoNamesItselfAndTheKeyMeant) {
  const fs::path dir = fresh_dir("bbm_msg_typo_");
  std::string t = bbm::test::kSmallColumnToml;
  t.replace(t.find("young = 30e9"), 12, "youngs = 30e9");
  std::ofstream(dir / "a.toml") << t;
  Outcome r = cli("run " + (dir / "a.toml").string() + " --only dem");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("youngs"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("did you mean young?"), std::string::npos) << r.err;
  // An optional key misspelt: the unknown key itself, and the nearest known one.
  t = bbm::test::kSmallColumnToml + "spaceing = 0.1\n";
  std::ofstream(dir / "b.toml") << t;
  r = cli("run " + (dir / "b.toml").string() + " --only dem");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("dem.spaceing: unknown key; did you mean spacing?"), std::string::npos)
      << r.err;
}

TEST(Messages, AnUnknownCommandListsTheCommands) {
  const Outcome r = cli("rnu cases/fixed_beam.toml");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("unknown command \"rnu\" (did you mean run?)"), std::string::npos) << r.err;
  for (const char* c : {"run", "calibrate", "verify", "study", "transfer", "help"})
    EXPECT_NE(r.err.find(c), std::string::npos) << c;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
}

// The axial column at lambda 1 draws a deep-bond warning; under --quiet nothing but errors.
TEST(Messages, QuietPrintsOnlyErrors) {
  const fs::path dir = fresh_dir("bbm_msg_quiet_"), cases = dir / "cases";
  fs::create_directories(cases);
  fs::copy_file(BBM_SOURCE_DIR "/cases/axial_mesh1.toml", cases / "axial_mesh1.toml");
  const Outcome loud = cli("run " + (cases / "axial_mesh1.toml").string() + " --only dem --out " +
                           (dir / "r1").string());
  ASSERT_EQ(loud.code, 0) << loud.err;
  EXPECT_NE(loud.err.find("warning"), std::string::npos) << "the scene no longer warns";
  Outcome r = cli("run " + (cases / "axial_mesh1.toml").string() + " --only dem --quiet --out " +
                  (dir / "r2").string());
  EXPECT_EQ(r.code, 0);
  EXPECT_EQ(r.out + r.err, "");
  r = cli("verify --quiet --cases " + cases.string() + " --out " + (dir / "v").string());
  EXPECT_EQ(r.code, 0);
  EXPECT_EQ(r.out + r.err, "");
}

TEST(Messages, EveryCommandsHelpShowsAnExample) {
  for (const char* c : {"run", "calibrate", "verify", "study", "transfer"}) {
    const Outcome r = cli(std::string(c) + " --help");
    EXPECT_EQ(r.code, 0) << c;
    EXPECT_NE(r.out.find(std::string("Example: bbm ") + c), std::string::npos) << r.out;
  }
}
