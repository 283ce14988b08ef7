// A supervisor loop: each task is a PickPlace; its final_world (where the robot and the objects
// end) is applied to the server's scene with UpdateScene {"op": "set_world"}, so the next task
// starts exactly where the last one ended. Prints one line per task; exit 0 when every task
// succeeded, 1 when one failed (the server's error printed), 3 on a connection failure.
//   imap_supervisor [HOST [PORT]]
#include <iostream>
#include <string>
#include <vector>

#include "clients/client.h"

namespace pc = imap::protocol;

struct Task {
  std::string robot, object, support;
};

int main(int argc, char** argv) {
  imap::ClientOptions options;
  if (argc > 1) options.host = argv[1];
  if (argc > 2) options.port = static_cast<uint16_t>(std::stoi(argv[2]));
  // The glass of the bundled default scene to the kitchen table and back.
  const std::vector<Task> tasks = {{"jido", "glass", "kitchen_table"}, {"jido", "glass", "living_table"}};
  try {
    imap::Client client(options);
    for (std::size_t i = 0; i < tasks.size(); ++i) {
      pc::PickPlaceRequest request;
      request.robot = tasks[i].robot;
      request.object = tasks[i].object;
      request.place.support = tasks[i].support;
      request.motion.planner = "rrt_connect";
      request.seed = 2;
      request.time_limit = 120;
      imap::Expected<pc::PickPlaceResult> done = client.try_pick_place(request);
      if (!done) {
        std::cerr << "task " << i + 1 << " failed: " << done.error().code << " " << done.error().message << "\n";
        return done.error().kind == imap::CallError::Kind::kRpc ? 1 : 3;
      }
      double length = 0;
      for (const pc::Motion& m : done->motions) length += m.length;
      // Where this task ended is where the next one starts.
      pc::SceneEdit edit;
      edit.op = pc::SceneEdit::Op::kSetWorld;
      edit.world = done->final_world;
      const pc::UpdateSceneResult applied = client.update_scene(pc::UpdateSceneRequest{{edit}, std::nullopt});
      const pc::Vec3& at = done->final_object_pose.position;
      std::cout << "task " << i + 1 << ": " << request.robot << " put " << request.object << " on "
                << done->final_support.value_or("-") << " at (" << at[0] << ", " << at[1] << ", " << at[2] << "), "
                << done->motions.size() << " motions, length " << length << ", scene version " << applied.version
                << "\n";
    }
    return 0;
  } catch (const imap::RpcError& e) {
    std::cerr << "imap_supervisor: server error " << e.code() << ": " << e.what() << "\n";
    return 1;
  } catch (const imap::ClientError& e) {
    std::cerr << "imap_supervisor: " << e.what() << "\n";
    return 3;
  }
}
