// Thesis table 5.1 for the free-flying hand: time to the best grasp, number of
// force-closure grasps found, best quality, facets; per object and hand.
#include <benchmark/benchmark.h>

#include <numbers>

#include "core/geometry/shapes.h"
#include "core/grasp/grasp_planner.h"

namespace imap::grasp {
namespace {

geometry::Mesh Object(int which) {
  switch (which) {
    case 0: return geometry::MakeCube(0.06);                    // 12 facets
    case 1: return geometry::MakeCylinder(0.03, 0.12, 125);     // ~500 facets
    case 2: return geometry::MakeBottle(0.035, 0.25, 20);       // ~600 facets
    case 3: return geometry::MakeDrinkingGlass(0.035, 0.15, 20);
    default: return geometry::MakeTorus(0.05, 0.018, 25, 20);   // 1000 facets
  }
}

HandModel Hand(int which) {
  HandModel h;
  if (which == 0) {
    h.type = EndEffectorType::kGripper3;
    h.gripper3.tip_radius = 0.008;
    h.gripper3.tip_spacing = 0.03;
    h.gripper3.max_opening = 0.14;
  } else {
    h.type = EndEffectorType::kBarrett;
    h.multi = MakeBarrettHand(0.07, 0.058, 1.0 / 3.0, 2.44, std::numbers::pi, 0.008);
  }
  return h;
}

void BM_PlanGraspsFreeHand(benchmark::State& state) {
  const auto obj = MakeGraspObject(Object(static_cast<int>(state.range(0))), true);
  const HandModel hand = Hand(static_cast<int>(state.range(1)));
  GraspPlannerOptions opt;
  opt.max_grasps = 10;
  const GraspCollisionWorld world(obj->mesh, {});
  GraspPlanResult r;
  for (auto _ : state) {
    r = PlanGrasps(*obj, hand, opt, &world);
    benchmark::DoNotOptimize(r.grasps.data());
  }
  state.counters["facets"] = obj->mesh.num_triangles();
  state.counters["fc_grasps"] = static_cast<double>(r.grasps.size());
  state.counters["best_quality"] = r.grasps.empty() ? 0.0 : r.grasps.front().quality.epsilon;
  state.counters["evaluated"] = r.stats.evaluated;
  state.SetLabel(std::string(ToString(hand.type)));
}
BENCHMARK(BM_PlanGraspsFreeHand)
    ->ArgsProduct({{0, 1, 2, 3, 4}, {0, 1}})
    ->ArgNames({"object", "hand"})
    ->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace imap::grasp

#include "core/grasp/robot_grasp.h"
#include "core/robot/reach.h"
#include "core/scene/scene_file.h"

namespace imap::grasp {
namespace {

/// The default scene, loaded once per process for all the benchmarks below.
std::shared_ptr<const scene::SceneModel> DefaultScene() {
  static const auto s = scene::LoadScene(std::string(IMAP_SOURCE_DIR) + "/deploy/scenes/default.json",
                                         std::string(IMAP_SOURCE_DIR) + "/deploy/models");
  return s;
}

// Table 5.1 for the whole robot: jido (gripper3), jido2 (Barrett) and the human model
// (human_hand, numeric 7-DOF arm) grasping the default scene's objects, base placement + IK +
// whole-robot collision included.
void BM_PlanGraspsWholeRobot(benchmark::State& state) {
  static const auto scene = DefaultScene();
  static const char* kObjects[] = {"box", "bottle", "mug", "glass", "book", "banana"};
  static const char* kRobots[] = {"jido", "jido2", "human"};
  const int o = scene->GetObject(kObjects[state.range(0)]);
  const int r = scene->GetRobot(kRobots[state.range(1)]);
  const scene::SceneState st(*scene);
  GraspPlannerOptions opt;
  opt.max_grasps = 1;
  RobotGraspResult res;
  const auto target = PrepareSceneGraspTarget(*scene, st, o);  // cached by the server per scene object
  for (auto _ : state) {
    res = PlanRobotGrasps(*scene, st, r, *target, opt);
    benchmark::DoNotOptimize(res.grasps.data());
  }
  state.counters["facets"] = scene->objects()[o].mesh->num_triangles();
  state.counters["found"] = static_cast<double>(res.grasps.size());
  state.counters["fc_hand_grasps"] = res.hand_stats.collision_free;
  state.counters["best_quality"] = res.grasps.empty() ? 0.0 : res.grasps.front().grasp.quality.epsilon;
  state.counters["ms_hand"] = res.robot_stats.ms_hand;
  state.counters["ms_robot"] = res.robot_stats.ms_robot;
  state.counters["ms_hand_quality"] = res.hand_stats.ms_quality;
  state.counters["ms_hand_collision"] = res.hand_stats.ms_collision;
  state.counters["hand_tried"] = res.robot_stats.hand_grasps;
  state.counters["preshaped"] = res.robot_stats.preshaped;
  state.counters["unreachable"] = res.robot_stats.unreachable;
  state.counters["hand_blocked"] = res.robot_stats.hand_blocked;
  state.counters["wrist_blocked"] = res.robot_stats.wrist_blocked;
  state.counters["finger_collision"] = res.robot_stats.finger_collision;
  state.SetLabel(std::string(kObjects[state.range(0)]) + "/" + kRobots[state.range(1)]);
}
// Thesis table 5.1 for the whole robot: the thesis planner reasons on the whole robot and found
// 17-30 force-closure grasps per object (Horse 17, Couch 26, Spaceship 21, Doll 20, Cube 30), so
// jido (gripper3, the thesis's robot) is asked for as many as the most the thesis found, 30, on
// each object of the default scene: time to all of them (hand stage + base placement + IK +
// whole-robot collision + finger closing), how many were found, the hand grasps that passed
// the free-hand filters (force closure, hand collision) on the way, the best quality, facets.
void BM_PlanGraspsTable51Jido(benchmark::State& state) {
  static const auto scene = DefaultScene();
  static const char* kObjects[] = {"box", "bottle", "mug", "glass", "book", "banana"};
  const int o = scene->GetObject(kObjects[state.range(0)]);
  const int r = scene->GetRobot("jido");
  const scene::SceneState st(*scene);
  GraspPlannerOptions opt;
  opt.max_grasps = 30;  // the most whole-robot grasps thesis table 5.1 reports for one object
  RobotGraspResult res;
  const auto target = PrepareSceneGraspTarget(*scene, st, o);  // cached by the server per scene object
  double ms_hand = 0.0, ms_robot = 0.0;
  for (auto _ : state) {
    res = PlanRobotGrasps(*scene, st, r, *target, opt);
    benchmark::DoNotOptimize(res.grasps.data());
    ms_hand += res.robot_stats.ms_hand;
    ms_robot += res.robot_stats.ms_robot;
  }
  const double n = static_cast<double>(state.iterations());
  state.counters["facets"] = scene->objects()[o].mesh->num_triangles();
  state.counters["found"] = static_cast<double>(res.grasps.size());
  state.counters["fc_hand_grasps"] = res.hand_stats.collision_free;
  state.counters["best_quality"] = res.grasps.empty() ? 0.0 : res.grasps.front().grasp.quality.epsilon;
  state.counters["ms_hand"] = ms_hand / n;    // mean over the iterations
  state.counters["ms_robot"] = ms_robot / n;  // mean over the iterations
  state.counters["ms_robot_per_grasp"] =
      res.grasps.empty() ? 0.0 : ms_robot / n / static_cast<double>(res.grasps.size());
  // Where the hand stage's time goes (last iteration).
  state.counters["ms_hand_frames"] = res.hand_stats.ms_frames;
  state.counters["ms_hand_generate"] = res.hand_stats.ms_generate;
  state.counters["ms_hand_fc"] = res.hand_stats.ms_force_closure;
  state.counters["ms_hand_collision"] = res.hand_stats.ms_collision;
  state.counters["ms_hand_quality"] = res.hand_stats.ms_quality;
  state.counters["evaluated"] = res.hand_stats.evaluated;
  state.counters["wrist_blocked"] = res.robot_stats.wrist_blocked;
  state.counters["hand_tried"] = res.robot_stats.hand_grasps;
  state.counters["unreachable"] = res.robot_stats.unreachable;
  state.counters["finger_collision"] = res.robot_stats.finger_collision;
  state.counters["fingers_short"] = res.robot_stats.fingers_short;
  for (const auto& [reason, count] : res.hand_stats.rejected) state.counters["hand_" + reason] = count;
  state.SetLabel(std::string(kObjects[state.range(0)]) + "/jido");
}
BENCHMARK(BM_PlanGraspsTable51Jido)->DenseRange(0, 5)->ArgName("object")->Unit(benchmark::kMillisecond);

// The numeric arm's reach shells (2000 forward kinematics) per plan before, once per robot
// model now (CalcArmReachShared): arg 0 computes them, arg 1 takes them from the memo.
void BM_CalcArmReach(benchmark::State& state) {
  static const auto scene = DefaultScene();
  const auto& model = scene->robots()[static_cast<std::size_t>(scene->GetRobot("human"))].collision->robot;
  robot::ArmReach reach;
  for (auto _ : state) {
    if (state.range(0) == 0) {
      Rng rng(Rng::Derive(0x5eed, 2));
      reach = robot::CalcArmReach(*model, rng);
    } else {
      reach = robot::CalcArmReachShared(model, Rng::Derive(0x5eed, 2));
    }
    benchmark::DoNotOptimize(reach);
  }
  state.SetLabel(state.range(0) == 0 ? "human, computed" : "human, shared");
}
BENCHMARK(BM_CalcArmReach)->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond);

BENCHMARK(BM_PlanGraspsWholeRobot)
    ->ArgsProduct({{0, 1, 2, 3, 4, 5}, {0, 1, 2}})
    ->ArgNames({"object", "robot"})
    ->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace imap::grasp

#include "core/scene/collision_checker.h"
namespace imap::grasp {
namespace {
/// jido's 30 whole-robot grasps on table-5.1 object `index` (as BM_PlanGraspsTable51Jido) and a
/// filter testing its two finger links: what the finger-check benchmarks replay.
struct JidoFingerGrasps {
  std::shared_ptr<const scene::SceneModel> scene;
  int robot = -1;
  RobotGraspResult grasps;
  std::vector<int> finger_links;
  scene::CollisionFilter fingers;  ///< links: finger_links (its buffer survives moves)
};
JidoFingerGrasps MakeJidoFingerGrasps(int index) {
  static const char* kObjects[] = {"box", "bottle", "mug", "glass", "book", "banana"};
  JidoFingerGrasps out;
  out.scene = DefaultScene();
  out.robot = out.scene->GetRobot("jido");
  const scene::SceneState st(*out.scene);
  GraspPlannerOptions opt;
  opt.max_grasps = 30;
  const auto target = PrepareSceneGraspTarget(*out.scene, st, out.scene->GetObject(kObjects[index]));
  out.grasps = PlanRobotGrasps(*out.scene, st, out.robot, *target, opt);
  const auto& model = out.scene->robots()[out.robot].model();
  out.finger_links = {model.GetLink("gripper_finger_left", "finger"), model.GetLink("gripper_finger_right", "finger")};
  out.fingers.links = out.finger_links;
  return out;
}

// One finger collision check at the whole-robot grasps jido finds on an object (fingers closed
// until they touch: the costliest case, every fingertip on the surface), as the robot stage's
// fingertip placement makes them ~20 times per grasp. arg 1: 0 = the finger links against
// everything, 1 = against the movable objects only, 2 = against everything but them.
// FCL's mesh-shape collision took 69-111 us per check here (objects 2, 3, 5; arg 1 0), our
// MeshCollider (collision_geometry.h) 3.5 us.
void BM_FingerCollisionCheck(benchmark::State& state) {
  static const char* kObjects[] = {"box", "bottle", "mug", "glass", "book", "banana"};
  const JidoFingerGrasps setup = MakeJidoFingerGrasps(static_cast<int>(state.range(0)));
  const auto& scene = setup.scene;
  const int r = setup.robot;
  const scene::SceneState st(*scene);
  const RobotGraspResult& res = setup.grasps;
  scene::CollisionFilter f = setup.fingers;
  const int mode = static_cast<int>(state.range(1));
  if (mode == 1) { f.environment = false; f.self = false; f.other_robots = false; }
  if (mode == 2) { f.objects = false; }
  scene::CollisionData cd(*scene);
  int hits = 0;
  std::size_t k = 0;
  for (auto _ : state) {
    const auto& q = res.grasps[k++ % res.grasps.size()].q;
    hits += scene::IsInCollision(*scene, st, r, q, cd, f);
  }
  state.counters["hits"] = hits;  // 0: the fingers touch, never penetrate
  state.SetLabel(std::string(kObjects[state.range(0)]) + (mode == 0 ? ", all" : mode == 1 ? ", objects" : ", no objects"));
}
BENCHMARK(BM_FingerCollisionCheck)->ArgsProduct({{2, 3, 5}, {0, 1, 2}})->Unit(benchmark::kMicrosecond);
}  // namespace
}  // namespace imap::grasp

namespace imap::grasp {
namespace {
// The robot stage's query pattern while a finger closes: at each whole-robot grasp jido finds
// on an object, the finger collision check at 24 finger values from open to the grasp's value,
// one after the other on the same CollisionData (only the finger joint changes between
// checks, as in fingertip placement; BM_FingerCollisionCheck jumps between grasps instead).
// Time per check.
void BM_FingerClosingChecks(benchmark::State& state) {
  static const char* kObjects[] = {"box", "bottle", "mug", "glass", "book", "banana"};
  const JidoFingerGrasps setup = MakeJidoFingerGrasps(static_cast<int>(state.range(0)));
  const auto& scene = setup.scene;
  const int r = setup.robot;
  const scene::SceneState st(*scene);
  const RobotGraspResult& res = setup.grasps;
  const scene::CollisionFilter& f = setup.fingers;
  const auto& model = scene->robots()[r].model();
  const int finger = *model.FindQ("gripper_joint");
  const double open = model.q_upper()[finger];
  scene::CollisionData cd(*scene);
  int hits = 0;
  std::size_t k = 0;
  Eigen::VectorXd q;
  for (auto _ : state) {
    const RobotGrasp& g = res.grasps[(k / 24) % res.grasps.size()];
    if (k % 24 == 0) q = g.q;
    q[finger] = open + (g.q[finger] - open) * static_cast<double>(k % 24 + 1) / 24.0;
    hits += scene::IsInCollision(*scene, st, r, q, cd, f);
    ++k;
  }
  // Checks in collision: 0 where the grasp's fingers closed from open; grasps whose fingers
  // started pre-shaped (the open hand collides, e.g. the banana in its bowl) give some.
  state.counters["hits"] = hits;
  state.SetLabel(kObjects[state.range(0)]);
}
BENCHMARK(BM_FingerClosingChecks)->DenseRange(0, 5)->Unit(benchmark::kMicrosecond);
}  // namespace
}  // namespace imap::grasp
