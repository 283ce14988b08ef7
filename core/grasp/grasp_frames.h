#pragma once
/// @file
/// Candidate grasp frames from the object's inertial axes (thesis 3.2.3, algorithm 8).
///
/// Frame convention (grasp frame G, expressed in the object frame O): Z_G is the
/// approach axis (the hand moves along +Z_G towards the object); X_G is the
/// closing direction of the fingers (X_G x Y_G = Z_G); the grasp plane is the
/// X_G-Y_G plane through the frame origin.

#include <Eigen/Geometry>
#include <vector>

#include "core/common/stop_token.h"
#include "core/geometry/mass_properties.h"
#include "core/geometry/mesh.h"

namespace imap::grasp {

/// How many frames to generate per signed inertial axis. All counts >= 0.
struct GraspFrameOptions {
  /// Tilts about X_G and Y_G: angles k * tilt_angle for k in [-tilt_steps, tilt_steps].
  int tilt_steps = 1;
  /// Tilt increment [rad]; the thesis' "small angle θ".
  double tilt_angle = 0.15;
  /// Rolls about the approach axis: k * pi / roll_steps for k in [0, roll_steps); >= 1.
  int roll_steps = 4;
  /// Displacements of the grasp plane along the approach axis: the object's
  /// length along the axis is divided into displacement_steps + 1 intervals and
  /// every interior division point is a candidate position; 0 keeps only the COM.
  int displacement_steps = 4;
};

/// One candidate grasp frame and how it was made (for statistics and tests).
struct GraspFrame {
  Eigen::Isometry3d X_OG;  ///< pose of the grasp frame in the object frame
  int axis = 0;            ///< principal axis index 0..2 (ascending moment)
  int sign = 1;            ///< +1 or -1: approach along +axis or -axis
  double displacement = 0; ///< signed offset of the grasp plane from the COM along Z_G [m]
  double tilt_x = 0;       ///< [rad]
  double tilt_y = 0;       ///< [rad]
  double roll = 0;         ///< [rad]
};

/// All candidate frames, ordered so that those nearest the COM come first
/// (then by tilt magnitude, roll, axis and sign — a fixed, deterministic order).
/// `mesh` gives the object's extent along each axis; `mass` its COM and axes.
/// Throws InvalidArgument for negative counts, roll_steps < 1 or a non-finite angle.
/// Polls `stop` per displacement of each axis and before the sort; once it fires, returns no
/// frames (the caller checks `stop`).
std::vector<GraspFrame> GenerateGraspFrames(const geometry::Mesh& mesh,
                                            const geometry::MassProperties& mass,
                                            const GraspFrameOptions& options = {}, const StopToken& stop = {});

}  // namespace imap::grasp
