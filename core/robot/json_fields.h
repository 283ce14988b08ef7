#pragma once
/// @file
/// Reading typed fields from JSON documents (robot sidecars, scene files) with errors that
/// name the document and the field path ("scene.json: objects[2].pose.xyz must be an array
/// of 3 numbers"). All readers throw imap::InvalidArgument.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace imap::robot::json {

/// A JSON value and where it is: `source` (file) and `path` ("objects[2].pose").
struct Field {
  const nlohmann::json& value;
  std::string source;
  std::string path;

  /// Child member `key`; throws when absent (or when this is not an object).
  Field operator[](const std::string& key) const;
  /// Array element i.
  Field at(std::size_t i) const;
  /// True when this is an object with member `key`.
  bool has(const std::string& key) const;
  /// "source: path" for messages.
  std::string where() const;

  double number() const;
  /// number() that must satisfy lo <= x <= hi (or > 0 when positive is set).
  double positive() const;
  int integer() const;
  bool boolean() const;
  std::string string() const;
  std::vector<double> numbers(std::size_t expected_size) const;
  /// [lo, hi] with lo <= hi.
  Eigen::Vector2d range() const;
  Eigen::Vector3d vec3() const;
  std::size_t size() const;  ///< array size; throws when not an array
  /// Pose from {"xyz": [..], "rpy": [..]} (both optional; rpy in rad, URDF convention:
  /// R = Rz(yaw) Ry(pitch) Rx(roll)) or {"xyz", "quat": [w, x, y, z]}.
  Eigen::Isometry3d pose() const;

  [[noreturn]] void Fail(const std::string& what) const;
};

/// Rotation matrix from URDF roll-pitch-yaw [rad]: Rz(yaw) * Ry(pitch) * Rx(roll).
Eigen::Matrix3d RotationFromRpy(double roll, double pitch, double yaw);

}  // namespace imap::robot::json
