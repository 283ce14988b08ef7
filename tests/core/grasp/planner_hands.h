#pragma once
/// @file
/// The hands of the grasp planner tests (grasp_planner_test.cpp, stop_test.cpp).

#include <numbers>

#include "core/grasp/grasp_planner.h"
#include "core/grasp/multi_finger.h"

namespace imap::grasp::testing {

/// A three-fingertip gripper: tips of radius 8 mm, 3 cm apart, opening up to 14 cm.
inline HandModel Gripper() {
  HandModel h;
  h.type = EndEffectorType::kGripper3;
  h.gripper3.tip_radius = 0.008;
  h.gripper3.tip_spacing = 0.03;
  h.gripper3.max_opening = 0.14;
  return h;
}

/// A Barrett hand: links 7 and 5.8 cm, coupling 1/3, joints to 2.44 rad, spread to pi rad,
/// fingertips of radius 8 mm.
inline HandModel Barrett() {
  HandModel h;
  h.type = EndEffectorType::kBarrett;
  h.multi = MakeBarrettHand(0.07, 0.058, 1.0 / 3.0, 2.44, std::numbers::pi, 0.008);
  return h;
}

}  // namespace imap::grasp::testing
