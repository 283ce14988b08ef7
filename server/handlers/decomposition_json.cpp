#include "server/handlers/decomposition_json.h"

namespace imap::server::handlers {

namespace {

protocol::Vec3 Vec(const Eigen::Vector3d& v) { return {v.x(), v.y(), v.z()}; }

}  // namespace

decomposition::DecompositionOptions ToCore(const protocol::DecompositionOptions& o) {
  namespace d = decomposition;
  d::DecompositionOptions opt;
  switch (o.method.value_or(protocol::DecompositionMethod::kAcd)) {
    case protocol::DecompositionMethod::kAcd: opt.method = d::Method::kApproximateConvex; break;
    case protocol::DecompositionMethod::kIad: opt.method = d::Method::kInertialAxis; break;
    case protocol::DecompositionMethod::kExact: opt.method = d::Method::kExact; break;
  }
  d::AcdOptions& a = opt.acd;
  a.lambda = o.lambda.value_or(a.lambda);
  a.lambda_mode = o.lambda_mode.value_or(protocol::LambdaMode::kRelative) == protocol::LambdaMode::kAbsolute
                      ? d::LambdaMode::kAbsolute
                      : d::LambdaMode::kRelative;
  a.max_parts = o.max_parts.value_or(a.max_parts);
  a.min_part_volume = o.min_part_volume.value_or(a.min_part_volume);
  a.relative_min_volume = o.relative_min_volume.value_or(a.relative_min_volume);
  a.fan_steps = o.fan_steps.value_or(a.fan_steps);
  if (o.iad) {
    const protocol::IadOptions& i = *o.iad;
    opt.iad.mode = i.mode.value_or(protocol::IadMode::kPerAxis) == protocol::IadMode::kRecursive
                       ? d::IadMode::kRecursive
                       : d::IadMode::kPerAxis;
    opt.iad.max_depth = i.max_depth.value_or(opt.iad.max_depth);
    opt.iad.max_parts = i.max_parts.value_or(opt.iad.max_parts);
    if (i.axes) opt.iad.axes = *i.axes;
  }
  opt.exact.max_triangles = o.max_triangles.value_or(opt.exact.max_triangles);
  opt.repair = o.repair.value_or(opt.repair);
  return opt;
}

decomposition::DecompositionOptions ParseDecompositionOptions(const nlohmann::json& obj, std::string_view field) {
  return ToCore(protocol::DecodeDecompositionOptions(obj, field));
}

protocol::Decomposition ToWire(const decomposition::DecompositionResult& r, const Eigen::Isometry3d& X_WO,
                               bool meshes) {
  protocol::Decomposition out;
  out.method = decomposition::MethodName(r.method);
  out.stop_reason = decomposition::StopReasonName(r.stop_reason);
  out.partitions = r.num_partitions;
  for (const decomposition::Part& p : r.parts) {
    protocol::Decomposition::Part part{p.volume, p.hull_volume, p.concavity, p.num_triangles, p.node, p.partition, {}};
    if (meshes) {
      protocol::MeshData mesh;
      for (const Eigen::Vector3d& x : p.mesh.vertices) mesh.vertices.push_back(Vec(X_WO * x));
      for (const Eigen::Vector3i& f : p.mesh.triangles) mesh.triangles.push_back({f[0], f[1], f[2]});
      part.mesh = std::move(mesh);
    }
    out.parts.push_back(std::move(part));
  }
  for (const decomposition::TreeNode& n : r.tree) {
    protocol::Decomposition::Node node;
    node.parent = n.parent;
    node.children.assign(n.children.begin(), n.children.end());
    node.part = n.part;
    node.partition = n.partition;
    node.depth = n.depth;
    node.volume = n.volume;
    node.concavity = n.concavity;
    node.triangles = n.num_triangles;
    if (n.cut) {
      protocol::Decomposition::Cut cut;
      cut.normal = Vec(X_WO.linear() * n.plane.normal);
      cut.point = Vec(X_WO * (n.plane.normal * n.plane.offset));
      cut.section_area = n.section_area;
      if (n.notch)
        cut.notch = protocol::Decomposition::Notch{Vec(X_WO * n.notch->first), Vec(X_WO * n.notch->second),
                                                   n.notch_concavity};
      node.cut = std::move(cut);
    }
    out.tree.push_back(std::move(node));
  }
  out.stats.cuts = r.stats.cuts;
  out.stats.candidate_planes = r.stats.candidate_planes;
  out.stats.rejected_cuts = r.stats.rejected_cuts;
  out.stats.hulls = r.stats.hulls;
  out.stats.max_concavity = r.stats.max_concavity;
  out.stats.lambda = r.stats.lambda;
  out.stats.input_volume = r.stats.input_volume;
  out.stats.decompose_ms = 1e3 * r.stats.seconds;
  if (r.repair) out.repaired = r.repair->actions;
  return out;
}

nlohmann::json DecompositionJson(const decomposition::DecompositionResult& r, const Eigen::Isometry3d& X_WO,
                                 bool meshes) {
  return protocol::Encode(ToWire(r, X_WO, meshes));
}

}  // namespace imap::server::handlers
