// imap: command-line client for imapd, one subcommand per method (clients/README.md).
// Exit codes, the same for every subcommand: 0 ok, 1 the server answered an error (its code
// printed), 2 usage (CLI11's own errors included), 3 connection failure or timeout,
// 130 cancelled by Ctrl-C (SIGINT: Cancel sent on the same connection, the server's answer
// awaited).
#include <signal.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <atomic>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <sstream>

#include "clients/cli/batch.h"
#include "clients/client.h"
#include "protocol/base64.h"
#include "protocol/error_codes.h"
#include "protocol/version.h"

namespace {

using imap::Json;

constexpr int kExitOk = 0;
constexpr int kExitServerError = 1;
constexpr int kExitUsage = 2;
constexpr int kExitConnection = 3;
constexpr int kExitCancelled = 130;

std::atomic<bool> g_interrupted{false};

extern "C" void OnSigint(int) { g_interrupted = true; }

/// A usage error found after parsing (exit code 2).
struct UsageError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

std::string ReadAll(std::istream& in) {
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

/// The text of FILE, or of stdin for "-".
std::string ReadFileOrStdin(const std::string& path) {
  if (path == "-") return ReadAll(std::cin);
  std::ifstream in(path, std::ios::binary);
  if (!in) throw UsageError("cannot open " + path);
  return ReadAll(in);
}

Json ParseJsonArg(const std::string& text, const std::string& what) {
  Json j = Json::parse(text, nullptr, false);
  if (j.is_discarded()) throw UsageError(what + " is not valid JSON");
  return j;
}

std::string Num(double v, int precision = 4) {
  std::ostringstream s;
  s << std::setprecision(precision) << v;
  return s.str();
}

std::string Fmt3(const Json& v) {
  if (!v.is_array() || v.size() < 3) return "-";
  std::ostringstream s;
  s.precision(6);
  s << "(" << v[0].get<double>() << ", " << v[1].get<double>() << ", " << v[2].get<double>() << ")";
  return s.str();
}

std::string Str(const Json& v) {
  if (v.is_string()) return v.get<std::string>();
  if (v.is_null()) return "-";
  return v.dump();
}

double NumOr(const Json& obj, const char* key, double fallback = 0.0) {
  return obj.is_object() && obj.contains(key) && obj[key].is_number() ? obj[key].get<double>() : fallback;
}

/// A plain text table: a header row and rows, columns padded to their widest cell.
class Table {
 public:
  explicit Table(std::vector<std::string> header) { rows_.push_back(std::move(header)); }
  void Add(std::vector<std::string> row) { rows_.push_back(std::move(row)); }
  void Print(std::ostream& out) const {
    std::vector<std::size_t> width(rows_[0].size(), 0);
    for (const auto& r : rows_)
      for (std::size_t i = 0; i < r.size() && i < width.size(); ++i) width[i] = std::max(width[i], r[i].size());
    for (const auto& r : rows_) {
      out << " ";
      for (std::size_t i = 0; i < r.size(); ++i) {
        out << " " << r[i];
        if (i + 1 < r.size()) out << std::string(width[i] - r[i].size(), ' ');
      }
      out << "\n";
    }
  }

 private:
  std::vector<std::vector<std::string>> rows_;
};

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

void PrintScenes(const Json& r) {
  std::cout << "active: " << Str(r["active"]) << "\n";
  Table t({"name", "version", "active", "robots", "objects", "supports", "source"});
  for (const Json& s : r["scenes"])
    t.Add({Str(s["name"]), Str(s.value("version", Json())), s.value("active", false) ? "yes" : "", s["robots"].dump(),
           s["objects"].dump(), s["supports"].dump(), Str(s["source"])});
  t.Print(std::cout);
}

void PrintWarnings(const Json& r) {
  if (!r.contains("warnings")) return;
  for (const Json& w : r["warnings"]) std::cout << "warning (" << Str(w["kind"]) << "): " << Str(w["message"]) << "\n";
}

void PrintLoadScene(const Json& r) {
  std::cout << "scene " << Str(r["name"]) << " loaded from " << Str(r["source"]) << ", version " << Str(r["version"])
            << "\n  robots " << r["robots"].dump() << "\n  objects " << r["objects"].dump() << "\n  supports "
            << r["supports"].dump() << "\n";
  PrintWarnings(r);
}

void PrintUpdateScene(const Json& r) {
  std::cout << "scene " << Str(r["scene"]) << " at version " << Str(r["version"])
            << (r.value("rebuild", false) ? ", roadmaps rebuilding" : "") << "\n";
  PrintWarnings(r);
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

void PrintGrasps(const Json& r) {
  std::cout << r["grasps"].size() << " grasps (" << r.value("end_effector", "") << ")";
  if (r.contains("robot")) std::cout << " for robot " << Str(r["robot"]);
  std::cout << ", " << NumOr(r["stats"], "elapsed_ms") << " ms, " << r["stats"]["evaluated"] << " of "
            << r["stats"]["candidates"] << " candidates evaluated\n";
  Table t({"#", "epsilon", "stability penalty", "total", "hand position [m]"});
  int k = 0;
  for (const Json& g : r["grasps"]) {
    const Json& q = g["quality"];
    t.Add({std::to_string(k++), Num(NumOr(q, "epsilon")), Num(NumOr(q, "stability_penalty")), Num(NumOr(q, "total")),
           Fmt3(g["hand_pose"]["position"])});
  }
  t.Print(std::cout);
}

void PrintDecompose(const Json& r) {
  std::cout << r["parts"].size() << " parts (" << Str(r["method"]) << ", " << Str(r["stop_reason"]) << "), "
            << NumOr(r["stats"], "cuts") << " cuts, max concavity " << Num(NumOr(r["stats"], "max_concavity"))
            << " m, " << NumOr(r["stats"], "elapsed_ms") << " ms\n";
  Table t({"part", "volume [m^3]", "hull volume [m^3]", "concavity [m]", "triangles"});
  int k = 0;
  for (const Json& p : r["parts"])
    t.Add({std::to_string(k++), Num(NumOr(p, "volume")), Num(NumOr(p, "hull_volume")), Num(NumOr(p, "concavity")),
           Str(p["triangles"])});
  t.Print(std::cout);
  if (r.contains("repaired"))
    for (const Json& line : r["repaired"]) std::cout << "repaired: " << Str(line) << "\n";
}

void PrintPlanPath(const Json& r) {
  std::cout << "path for " << Str(r["robot"]) << ": " << r["waypoints"].size() << " waypoints, length "
            << Num(NumOr(r, "length")) << ", planner " << Str(r["planner"]) << " (solved by " << Str(r["solved_by"])
            << "), " << Num(NumOr(r["stats"], "planning_time_ms")) << " ms planning\n";
  if (!r["attached"].is_null()) std::cout << "carrying " << Str(r["attached"]) << "\n";
  std::vector<std::string> header{"#"};
  for (const Json& n : r["joint_names"]) header.push_back(Str(n));
  Table t(header);
  int k = 0;
  for (const Json& w : r["waypoints"]) {
    std::vector<std::string> row{std::to_string(k++)};
    for (const Json& v : w) row.push_back(Num(v.get<double>()));
    t.Add(row);
  }
  t.Print(std::cout);
  PrintWarnings(r);
}

void PrintMotions(const Json& r) {
  std::cout << "motions:\n";
  Table t({"#", "type", "robot", "object", "length", "waypoints", "solved by"});
  int k = 0;
  for (const Json& m : r["motions"])
    t.Add({std::to_string(k++), Str(m["type"]), Str(m["robot"]), Str(m["object"]), Num(NumOr(m, "length")),
           std::to_string(m["waypoints"].size()), m.contains("solved_by") ? Str(m["solved_by"]) : ""});
  t.Print(std::cout);
}

void PrintTrace(const Json& r) {
  std::cout << "trace:\n";
  Table t({"state", "operator", "flag", "duration [ms]", "reason"});
  for (const Json& e : r["trace"])
    t.Add({Str(e["state"]), Str(e["operator"]), Str(e["flag"]), Num(NumOr(e, "duration_ms")), Str(e["reason"])});
  t.Print(std::cout);
}

void PrintPickPlace(const Json& r) {
  std::cout << Str(r["robot"]) << " moves " << Str(r["object"]) << " onto " << Str(r["final_support"]) << " at "
            << Fmt3(r["final_object_pose"]["position"]) << " m, " << r["motions"].size() << " motions, "
            << Num(NumOr(r["stats"], "planning_time_ms")) << " ms planning\n";
  PrintMotions(r);
  PrintTrace(r);
  PrintWarnings(r);
}

void PrintHandOver(const Json& r) {
  std::cout << Str(r["giver"]) << " hands " << Str(r["object"]) << " to " << Str(r["receiver"]);
  if (r.value("fallback", false)) std::cout << " (fallback: placed, " << Str(r["fallback_reason"]) << ")";
  std::cout << ", " << r["motions"].size() << " motions, " << Num(NumOr(r["stats"], "planning_time_ms"))
            << " ms planning\n";
  PrintMotions(r);
  PrintTrace(r);
  PrintWarnings(r);
}

/// Progress bar on stderr, one line redrawn.
class ProgressBar {
 public:
  explicit ProgressBar(bool on) : on_(on) {}
  ~ProgressBar() { Finish(); }
  imap::ProgressCallback Callback() {
    if (!on_) return nullptr;
    return [this](const imap::Progress& p) {
      const int width = 30;
      const int filled = static_cast<int>(std::clamp(p.fraction, 0.0, 1.0) * width + 0.5);
      std::string msg = p.message.substr(0, 60);
      std::fprintf(stderr, "\r\033[K[%s%s] %3d%% %s %s", std::string(static_cast<std::size_t>(filled), '#').c_str(),
                   std::string(static_cast<std::size_t>(width - filled), '.').c_str(),
                   static_cast<int>(p.fraction * 100 + 0.5), p.state.c_str(), msg.c_str());
      std::fflush(stderr);
      drawn_ = true;
    };
  }
  void Finish() {
    if (drawn_) std::fprintf(stderr, "\r\033[K");
    drawn_ = false;
  }

 private:
  bool on_;
  std::atomic<bool> drawn_{false};
};

/// Runs one request; Ctrl-C sends Cancel for it on the same connection. Returns the result;
/// throws RpcError / ConnectionError; sets `cancelled` when SIGINT arrived.
Json RunRequest(imap::Client& client, const std::string& method, Json params, std::optional<double> timeout_ms,
                bool progress, bool* cancelled) {
  ProgressBar bar(progress);
  imap::CallOptions options;
  options.timeout_ms = timeout_ms;
  options.on_progress = bar.Callback();
  imap::Pending<Json> pending = client.async_call(method, std::move(params), options);
  bool cancel_sent = false;
  while (pending.future.wait_for(std::chrono::milliseconds(5)) != std::future_status::ready) {
    if (g_interrupted && !cancel_sent && pending.id != 0) {
      cancel_sent = true;
      *cancelled = true;
      (void)client.async_cancel(pending.id);  // its reply (or error) does not matter: the request's does
    }
  }
  bar.Finish();
  if (g_interrupted) *cancelled = true;
  return pending.get();
}

int PrintRpcError(const imap::RpcError& e) {
  std::cerr << "imap: error " << e.code() << " (" << imap::protocol::ErrorName(e.code()) << "): " << e.what();
  if (!e.data().is_null()) std::cerr << " " << e.data().dump();
  std::cerr << "\n";
  return kExitServerError;
}

/// Object source options shared by inspect, grasp and decompose.
struct ObjectArgs {
  std::string mesh, remote, shape, params = "{}", scene_object;
  double scale = 1.0;

  void Add(CLI::App* cmd, bool with_scene_object) {
    cmd->add_option("MESH", mesh, "Local mesh file (stl, obj, ply, off, glb), sent inline");
    cmd->add_option("--remote", remote, "A file relative to the server's models root instead");
    cmd->add_option("--shape", shape, "A procedural shape instead (box, mug, icosphere, torus, ...)");
    cmd->add_option("--params", params, "Shape parameters (JSON object)");
    cmd->add_option("--scale", scale, "Uniform scale")->capture_default_str();
    if (with_scene_object) cmd->add_option("--scene-object", scene_object, "An object of the server's scene instead");
  }

  Json Spec(const std::string& command) const {
    const int sources = !mesh.empty() + !remote.empty() + !shape.empty() + !scene_object.empty();
    if (sources != 1)
      throw UsageError("imap " + command + ": give exactly one of MESH, --remote FILE, --shape NAME" +
                       (command == "inspect" ? "" : ", --scene-object NAME"));
    imap::protocol::ObjectSpec spec;
    if (!scene_object.empty()) return Json{{"scene_object", scene_object}};
    if (!mesh.empty()) {
      try {
        spec = imap::ObjectFromLocalFile(mesh);
      } catch (const std::runtime_error& e) {
        throw UsageError(e.what());
      }
    } else if (!remote.empty()) {
      spec.kind = imap::protocol::ObjectSpec::Kind::kFile;
      spec.file = remote;
    } else {
      spec.kind = imap::protocol::ObjectSpec::Kind::kShape;
      spec.shape = shape;
      spec.shape_params = ParseJsonArg(params, "--params");
      if (!spec.shape_params.is_object()) throw UsageError("imap " + command + ": --params must be a JSON object");
    }
    spec.scale = scale;
    return imap::protocol::ToJson(spec);
  }
};

/// Writes Decompose's exported `files` to `dir` (each under its own name) or the single GLB to `glb`.
void WriteExports(const Json& r, const std::string& dir, const std::string& glb) {
  for (const Json& f : r["files"]) {
    const std::string bytes = imap::protocol::DecodeBase64(f["base64"].get<std::string>()).value_or("");
    std::filesystem::path path = glb.empty() ? std::filesystem::path(dir) / f["name"].get<std::string>()
                                             : std::filesystem::path(glb);
    std::ofstream out(path, std::ios::binary);
    if (!out) throw UsageError("cannot write " + path.string());
    out << bytes;
    std::cerr << "wrote " << path.string() << " (" << bytes.size() << " bytes)\n";
  }
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"imap: client for the imapd planning daemon (exit codes: 0 ok, 1 server error, 2 usage, "
               "3 connection, 130 cancelled)"};
  app.set_version_flag("--version", std::string("imap ") + std::string(imap::protocol::kSoftwareVersion) +
                                        " (protocol " + std::string(imap::protocol::kProtocolVersion) + ")");
  imap::ClientOptions options;
  bool json_output = false;
  bool progress_on = false, progress_off = false;
  double timeout_ms = 0;
  int connect_timeout_ms = 5000;
  app.add_option("--host", options.host, "Server host")->capture_default_str();
  app.add_option("--port", options.port, "Server port")->capture_default_str();
  app.add_option("--token", options.token, "Shared secret (sent as \"auth\")");
  app.add_option("--timeout-ms", timeout_ms, "Request deadline [ms] (default: the server's)");
  app.add_option("--connect-timeout-ms", connect_timeout_ms, "Connect timeout [ms]")->capture_default_str();
  app.add_flag("--json", json_output, "Machine output: the raw result JSON (anywhere on the line)");
  app.add_flag("--progress", progress_on, "Progress bar on stderr (default: when stderr is a terminal)");
  app.add_flag("--no-progress", progress_off, "No progress bar");
  app.require_subcommand(1);
  app.fallthrough();

  auto* status = app.add_subcommand("status", "Server status");
  auto* scenes = app.add_subcommand("scenes", "The loaded scenes");

  auto* load_scene = app.add_subcommand("load-scene", "Load a scene and make it active (LoadScene)");
  std::string scene_file, scene_remote;
  bool scene_replace = false;
  load_scene->add_option("FILE", scene_file, "A local scene file (JSON) sent inline, or - for stdin");
  load_scene->add_option("--remote", scene_remote, "A file of the server's scenes directory instead");
  load_scene->add_flag("--replace", scene_replace, "Replace a loaded scene of the same name");

  auto* update_scene = app.add_subcommand("update-scene", "Edit the active scene (UpdateScene)");
  std::string edits_file;
  long long if_version = -1;
  update_scene->add_option("EDITS", edits_file, "A JSON array of edits (or {\"edits\": [...]}), or - for stdin")
      ->required();
  update_scene->add_option("--if-version", if_version, "Apply only at this scene version");

  auto* inspect = app.add_subcommand("inspect", "Mesh report: validation, mass properties, hull");
  ObjectArgs inspect_object;
  double density = 1.0;
  inspect_object.Add(inspect, false);
  inspect->add_option("--density", density, "Density [kg/m^3]")->capture_default_str();

  auto* grasp = app.add_subcommand("grasp", "Plan grasps (GraspPlan) on a mesh, a shape or a scene object");
  ObjectArgs grasp_object;
  std::string end_effector, grasp_robot;
  int max_grasps = 5;
  long long grasp_seed = 0;
  grasp_object.Add(grasp, true);
  grasp->add_option("--end-effector", end_effector, "gripper3 | barrett | human_hand");
  grasp->add_option("--robot", grasp_robot, "Plan for this scene robot (needs --scene-object)");
  grasp->add_option("--max-grasps", max_grasps, "Grasps to return")->capture_default_str();
  grasp->add_option("--seed", grasp_seed, "Random seed")->capture_default_str();

  auto* decompose = app.add_subcommand("decompose", "Convex decomposition (Decompose)");
  ObjectArgs decompose_object;
  std::string decompose_method, out_dir, glb_file, out_format = "obj";
  double lambda = 0;
  int max_parts = 0;
  decompose_object.Add(decompose, true);
  decompose->add_option("--method", decompose_method, "acd (default) | iad | exact");
  decompose->add_option("--lambda", lambda, "ACD tolerance (relative to the bounding-box diagonal)");
  decompose->add_option("--max-parts", max_parts, "ACD part limit");
  auto* out_opt = decompose->add_option("--out", out_dir, "Write each part to DIR/part_<i>.<format>");
  decompose->add_option("--format", out_format, "Format of --out: obj | stl | ply | glb")->capture_default_str();
  decompose->add_option("--glb", glb_file, "Write every part into one GLB file")->excludes(out_opt);

  auto* plan = app.add_subcommand("plan", "A collision-free motion of a scene robot (PlanPath)");
  std::string plan_robot, plan_goal, plan_grasp_of, plan_planner;
  long long plan_seed = -1;
  double plan_time_limit = 0;
  plan->add_option("--robot", plan_robot, "The scene robot")->required();
  auto* goal_opt = plan->add_option("--goal", plan_goal, "The goal {joint: value} (JSON)");
  plan->add_option("--grasp-of", plan_grasp_of, "Go to the best grasp of this scene object (GraspPlan first)")
      ->excludes(goal_opt);
  plan->add_option("--planner", plan_planner, "roadmap | rrt_connect | rrt | prm | visibility_prm");
  plan->add_option("--seed", plan_seed, "Random seed");
  plan->add_option("--time-limit", plan_time_limit, "Planning time limit [s]");

  auto* pickplace = app.add_subcommand("pickplace", "Pick an object and place it (PickPlace)");
  std::string pp_robot, pp_object, pp_place, pp_pose, pp_support, pp_planner;
  long long pp_seed = -1;
  double pp_time_limit = 0;
  pickplace->add_option("--robot", pp_robot, "The scene robot")->required();
  pickplace->add_option("--object", pp_object, "The scene object")->required();
  auto* place_opt = pickplace->add_option("--place", pp_place, "Anywhere stable on this support");
  pickplace->add_option("--pose", pp_pose, "Exactly at this pose (JSON), on --support or the one under it")
      ->excludes(place_opt);
  pickplace->add_option("--support", pp_support, "The support of --pose");
  pickplace->add_option("--planner", pp_planner, "roadmap | rrt_connect | rrt | prm | visibility_prm");
  pickplace->add_option("--seed", pp_seed, "Random seed");
  pickplace->add_option("--time-limit", pp_time_limit, "Task time limit [s]");

  auto* handover = app.add_subcommand("handover", "Pass an object between two robots (HandOver)");
  std::string ho_giver, ho_receiver, ho_object, ho_planner;
  long long ho_seed = -1;
  double ho_time_limit = 0;
  handover->add_option("--giver", ho_giver, "The robot holding out the object")->required();
  handover->add_option("--receiver", ho_receiver, "The robot taking it")->required();
  handover->add_option("--object", ho_object, "The scene object")->required();
  handover->add_option("--planner", ho_planner, "roadmap | rrt_connect | rrt | prm | visibility_prm");
  handover->add_option("--seed", ho_seed, "Random seed");
  handover->add_option("--time-limit", ho_time_limit, "Task time limit [s]");

  auto* cancel = app.add_subcommand("cancel", "Cancel request ID of this connection (Cancel; see clients/README.md)");
  long long cancel_id = 0;
  cancel->add_option("ID", cancel_id, "Request id")->required();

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

  for (CLI::App* sub : app.get_subcommands({})) sub->fallthrough();

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    // --help and --version exit 0; every other parse error is a usage error (2).
    return app.exit(e) == 0 ? kExitOk : kExitUsage;
  }
  options.connect_timeout = std::chrono::milliseconds(connect_timeout_ms);
  const std::optional<double> timeout = timeout_ms > 0 ? std::optional<double>(timeout_ms) : std::nullopt;
  const bool progress = progress_off ? false : (progress_on || isatty(STDERR_FILENO) != 0);

  struct sigaction sa {};
  sa.sa_handler = OnSigint;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = SA_RESETHAND;  // a second Ctrl-C ends the process at once
  sigaction(SIGINT, &sa, nullptr);

  bool cancelled = false;
  try {
    if (*batch) {
      batch_options.progress = progress;
      batch_options.timeout_ms = timeout;
      if (batch_file == "-") return imap::cli::RunBatch(options, batch_options, std::cin, std::cout);
      std::ifstream in(batch_file);
      if (!in) throw UsageError("cannot open " + batch_file);
      return imap::cli::RunBatch(options, batch_options, in, std::cout);
    }

    // Build the request first: a usage error needs no connection.
    std::string m;
    Json params = Json::object();
    void (*print)(const Json&) = nullptr;
    if (*status) {
      m = "Status";
      print = PrintStatus;
    } else if (*scenes) {
      m = "Scenes";
      print = PrintScenes;
    } else if (*load_scene) {
      m = "LoadScene";
      print = PrintLoadScene;
      if (scene_file.empty() == scene_remote.empty()) throw UsageError("imap load-scene: give FILE (or -) or --remote NAME");
      if (!scene_remote.empty()) params["file"] = scene_remote;
      else params["scene"] = ParseJsonArg(ReadFileOrStdin(scene_file), scene_file);
      if (scene_replace) params["replace"] = true;
    } else if (*update_scene) {
      m = "UpdateScene";
      print = PrintUpdateScene;
      Json edits = ParseJsonArg(ReadFileOrStdin(edits_file), edits_file);
      if (edits.is_array()) params["edits"] = edits;
      else if (edits.is_object()) params = edits;
      else throw UsageError("imap update-scene: EDITS must be a JSON array of edits or an object {\"edits\": [...]}");
      if (if_version >= 0) params["if_version"] = if_version;
    } else if (*inspect) {
      m = "Inspect";
      print = PrintInspect;
      params = Json{{"object", inspect_object.Spec("inspect")}, {"density", density}};
    } else if (*grasp) {
      m = "GraspPlan";
      print = PrintGrasps;
      params = Json{{"object", grasp_object.Spec("grasp")}, {"max_grasps", max_grasps}, {"seed", grasp_seed}};
      if (!end_effector.empty()) params["end_effector"] = end_effector;
      if (!grasp_robot.empty()) params["robot"] = grasp_robot;
    } else if (*decompose) {
      m = "Decompose";
      print = PrintDecompose;
      params = Json{{"object", decompose_object.Spec("decompose")}, {"output", "summary"}};
      if (!decompose_method.empty()) params["method"] = decompose_method;
      if (lambda > 0) params["lambda"] = lambda;
      if (max_parts > 0) params["max_parts"] = max_parts;
      if (!out_dir.empty()) {
        std::error_code ec;
        std::filesystem::create_directories(out_dir, ec);
        if (ec) throw UsageError("cannot create " + out_dir + ": " + ec.message());
        params["export"] = {{"format", out_format}};
      }
      if (!glb_file.empty()) params["export"] = {{"format", "glb"}, {"single_file", true}};
    } else if (*plan) {
      m = "PlanPath";
      print = PrintPlanPath;
      if (plan_goal.empty() == plan_grasp_of.empty()) throw UsageError("imap plan: give --goal JSON or --grasp-of OBJECT");
      params["robot"] = plan_robot;
      if (!plan_goal.empty()) {
        params["goal"] = ParseJsonArg(plan_goal, "--goal");
        if (!params["goal"].is_object()) throw UsageError("imap plan: --goal must be a JSON object {joint: value}");
      }
      if (!plan_planner.empty()) params["planner"] = plan_planner;
      if (plan_seed >= 0) params["seed"] = plan_seed;
      if (plan_time_limit > 0) params["time_limit"] = plan_time_limit;
    } else if (*pickplace) {
      m = "PickPlace";
      print = PrintPickPlace;
      if (pp_place.empty() == pp_pose.empty()) throw UsageError("imap pickplace: give --place SUPPORT or --pose JSON");
      params = Json{{"robot", pp_robot}, {"object", pp_object}};
      if (!pp_place.empty()) {
        params["place"] = {{"support", pp_place}};
      } else {
        params["place"] = {{"pose", ParseJsonArg(pp_pose, "--pose")}};
        if (!pp_support.empty()) params["place"]["support"] = pp_support;
      }
      if (!pp_planner.empty()) params["planner"] = pp_planner;
      if (pp_seed >= 0) params["seed"] = pp_seed;
      if (pp_time_limit > 0) params["time_limit"] = pp_time_limit;
    } else if (*handover) {
      m = "HandOver";
      print = PrintHandOver;
      params = Json{{"giver", ho_giver}, {"receiver", ho_receiver}, {"object", ho_object}};
      if (!ho_planner.empty()) params["planner"] = ho_planner;
      if (ho_seed >= 0) params["seed"] = ho_seed;
      if (ho_time_limit > 0) params["time_limit"] = ho_time_limit;
    } else if (*cancel) {
      m = "Cancel";
      params = Json{{"id", cancel_id}};
    } else if (*call) {
      m = method;
      if (params_text == "-") params_text = ReadAll(std::cin);
      params = params_text.empty() ? Json::object() : ParseJsonArg(params_text, "params");
    }

    imap::Client client(options);
    if (*plan && !plan_grasp_of.empty()) {
      // The goal is the best grasp's configuration, reached with a straight approach.
      const Json g = RunRequest(client, "GraspPlan",
                                Json{{"object", {{"scene_object", plan_grasp_of}}}, {"robot", plan_robot}, {"max_grasps", 1}},
                                timeout, progress, &cancelled);
      if (cancelled) return kExitCancelled;
      if (g["grasps"].empty()) {
        std::cerr << "imap plan: no grasp of " << plan_grasp_of << " for " << plan_robot << "\n";
        return kExitServerError;
      }
      params["goal"] = g["grasps"][0]["robot_configuration"];
      params["approach"] = {{"object", plan_grasp_of}};
    }
    const Json r = RunRequest(client, m, std::move(params), timeout, progress, &cancelled);
    if (cancelled) {
      std::cerr << "imap: interrupted\n";
      return kExitCancelled;
    }
    if (*decompose && (!out_dir.empty() || !glb_file.empty())) WriteExports(r, out_dir, glb_file);
    if (json_output || !print) {
      std::cout << r.dump() << "\n";
    } else {
      print(r);
    }
    return kExitOk;
  } catch (const imap::RpcError& e) {
    if (cancelled) {
      std::cerr << "imap: cancelled (" << e.code() << " " << imap::protocol::ErrorName(e.code()) << ")\n";
      return kExitCancelled;
    }
    return PrintRpcError(e);
  } catch (const imap::ConnectionError& e) {
    std::cerr << "imap: " << e.what() << "\n";
    return kExitConnection;
  } catch (const imap::ReplyError& e) {
    std::cerr << "imap: " << e.what() << "\n";
    return kExitConnection;
  } catch (const UsageError& e) {
    std::cerr << "imap: " << e.what() << "\n";
    return kExitUsage;
  } catch (const std::exception& e) {
    std::cerr << "imap: " << e.what() << "\n";
    return kExitUsage;
  }
}
