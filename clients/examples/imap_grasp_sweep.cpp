// A batch grasp sweep: GraspPlan of every mesh file (stl, obj, ply, off, glb) of a folder, all
// requests pipelined on one connection (async_grasp_plan), and a CSV of the grasp qualities on
// stdout, one row per file in name order:
//   file,grasps,best_epsilon,best_total,elapsed_ms,error
// A file the server refuses gets its error code in `error` (the other columns empty). Exit 0
// when every file was planned, 1 when some were refused, 2 for a bad folder, 3 on a connection
// failure.
//   imap_grasp_sweep DIR [HOST [PORT]]
#include <algorithm>
#include <filesystem>
#include <iostream>
#include <string>
#include <vector>

#include "clients/client.h"

namespace pc = imap::protocol;

int main(int argc, char** argv) {
  if (argc < 2) {
    std::cerr << "usage: imap_grasp_sweep DIR [HOST [PORT]]\n";
    return 2;
  }
  imap::ClientOptions options;
  if (argc > 2) options.host = argv[2];
  if (argc > 3) options.port = static_cast<uint16_t>(std::stoi(argv[3]));
  std::vector<std::filesystem::path> files;
  std::error_code ec;
  for (const auto& entry : std::filesystem::directory_iterator(argv[1], ec)) {
    std::string ext = entry.path().extension().string();
    std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
    if (entry.is_regular_file() && (ext == ".stl" || ext == ".obj" || ext == ".ply" || ext == ".off" || ext == ".glb"))
      files.push_back(entry.path());
  }
  if (ec) {
    std::cerr << "imap_grasp_sweep: " << argv[1] << ": " << ec.message() << "\n";
    return 2;
  }
  std::sort(files.begin(), files.end());
  try {
    imap::Client client(options);
    std::vector<imap::Pending<pc::GraspPlanResult>> pending;
    for (const auto& f : files) {
      pc::GraspPlanRequest request;
      request.object = imap::ObjectFromLocalFile(f.string());
      request.max_grasps = 3;
      request.seed = 1;
      pending.push_back(client.async_grasp_plan(request));  // all in flight at once
    }
    int refused = 0;
    std::cout << "file,grasps,best_epsilon,best_total,elapsed_ms,error\n";
    for (std::size_t i = 0; i < files.size(); ++i) {
      std::cout << files[i].filename().string() << ",";
      try {
        const pc::GraspPlanResult r = pending[i].get();
        if (r.grasps.empty()) std::cout << "0,,," << r.stats.elapsed_ms << ",\n";
        else
          std::cout << r.grasps.size() << "," << r.grasps[0].quality.epsilon << "," << r.grasps[0].quality.total << ","
                    << r.stats.elapsed_ms << ",\n";
      } catch (const imap::RpcError& e) {
        std::cout << ",,,," << e.code() << "\n";
        ++refused;
      }
    }
    return refused > 0 ? 1 : 0;
  } catch (const imap::ClientError& e) {
    std::cerr << "imap_grasp_sweep: " << e.what() << "\n";
    return 3;
  } catch (const std::runtime_error& e) {  // ObjectFromLocalFile: an unreadable file
    std::cerr << "imap_grasp_sweep: " << e.what() << "\n";
    return 2;
  }
}
