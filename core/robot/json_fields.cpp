#include "core/robot/json_fields.h"

#include <fmt/format.h>

#include <cmath>

#include "core/common/check.h"

namespace imap::robot::json {

std::string Field::where() const { return path.empty() ? source : fmt::format("{}: {}", source, path); }

void Field::Fail(const std::string& what) const {
  throw InvalidArgument(fmt::format("{}: {} {}", source, path.empty() ? "document" : path, what));
}

Field Field::operator[](const std::string& key) const {
  if (!value.is_object()) Fail("must be an object");
  const auto it = value.find(key);
  const std::string child = path.empty() ? key : path + "." + key;
  if (it == value.end()) {
    throw InvalidArgument(fmt::format("{}: {} is required", source, child));
  }
  return Field{*it, source, child};
}

Field Field::at(std::size_t i) const {
  if (!value.is_array()) Fail("must be an array");
  if (i >= value.size()) Fail(fmt::format("has no element {}", i));
  return Field{value[i], source, fmt::format("{}[{}]", path, i)};
}

bool Field::has(const std::string& key) const { return value.is_object() && value.contains(key); }

std::size_t Field::size() const {
  if (!value.is_array()) Fail("must be an array");
  return value.size();
}

double Field::number() const {
  if (!value.is_number()) Fail(fmt::format("must be a number, got {}", value.dump()));
  const double x = value.get<double>();
  if (!std::isfinite(x)) Fail("must be finite");
  return x;
}

double Field::positive() const {
  const double x = number();
  if (!(x > 0.0)) Fail(fmt::format("must be > 0, got {}", x));
  return x;
}

int Field::integer() const {
  if (!value.is_number_integer()) Fail(fmt::format("must be an integer, got {}", value.dump()));
  return value.get<int>();
}

bool Field::boolean() const {
  if (!value.is_boolean()) Fail(fmt::format("must be true or false, got {}", value.dump()));
  return value.get<bool>();
}

std::string Field::string() const {
  if (!value.is_string()) Fail(fmt::format("must be a string, got {}", value.dump()));
  return value.get<std::string>();
}

std::vector<double> Field::numbers(std::size_t expected_size) const {
  if (!value.is_array() || value.size() != expected_size) {
    Fail(fmt::format("must be an array of {} numbers, got {}", expected_size, value.dump()));
  }
  std::vector<double> out;
  for (std::size_t i = 0; i < expected_size; ++i) out.push_back(at(i).number());
  return out;
}

Eigen::Vector2d Field::range() const {
  const std::vector<double> v = numbers(2);
  if (v[0] > v[1]) Fail(fmt::format("must be [lower, upper] with lower <= upper, got {}", value.dump()));
  return {v[0], v[1]};
}

Eigen::Vector3d Field::vec3() const {
  const std::vector<double> v = numbers(3);
  return {v[0], v[1], v[2]};
}

Eigen::Isometry3d Field::pose() const {
  if (!value.is_object()) Fail("must be an object {\"xyz\": [..], \"rpy\": [..]}");
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  if (has("xyz")) X.translation() = (*this)["xyz"].vec3();
  if (has("rpy") && has("quat")) Fail("must not have both rpy and quat");
  if (has("rpy")) {
    const Eigen::Vector3d rpy = (*this)["rpy"].vec3();
    X.linear() = RotationFromRpy(rpy[0], rpy[1], rpy[2]);
  } else if (has("quat")) {
    const std::vector<double> q = (*this)["quat"].numbers(4);
    Eigen::Quaterniond quat(q[0], q[1], q[2], q[3]);
    if (quat.norm() < 1e-9) (*this)["quat"].Fail("must not be zero");
    X.linear() = quat.normalized().toRotationMatrix();
  }
  return X;
}

Eigen::Matrix3d RotationFromRpy(double roll, double pitch, double yaw) {
  return (Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitY()) *
          Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitX()))
      .toRotationMatrix();
}

}  // namespace imap::robot::json
