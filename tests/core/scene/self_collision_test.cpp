#include "core/scene/self_collision.h"

#include <fmt/format.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <unistd.h>

#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "core/robot/robot_loader.h"
#include "core/robot/srdf.h"
#include "scene_test_util.h"

namespace imap::scene {
namespace {

std::shared_ptr<const robot::RobotModel> Jido() {
  const auto root = testing::ModelsRoot();
  return robot::LoadRobot(root / "robots" / "jido.json", robot::PackageMap{root, {}});
}

TEST(SelfCollisionTest, AdjacentPairsAndDeterminism) {
  const auto jido = Jido();
  const auto geometry = MakeLinkGeometry(*jido);
  AcmOptions o;
  o.samples = 10000;
  o.seed = 42;
  const AllowedCollisionMatrix a = ComputeAllowedCollisionMatrix(*jido, geometry, o);
  const AllowedCollisionMatrix b = ComputeAllowedCollisionMatrix(*jido, geometry, o);
  EXPECT_TRUE(a == b);  // same seed, same matrix
  auto link = [&](const char* n) { return *jido->FindLink(n); };
  EXPECT_EQ(a.reason(link("base_link"), link("arm_base")), AcmReason::kAdjacent);
  EXPECT_EQ(a.reason(link("arm_link2"), link("arm_link1")), AcmReason::kAdjacent);
  EXPECT_EQ(a.reason(link("gripper_palm"), link("gripper_finger_left")), AcmReason::kAdjacent);
  // The base and the mounting flange can never meet (the flange is on top of the first link).
  EXPECT_EQ(a.reason(link("arm_base"), link("arm_link2")), AcmReason::kNever);
  // The wrist can reach down into the base (see the collision checker test): checked.
  EXPECT_EQ(a.reason(link("base_link"), link("arm_link5")), AcmReason::kChecked);
  EXPECT_EQ(a.reason(link("base_link"), link("gripper_palm")), AcmReason::kChecked);
  // The two fingers never touch (their inner planes stay 2 cm apart).
  EXPECT_EQ(a.reason(link("gripper_finger_left"), link("gripper_finger_right")), AcmReason::kNever);
}

/// jido with an SRDF that disables one pair the automatic matrix checks (the wrist can reach
/// the base) and one it finds adjacent.
std::shared_ptr<const robot::RobotModel> JidoWithSrdf() {
  const auto root = testing::ModelsRoot();
  std::ifstream in(root / "robots" / "jido.json");
  robot::RobotDescription d = robot::ParseRobotDescription(nlohmann::json::parse(in), "jido.json");
  d.srdf.srdf = std::make_shared<const robot::Srdf>(
      robot::ParseSrdf("<robot name='jido'><disable_collisions link1='base_link' link2='arm_link5' reason='Never'/>"
                       "<disable_collisions link1='base_link' link2='arm_base' reason='Adjacent'/></robot>",
                       "jido.srdf"));
  return std::make_shared<const robot::RobotModel>(
      robot::LoadUrdf(root / "robots" / "jido.urdf", robot::PackageMap{root, {}}, d));
}

TEST(SelfCollisionTest, SrdfPairsAreMergedAndDisagreementsWithTheAutomaticMatrixAreNamed) {
  const auto jido = JidoWithSrdf();
  AcmOptions o;
  o.samples = 2000;
  o.seed = 42;
  auto link = [&](const char* n) { return *jido->FindLink(n); };
  std::string why;
  const AllowedCollisionMatrix acm = ComputeAllowedCollisionMatrix(*jido, MakeLinkGeometry(*jido), o, &why);
  EXPECT_EQ(acm.reason(link("base_link"), link("arm_link5")), AcmReason::kUser);
  EXPECT_EQ(acm.reason(link("base_link"), link("arm_base")), AcmReason::kUser);
  // The automatic verdicts on the pairs the SRDF does not list are kept (a union).
  EXPECT_EQ(acm.reason(link("arm_base"), link("arm_link2")), AcmReason::kNever);
  EXPECT_EQ(acm.reason(link("base_link"), link("gripper_palm")), AcmReason::kChecked);
  EXPECT_THAT(why, ::testing::HasSubstr("1 pair(s) the SRDF disables were in contact in some of 2000 samples (not "
                                        "checked, as the SRDF says): base_link - arm_link5;"));
  EXPECT_THAT(why, ::testing::HasSubstr("pair(s) the SRDF does not list are adjacent, always or never in contact "
                                        "(not checked): "));
  EXPECT_THAT(why, ::testing::HasSubstr("arm_base - arm_link2"));
  EXPECT_THAT(why, ::testing::Not(::testing::HasSubstr("base_link - arm_base")));  // listed by the SRDF

  // The model built with a cache reports it once, and the cache it writes is trusted on reload.
  const auto dir = std::filesystem::temp_directory_path() / fmt::format("imap-acm-srdf-{}", ::getpid());
  std::filesystem::remove_all(dir);
  o.cache_dir = dir;
  const auto first = MakeRobotCollisionModel(jido, o);
  EXPECT_EQ(first->srdf_disagreement, why);
  const auto second = MakeRobotCollisionModel(jido, o);
  EXPECT_TRUE(second->cache_warning.empty()) << second->cache_warning;
  EXPECT_TRUE(second->acm == first->acm);
  EXPECT_TRUE(second->srdf_disagreement.empty());
  // Without an SRDF there is nothing to compare.
  std::string none = "x";
  ComputeAllowedCollisionMatrix(*Jido(), MakeLinkGeometry(*Jido()), o, &none);
  EXPECT_EQ(none, "x");
  std::filesystem::remove_all(dir);
}

TEST(SelfCollisionTest, CacheRoundTripsAndIsKeyedByTheModel) {
  const auto jido = Jido();
  AcmOptions o;
  o.samples = 500;
  o.seed = 7;
  o.cache_dir = std::filesystem::temp_directory_path() / "imap-acm-cache-test";
  std::filesystem::remove_all(o.cache_dir);
  const auto first = MakeRobotCollisionModel(jido, o);
  const std::filesystem::path file = AcmCacheFile(*jido, o);
  ASSERT_TRUE(std::filesystem::exists(file));
  EXPECT_NE(file.filename().string().find(fmt::format("{:016x}", jido->hash())), std::string::npos);
  const auto second = MakeRobotCollisionModel(jido, o);  // read from the file
  EXPECT_TRUE(first->acm == second->acm);
  EXPECT_EQ(first->self_pairs, second->self_pairs);
  // A corrupt cache (unknown link) is recomputed, not trusted.
  { std::ofstream(file) << "no_such_link base_link never\n"; }
  const auto third = MakeRobotCollisionModel(jido, o);
  EXPECT_TRUE(third->acm == first->acm);
  std::filesystem::remove_all(o.cache_dir);
}


/// The cache text written for jido, and the options that find it.
struct AcmFixture {
  std::shared_ptr<const robot::RobotModel> jido = Jido();
  AcmOptions o;
  std::filesystem::path file;
  std::string text;
  std::shared_ptr<const RobotCollisionModel> computed;
  explicit AcmFixture(const std::string& name) {
    o.samples = 300;
    o.seed = 9;
    o.cache_dir = std::filesystem::temp_directory_path() / ("imap-acm-" + name + "-" + std::to_string(::getpid()));
    std::filesystem::remove_all(o.cache_dir);
    computed = MakeRobotCollisionModel(jido, o);
    file = AcmCacheFile(*jido, o);
    std::ifstream in(file);
    std::stringstream ss;
    ss << in.rdbuf();
    text = ss.str();
  }
  ~AcmFixture() { std::filesystem::remove_all(o.cache_dir); }
  /// Writes `content` as the cache file, loads, and checks the result is recomputed (same
  /// matrix as computed), with a warning containing `why`, and the file rewritten whole.
  void ExpectRecomputed(const std::string& content, const std::string& why) const {
    { std::ofstream(file, std::ios::trunc) << content; }
    const auto loaded = MakeRobotCollisionModel(jido, o);
    EXPECT_TRUE(loaded->acm == computed->acm) << why;
    EXPECT_NE(loaded->cache_warning.find("ignored self-collision cache"), std::string::npos) << loaded->cache_warning;
    EXPECT_NE(loaded->cache_warning.find(why), std::string::npos) << loaded->cache_warning;
    std::ifstream in(file);
    std::stringstream ss;
    ss << in.rdbuf();
    EXPECT_EQ(ss.str(), text) << why;
  }
};

TEST(SelfCollisionTest, TruncatedEmptyOrOneTokenCacheIsRecomputedNotTrusted) {
  const AcmFixture f("truncated");
  ASSERT_FALSE(f.text.empty());
  EXPECT_TRUE(MakeRobotCollisionModel(f.jido, f.o)->cache_warning.empty());  // the good file is trusted
  f.ExpectRecomputed("", "empty file");
  f.ExpectRecomputed("imap-acm", "header");
  f.ExpectRecomputed(f.text.substr(0, f.text.rfind('\n', f.text.size() / 2) + 1), "truncated");
  f.ExpectRecomputed(f.text.substr(0, f.text.size() / 2 + 3), "");  // cut anywhere, likely inside a line
  f.ExpectRecomputed(f.text.substr(0, f.text.rfind("end ")), "truncated: no end line");
  f.ExpectRecomputed(f.text + "extra\n", "after the end line");
}

TEST(SelfCollisionTest, CacheWithAMissingRepeatedOrContradictingPairIsRecomputed) {
  const AcmFixture f("pairs");
  const std::size_t second_line = f.text.find('\n') + 1;
  const std::size_t third_line = f.text.find('\n', second_line) + 1;
  const std::string first_pair = f.text.substr(second_line, third_line - second_line);
  // A pair dropped: the count no longer reaches the end line.
  f.ExpectRecomputed(f.text.substr(0, second_line) + f.text.substr(third_line), "");
  // A pair repeated in place of another.
  std::string repeated = f.text;
  const std::size_t fourth_line = repeated.find('\n', third_line) + 1;
  repeated.replace(third_line, fourth_line - third_line, first_pair);
  f.ExpectRecomputed(repeated, "repeated");
  // Adjacent links declared "checked" (the empty-matrix failure: jido "in collision" for good).
  const auto link = [&](const char* n) { return *f.jido->FindLink(n); };
  ASSERT_EQ(f.computed->acm.reason(link("base_link"), link("arm_base")), AcmReason::kAdjacent);
  std::string contradict = f.text;
  const std::string adjacent = "base_link arm_base adjacent\n";
  const std::size_t at = contradict.find(adjacent);
  ASSERT_NE(at, std::string::npos) << f.text.substr(0, 300);
  contradict.replace(at, adjacent.size(), "base_link arm_base checked\n");
  f.ExpectRecomputed(contradict, "the model says 'adjacent'");
}

TEST(SelfCollisionTest, UnwritableCacheFolderIsReported) {
  const auto jido = Jido();
  AcmOptions o;
  o.samples = 300;
  o.seed = 9;
  const auto base = std::filesystem::temp_directory_path() / ("imap-acm-unwritable-" + std::to_string(::getpid()));
  std::filesystem::create_directories(base);
  { std::ofstream(base / "plain") << "x"; }
  o.cache_dir = base / "plain" / "acm";  // below a regular file: cannot be created, even by root
  const auto model = MakeRobotCollisionModel(jido, o);
  EXPECT_NE(model->cache_write_error.find("cannot create the folder"), std::string::npos) << model->cache_write_error;
  std::filesystem::remove_all(base);
}

}  // namespace
}  // namespace imap::scene
