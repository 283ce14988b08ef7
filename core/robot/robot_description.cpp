#include "core/robot/robot_description.h"

#include <fmt/format.h>

#include "core/common/check.h"
#include "core/robot/json_fields.h"
#include "core/robot/robot_loader.h"

namespace imap::robot {
namespace {

EndEffectorParams ParseEndEffectorParams(const json::Field& ee) {
  const std::string type = ee["type"].string();
  if (type == "gripper3") {
    Gripper3Params p;
    p.tip_radius = ee["tip_radius"].positive();
    p.tip_spacing = ee["tip_spacing"].positive();
    const Eigen::Vector2d opening = ee["opening"].range();
    if (opening[0] < 0.0) ee["opening"].Fail(fmt::format("must be >= 0, got {}", opening[0]));
    p.min_opening = opening[0];
    p.max_opening = opening[1];
    if (ee.has("opening_joint")) p.opening_joint = ee["opening_joint"].string();
    return p;
  }
  if (type == "barrett") {
    BarrettParams p;
    p.inner_link_length = ee["inner_link_length"].positive();
    p.outer_link_length = ee["outer_link_length"].positive();
    p.coupling = ee["coupling"].positive();
    const Eigen::Vector2d inner = ee["inner_range"].range();
    const Eigen::Vector2d spread = ee["spread_range"].range();
    p.inner_min = inner[0];
    p.inner_max = inner[1];
    p.spread_min = spread[0];
    p.spread_max = spread[1];
    p.finger_radius = ee["finger_radius"].positive();
    return p;
  }
  if (type == "human_hand") {
    HumanHandParams p;
    const json::Field fingers = ee["fingers"];
    if (fingers.size() == 0) fingers.Fail("must list at least one finger");
    for (std::size_t i = 0; i < fingers.size(); ++i) {
      const json::Field f = fingers.at(i);
      HumanFinger finger;
      finger.name = f["name"].string();
      finger.link_lengths = f["link_lengths"].numbers(3);
      for (std::size_t k = 0; k < 3; ++k) {
        if (!(finger.link_lengths[k] > 0.0)) f["link_lengths"].at(k).Fail("must be > 0");
      }
      finger.coupling = f["coupling"].positive();
      if (f.has("distal_coupling")) finger.distal_coupling = f["distal_coupling"].positive();
      p.fingers.push_back(std::move(finger));
    }
    return p;
  }
  ee["type"].Fail(fmt::format("must be one of gripper3, barrett, human_hand; got '{}'", type));
}

}  // namespace

RobotDescription ParseRobotDescription(const nlohmann::json& sidecar, const std::string& source) {
  const json::Field doc{sidecar, source, ""};
  if (!sidecar.is_object()) doc.Fail("must be a JSON object");
  RobotDescription d;
  if (doc.has("name")) d.name = doc["name"].string();
  const bool has_srdf = doc.has("srdf");
  if (has_srdf) doc["srdf"].string();
  auto needs_srdf = [&](const json::Field& f) {
    if (!has_srdf) f.Fail("names an SRDF element: the sidecar needs \"srdf\"");
  };
  if (doc.has("base")) {
    d.srdf.base_given = true;
    const json::Field b = doc["base"];
    const std::string type = b["type"].string();
    if (type == "fixed") {
      d.base.type = BaseType::kFixed;
    } else if (type == "holonomic") {
      d.base.type = BaseType::kHolonomic;
    } else if (type == "differential") {
      d.base.type = BaseType::kDifferential;
    } else {
      b["type"].Fail(fmt::format("must be fixed, holonomic or differential; got '{}'", type));
    }
    if (b.has("x")) d.base.x_bounds = b["x"].range();
    if (b.has("y")) d.base.y_bounds = b["y"].range();
    if (b.has("yaw")) d.base.yaw_bounds = b["yaw"].range();
  }
  if (doc.has("arm")) {
    const json::Field a = doc["arm"];
    if (a.has("group")) {
      needs_srdf(a["group"]);
      d.srdf.arm_group = a["group"].string();
      if (a.has("base_link") || a.has("tip_link")) a["group"].Fail("excludes base_link and tip_link (the group's chain gives them)");
    } else {
      d.arm.base_link = a["base_link"].string();
      d.arm.tip_link = a["tip_link"].string();
    }
    const std::string ik = a.has("ik") ? a["ik"].string() : "numeric";
    if (ik == "analytic") {
      d.arm.ik = IkKind::kAnalyticSphericalWrist;
    } else if (ik == "numeric") {
      d.arm.ik = IkKind::kNumeric;
    } else {
      a["ik"].Fail(fmt::format("must be analytic or numeric; got '{}'", ik));
    }
  }
  if (doc.has("tool_frame")) {
    const json::Field t = doc["tool_frame"];
    d.tool.link = t["link"].string();
    d.tool.X_LT = t.pose();
  }
  if (doc.has("end_effector")) {
    const json::Field ee = doc["end_effector"];
    d.srdf.end_effector_given = true;
    // With an SRDF the links may come from its end-effector's group.
    if (ee.has("links") || !has_srdf) {
      const json::Field links = ee["links"];
      for (std::size_t i = 0; i < links.size(); ++i) d.end_effector.links.push_back(links.at(i).string());
      d.srdf.end_effector_links_given = true;
    }
    if (ee.has("srdf_end_effector")) {
      needs_srdf(ee["srdf_end_effector"]);
      d.srdf.end_effector = ee["srdf_end_effector"].string();
    }
    d.end_effector.params = ParseEndEffectorParams(ee);
    for (const char* key : {"open", "closed"}) {
      if (!ee.has(key)) continue;
      const json::Field f = ee[key];
      JointPosture& posture = std::string(key) == "open" ? d.end_effector.open : d.end_effector.closed;
      if (f.value.is_string()) {
        needs_srdf(f);
        (std::string(key) == "open" ? d.srdf.open_state : d.srdf.closed_state) = f.string();
        if (f.value.get<std::string>().empty()) f.Fail("must name a group state");
      } else if (f.value.is_object()) {
        if (f.value.empty()) f.Fail("must set at least one joint");
        for (auto it = f.value.begin(); it != f.value.end(); ++it) posture.emplace_back(it.key(), f[it.key()].number());
      } else {
        f.Fail(fmt::format("must be the name of an SRDF group state or an object {{\"<joint>\": value}}, got {}",
                           f.value.dump()));
      }
    }
  }
  if (doc.has("disabled_collisions")) {
    const json::Field dc = doc["disabled_collisions"];
    for (std::size_t i = 0; i < dc.size(); ++i) {
      const json::Field pair = dc.at(i);
      if (pair.size() != 2) pair.Fail("must be a pair of link names");
      d.disabled_collisions.emplace_back(pair.at(0).string(), pair.at(1).string());
    }
  }
  return d;
}

}  // namespace imap::robot
