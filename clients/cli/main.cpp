// imap: command-line client for imapd. Commands: status, inspect, grasp, call, batch.
// Exit codes: 0 ok, 1 the server answered an error, 2 usage, 3 connection failure.
// Commands for methods the server does not offer yet (grasp, decompose, plan, pickplace,
// handover) are not offered; `imap call GraspPlan '{...}'` reaches the server and prints
// its Method-not-found error.
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <fstream>
#include <iostream>
#include <sstream>

#include "clients/cli/batch.h"
#include "clients/client.h"
#include "protocol/error_codes.h"

namespace {

using imap::Json;

std::string ReadAll(std::istream& in) {
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

std::string Fmt3(const Json& v) {
  if (!v.is_array()) return "-";
  std::ostringstream s;
  s.precision(6);
  s << "(" << v[0].get<double>() << ", " << v[1].get<double>() << ", " << v[2].get<double>() << ")";
  return s.str();
}

void PrintStatus(const Json& r) {
  std::cout << "imapd " << r.value("version", "?") << " (" << r.value("protocol", "?") << "), up "
            << r.value("uptime_s", 0.0) << " s, " << r.value("workers", 0) << " workers, queue "
            << r["queue"].value("queued", 0) << "/" << r["queue"].value("limit", 0) << "\n";
  const Json& scene = r["scene"];
  std::cout << "scene: " << (scene["name"].is_null() ? "none" : scene["name"].get<std::string>()) << "  robots "
            << scene["robots"].dump() << "  objects " << scene["objects"].dump() << "  supports "
            << scene["supports"].dump() << "\n";
  std::cout << "methods: " << r["methods"].dump() << "\n";
}

void PrintInspect(const Json& r) {
  std::cout << "triangles " << r["triangles"] << ", vertices " << r["vertices"] << ", components "
            << r["components"] << ", genus " << r["genus"] << "\n";
  std::cout << "closed " << r["closed"] << ", oriented " << r["oriented"] << "\n";
  std::cout << "bbox " << Fmt3(r["bbox"]["min"]) << " .. " << Fmt3(r["bbox"]["max"]) << " m\n";
  if (!r["volume"].is_null()) {
    std::cout << "volume " << r["volume"].get<double>() << " m^3, mass " << r["mass"].get<double>()
              << " kg, center of mass " << Fmt3(r["center_of_mass"]) << " m\n";
    std::cout << "principal moments " << Fmt3(r["principal_moments"]) << " kg m^2\n";
  }
  std::cout << "hull volume " << r["hull_volume"].get<double>() << " m^3\n";
  for (const auto& issue : r["issues"]) std::cout << "issue: " << issue.get<std::string>() << "\n";
}

int Fail(const imap::RpcError& e) {
  std::cerr << "imap: error " << e.code() << " (" << imap::protocol::ErrorName(e.code()) << "): " << e.what();
  if (!e.data().is_null()) std::cerr << " " << e.data().dump();
  std::cerr << "\n";
  return 1;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"imap: client for the imapd planning daemon"};
  imap::ClientOptions options;
  bool json_output = false;
  double timeout_ms = 0;
  int connect_timeout_ms = 5000;
  app.add_option("--host", options.host, "Server host")->capture_default_str();
  app.add_option("--port", options.port, "Server port")->capture_default_str();
  app.add_option("--token", options.token, "Shared secret (sent as \"auth\")");
  app.add_option("--timeout-ms", timeout_ms, "Request deadline [ms] (default: the server's)");
  app.add_option("--connect-timeout-ms", connect_timeout_ms, "Connect timeout [ms]")->capture_default_str();
  app.add_flag("--json", json_output, "Machine output: the raw result JSON");
  app.require_subcommand(1);

  auto* status = app.add_subcommand("status", "Server status");

  auto* inspect = app.add_subcommand("inspect", "Mesh report: validation, mass properties, hull");
  std::string mesh_path, shape, shape_params = "{}", remote_file;
  double density = 1.0, scale = 1.0;
  inspect->add_option("MESH", mesh_path, "Local mesh file (stl, obj, ply, off, glb), sent inline");
  inspect->add_option("--remote", remote_file, "A file relative to the server's models root instead");
  inspect->add_option("--shape", shape, "A procedural shape instead (box, mug, icosphere, ...)");
  inspect->add_option("--params", shape_params, "Shape parameters (JSON object)");
  inspect->add_option("--density", density, "Density [kg/m^3]")->capture_default_str();
  inspect->add_option("--scale", scale, "Uniform scale")->capture_default_str();

  auto* grasp = app.add_subcommand("grasp", "Plan grasps (GraspPlan) on a mesh, a shape or a scene object");
  std::string grasp_mesh, grasp_scene_object, grasp_shape, grasp_params = "{}", end_effector, robot;
  int max_grasps = 5;
  long long seed = 0;
  grasp->add_option("MESH", grasp_mesh, "Local mesh file (stl, obj, ply, off, glb), sent inline");
  grasp->add_option("--scene-object", grasp_scene_object, "An object of the server's scene instead");
  grasp->add_option("--shape", grasp_shape, "A procedural shape instead (box, mug, bottle, ...)");
  grasp->add_option("--params", grasp_params, "Shape parameters (JSON object)");
  grasp->add_option("--end-effector", end_effector, "gripper3 | barrett | human_hand");
  grasp->add_option("--robot", robot, "Plan for this scene robot (needs --scene-object)");
  grasp->add_option("--max-grasps", max_grasps, "Grasps to return")->capture_default_str();
  grasp->add_option("--seed", seed, "Random seed")->capture_default_str();

  auto* call = app.add_subcommand("call", "Call any method; prints the raw result JSON");
  std::string method, params_text;
  call->add_option("METHOD", method, "Method name")->required();
  call->add_option("JSON", params_text, "Params (JSON), or - for stdin; default {}");

  auto* batch = app.add_subcommand("batch", "Requests (one JSON per line) in, responses in input order out");
  std::string batch_file = "-";
  imap::cli::BatchOptions batch_options;
  batch->add_option("FILE", batch_file, "Input file or - for stdin")->capture_default_str();
  batch->add_option("--concurrency", batch_options.concurrency, "Parallel connections")->capture_default_str();
  batch->add_option("--method", batch_options.method, "Input lines are params objects of this method");
  batch->add_flag("--stats", batch_options.stats, "Print throughput and latency percentiles on stderr");

  CLI11_PARSE(app, argc, argv);
  options.connect_timeout = std::chrono::milliseconds(connect_timeout_ms);
  const std::optional<double> timeout = timeout_ms > 0 ? std::optional<double>(timeout_ms) : std::nullopt;

  try {
    if (*batch) {
      batch_options.progress = isatty(STDERR_FILENO) != 0;
      batch_options.timeout_ms = timeout;
      if (batch_file == "-") return imap::cli::RunBatch(options, batch_options, std::cin, std::cout);
      std::ifstream in(batch_file);
      if (!in) {
        std::cerr << "imap: cannot open " << batch_file << "\n";
        return 2;
      }
      return imap::cli::RunBatch(options, batch_options, in, std::cout);
    }
    imap::Client client(options);
    if (*status) {
      const Json r = client.call("Status", Json::object(), timeout);
      if (json_output) std::cout << r.dump() << "\n";
      else PrintStatus(r);
      return 0;
    }
    if (*inspect) {
      const int sources = !mesh_path.empty() + !remote_file.empty() + !shape.empty();
      if (sources != 1) {
        std::cerr << "imap inspect: give exactly one of MESH, --remote FILE, --shape NAME\n";
        return 2;
      }
      imap::protocol::ObjectSpec spec;
      if (!mesh_path.empty()) {
        spec = imap::ObjectFromLocalFile(mesh_path);
      } else if (!remote_file.empty()) {
        spec.kind = imap::protocol::ObjectSpec::Kind::kFile;
        spec.file = remote_file;
      } else {
        spec.kind = imap::protocol::ObjectSpec::Kind::kShape;
        spec.shape = shape;
        spec.shape_params = Json::parse(shape_params, nullptr, false);
        if (!spec.shape_params.is_object()) {
          std::cerr << "imap inspect: --params must be a JSON object\n";
          return 2;
        }
      }
      spec.scale = scale;
      const Json r = client.call("Inspect", Json{{"object", imap::protocol::ToJson(spec)}, {"density", density}}, timeout);
      if (json_output) std::cout << r.dump() << "\n";
      else PrintInspect(r);
      return 0;
    }
    if (*grasp) {
      const int sources = !grasp_mesh.empty() + !grasp_scene_object.empty() + !grasp_shape.empty();
      if (sources != 1) {
        std::cerr << "imap grasp: give exactly one of MESH, --scene-object NAME, --shape NAME\n";
        return 2;
      }
      Json object;
      if (!grasp_mesh.empty()) {
        object = imap::protocol::ToJson(imap::ObjectFromLocalFile(grasp_mesh));
      } else if (!grasp_scene_object.empty()) {
        object = {{"scene_object", grasp_scene_object}};
      } else {
        const Json p = Json::parse(grasp_params, nullptr, false);
        if (!p.is_object()) {
          std::cerr << "imap grasp: --params must be a JSON object\n";
          return 2;
        }
        object = {{"shape", grasp_shape}, {"params", p}};
      }
      Json params{{"object", object}, {"max_grasps", max_grasps}, {"seed", seed}};
      if (!end_effector.empty()) params["end_effector"] = end_effector;
      if (!robot.empty()) params["robot"] = robot;
      const Json r = client.call("GraspPlan", params, timeout);
      if (json_output) {
        std::cout << r.dump() << "\n";
        return 0;
      }
      std::cout << r["grasps"].size() << " grasps (" << r.value("end_effector", "") << ")";
      if (r.contains("robot")) std::cout << " for robot " << r["robot"].get<std::string>();
      std::cout << ", " << r["stats"]["elapsed_ms"].get<double>() << " ms, " << r["stats"]["evaluated"] << " of "
                << r["stats"]["candidates"] << " candidates evaluated\n";
      int k = 0;
      for (const Json& g : r["grasps"]) {
        const Json& pos = g["hand_pose"]["position"];
        std::cout << "  #" << k++ << " epsilon " << g["quality"]["epsilon"].get<double>() << " total "
                  << g["quality"]["total"].get<double>() << "  hand at [" << pos[0].get<double>() << ", "
                  << pos[1].get<double>() << ", " << pos[2].get<double>() << "]\n";
      }
      return 0;
    }
    if (*call) {
      if (params_text == "-") params_text = ReadAll(std::cin);
      Json params = params_text.empty() ? Json::object() : Json::parse(params_text, nullptr, false);
      if (params.is_discarded()) {
        std::cerr << "imap call: params are not valid JSON\n";
        return 2;
      }
      std::cout << client.call(method, std::move(params), timeout).dump() << "\n";
      return 0;
    }
  } catch (const imap::RpcError& e) {
    return Fail(e);
  } catch (const imap::ConnectionError& e) {
    std::cerr << "imap: " << e.what() << "\n";
    return 3;
  } catch (const std::exception& e) {
    std::cerr << "imap: " << e.what() << "\n";
    return 2;
  }
  return 2;
}
