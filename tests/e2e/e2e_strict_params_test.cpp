// Strict params end to end (issue 17, defects 6 and 12): every method refuses unknown params
// with -32602 naming the field and the close known name, refuses wrong types and out-of-range
// values naming the field, and refuses geometry outside the working range (|x| <= 1e4 m after
// scale and pose, scale in [1e-6, 1e6]) instead of aborting in the ray caster; the server
// answers Status afterwards.
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "clients/client.h"
#include "protocol/error_codes.h"
#include "tests/e2e/imapd_fixture.h"

namespace imap {
namespace {

namespace pc = imap::protocol;
using Json = nlohmann::json;

class StrictParamsE2eTest : public e2e::ImapdSuite<StrictParamsE2eTest> {
 protected:
  static void SetUpTestSuite() { StartImapd({"--workers", "2"}); }
  /// The error code of `method` on a new connection (0 when it succeeds) and its message.
  static int Call(const std::string& method, const Json& params, std::string* message) {
    Client c = Connect();
    message->clear();
    return e2e::ErrorCode(c, method, params, message);
  }
  /// Expects -32602 whose message contains `expected`.
  static void ExpectInvalid(const std::string& method, const std::string& params, const std::string& expected) {
    std::string msg;
    EXPECT_EQ(Call(method, Json::parse(params), &msg), pc::kInvalidParams) << method << " " << params << ": " << msg;
    EXPECT_NE(msg.find(expected), std::string::npos) << method << " " << params << "\n  message: " << msg
                                                     << "\n  expected: " << expected;
  }
  static void ExpectServerAnswers() {
    Client c = Connect();
    const Json s = c.call("Status", Json::object());
    EXPECT_EQ(s["protocol"], "imap/1");
  }
};

constexpr const char* kBox = R"({"shape":"box","params":{"sx":0.05,"sy":0.07,"sz":0.12}})";

std::string With(const std::string& head, const std::string& tail) { return "{" + head + "," + tail + "}"; }

TEST_F(StrictParamsE2eTest, ATypoOfARealParamIsRefusedWithTheKnownName) {
  const std::string object = std::string(R"("object":)") + kBox;
  ExpectInvalid("Status", R"({"verbose":true})", "params.verbose is not a parameter of Status");
  ExpectInvalid("Cancel", R"({"idd":7})", "params.idd is not a parameter of Cancel; did you mean id?");
  ExpectInvalid("Scenes", R"({"name":"default"})", "params.name is not a parameter of Scenes (it takes none)");
  ExpectInvalid("LoadScene", R"({"flie":"default.json"})",
                "params.flie is not a parameter of LoadScene; did you mean file?");
  ExpectInvalid("Inspect", With(object, R"("densty":2)"),
                "params.densty is not a parameter of Inspect; did you mean density?");
  ExpectInvalid("GraspPlan", With(object, R"("max_grasp":3)"),
                "params.max_grasp is not a parameter of GraspPlan; did you mean max_grasps?");
  ExpectInvalid("Decompose", With(object, R"("max_part":3)"),
                "params.max_part is not a parameter of Decompose; did you mean max_parts?");
  ExpectInvalid("PlanPath", R"({"robot":"jido","goal":{"base_x":1.0},"simplfy":false})",
                "params.simplfy is not a parameter of PlanPath; did you mean simplify?");
  ExpectInvalid("PickPlace", R"({"robot":"jido","object":"glass","place":{"support":"kitchen_table"},"alow_regrasp":false})",
                "params.alow_regrasp is not a parameter of PickPlace; did you mean allow_regrasp?");
  ExpectInvalid("HandOver", R"({"giver":"jido","receiver":"jido2","object":"glass","allow_fallbak":false})",
                "params.allow_fallbak is not a parameter of HandOver; did you mean allow_fallback?");
  // Nested objects: the member of its object.
  ExpectInvalid("GraspPlan", With(object, R"("frames":{"tilt_step":2})"),
                "params.frames.tilt_step is not a member of params.frames; did you mean tilt_steps?");
  ExpectInvalid("Inspect", R"({"object":{"shape":"box","params":{"sx":0.1,"sy":0.1,"sz":0.1},"pose":{"positon":[0,0,1]}}})",
                "params.object.pose.positon is not a member of params.object.pose; did you mean position?");
  ExpectInvalid("Inspect", R"({"object":{"shape":"cube","params":{"sid":0.1}}})",
                "params.object.params.sid is not a parameter of shape cube; did you mean side?");
  ExpectInvalid("Decompose", With(object, R"("export":{"format":"glb","singel_file":true})"),
                "params.export.singel_file is not a member of params.export; did you mean single_file?");
  ExpectInvalid("GraspPlan", With(object, R"("decomposition":{"stratgy":"complete"})"),
                "params.decomposition.stratgy is not a member of params.decomposition; did you mean strategy?");
  ExpectInvalid("PlanPath", R"({"robot":"jido","goal":{"base_x":1.0},"attach":{"object":"glass","lnk":"x"}})",
                "params.attach.lnk is not a member of params.attach; did you mean link?");
  ExpectInvalid("HandOver", R"({"giver":"jido","receiver":"jido2","object":"glass","exchange_region":{"min":[0,0],"mx":[1,1]}})",
                "params.exchange_region.mx is not a member of params.exchange_region; did you mean max?");
  ExpectServerAnswers();
}

TEST_F(StrictParamsE2eTest, AWrongTypeOfEveryClassIsRefusedNamingTheField) {
  const std::string object = std::string(R"("object":)") + kBox;
  // number
  ExpectInvalid("Inspect", With(object, R"("density":"1")"), "params.density must be");
  ExpectInvalid("GraspPlan", With(object, R"("frames":{"tilt_angle":"0.1"})"), "params.frames.tilt_angle must be");
  ExpectInvalid("PlanPath", R"({"robot":"jido","goal":{"base_x":"1"}})", "params.goal.base_x must be");
  ExpectInvalid("GraspPlan", With(object, R"("hand":{"coupling":0.5})"),
                "params.hand.coupling is not a member of params.hand (gripper3)");
  // boolean
  ExpectInvalid("PlanPath", R"({"robot":"jido","goal":{"base_x":1.0},"simplify":"yes"})", "params.simplify must be a boolean");
  ExpectInvalid("Decompose", With(object, R"("export":{"format":"glb","single_file":1})"),
                "params.export.single_file must be a boolean");
  ExpectInvalid("HandOver", R"({"giver":"jido","receiver":"jido2","object":"glass","allow_fallback":"no"})",
                "params.allow_fallback must be a boolean");
  // string
  ExpectInvalid("GraspPlan", With(object, R"("end_effector":3)"), "params.end_effector must be a string");
  ExpectInvalid("PlanPath", R"({"robot":"jido","goal":{"base_x":1.0},"planner":true})", "params.planner must be a string");
  ExpectInvalid("Decompose", With(object, R"("output":1)"), "params.output must be a string");
  // object
  ExpectInvalid("GraspPlan", With(object, R"("stability":[0,0.5,1])"), "params.stability must be an object");
  ExpectInvalid("PlanPath", R"({"robot":"jido","goal":[1,2]})", "params.goal must be an object");
  ExpectInvalid("PickPlace", R"({"robot":"jido","object":"glass","place":"kitchen_table"})", "params.place must be an object");
  ExpectInvalid("Inspect", R"({"object":"box"})", "params.object must be an object");
  // array
  ExpectInvalid("GraspPlan", With(object, R"("obstacles":{})"), "params.obstacles must be an array");
  ExpectInvalid("Decompose", With(object, R"("method":"iad","iad":{"axes":1})"), "params.iad.axes must be an array");
  ExpectInvalid("PickPlace", R"({"robot":"jido","object":"glass","place":{"support":"kitchen_table","region":"x"}})",
                "params.place.region must be an array");
  ExpectInvalid("HandOver", R"({"giver":"jido","receiver":"jido2","object":"glass","exchange_region":{"min":3,"max":[1,1]}})",
                "params.exchange_region.min must be [x, y]");
  ExpectServerAnswers();
}

TEST_F(StrictParamsE2eTest, OutOfRangeValuesAreRefusedNamingTheField) {
  const std::string object = std::string(R"("object":)") + kBox;
  ExpectInvalid("GraspPlan", With(object, R"("friction":1e300)"), "params.friction must be a number in (0, 10]");
  ExpectInvalid("GraspPlan", With(object, R"("stability":{"inner":5})"), "params.stability.inner must be a number in [0, 1]");
  ExpectInvalid("GraspPlan", With(object, R"("hand":{"max_opening":50})"), "params.hand.max_opening must be a number in (0, 1]");
  ExpectInvalid("Inspect", With(object, R"("density":1e300)"), "params.density must be a number in (0, 100000]");
  ExpectInvalid("PlanPath", R"({"robot":"jido","goal":{"base_x":1.0},"approach":{"distance":1e300}})",
                "params.approach.distance must be a number in [0, 1]");
  ExpectInvalid("PlanPath", R"({"robot":"jido","goal":{"base_x":1.0},"approach":{"direction":[0,0,0]}})",
                "params.approach.direction must be a vector of length");
  ExpectInvalid("PlanPath", R"({"robot":"jido","goal":{"base_x":1.0},"resolution":1e-300})",
                "params.resolution must be a number in [0.0001, 0.5]");
  ExpectInvalid("PlanPath", R"({"robot":"jido","goal":{"base_x":1e300}})", "params.goal.base_x must be a number in");
  ExpectServerAnswers();
}

// Defect 12's named examples: each was accepted (and a default used) before.
TEST_F(StrictParamsE2eTest, MalformedPlaceFlagsAndNestedShapesAreRefused) {
  const std::string pick = R"("robot":"jido","object":"glass")";
  for (const char* radius : {R"("0.2")", "[0.2]", R"({"r":0.2})"}) {
    // On a named place: a wrong type; on a support: not a member of that kind of place.
    ExpectInvalid("PickPlace", With(pick, std::string(R"("place":{"place":"kitchen_table_free","radius":)") + radius + "}"),
                  "params.place.radius must be a number in (0, 5]");
    ExpectInvalid("PickPlace", With(pick, std::string(R"("place":{"support":"kitchen_table","radius":)") + radius + "}"),
                  "params.place.radius is not a member of params.place (a support)");
  }
  // Flags: where a method does not take them they are refused, not ignored.
  ExpectInvalid("PickPlace", With(pick, R"("place":{"support":"kitchen_table"},"simplify":"no")"),
                "params.simplify is not a parameter of PickPlace");
  ExpectInvalid("GraspPlan", std::string(R"({"object":)") + kBox + R"(,"repair":"yes"})",
                "params.repair is not a parameter of GraspPlan");
  ExpectInvalid("GraspPlan", std::string(R"({"object":)") + kBox + R"(,"decomposition":{"repair":"yes"}})",
                "params.decomposition.repair must be a boolean");
  ExpectInvalid("Decompose", std::string(R"({"object":)") + kBox + R"(,"repair":1})", "params.repair must be a boolean");
  ExpectInvalid("HandOver", R"({"giver":"jido","receiver":"jido2","object":"glass","allow_regrasp":0})",
                "params.allow_regrasp is not a parameter of HandOver");
  ExpectInvalid("PickPlace", With(pick, R"("place":{"support":"kitchen_table"},"allow_regrasp":"false")"),
                "params.allow_regrasp must be a boolean");
  // object_poses entries, approach, frames, stability of the wrong shape.
  ExpectInvalid("PickPlace", With(pick, R"("place":{"support":"kitchen_table"},"object_poses":{"glass":{"xyz":[3,1,0.8]}})"),
                "params.object_poses.glass.xyz is not a member of params.object_poses.glass");
  ExpectInvalid("PlanPath", R"({"robot":"jido","goal":{"base_x":1.0},"object_poses":{"mug":[3,1,0.8]}})",
                "params.object_poses.mug must be an object");
  ExpectInvalid("PlanPath", R"({"robot":"jido","goal":{"base_x":1.0},"approach":{"distanse":0.1}})",
                "params.approach.distanse is not a member of params.approach; did you mean distance?");
  ExpectInvalid("PlanPath", R"({"robot":"jido","goal":{"base_x":1.0},"approach":[0,0,1]})",
                "params.approach must be an object");
  ExpectInvalid("GraspPlan", std::string(R"({"object":)") + kBox + R"(,"frames":{"rolls":4}})",
                "params.frames.rolls is not a member of params.frames");
  ExpectInvalid("GraspPlan", std::string(R"({"object":)") + kBox + R"(,"stability":{"inner":0,"midle":0.5}})",
                "params.stability.midle is not a member of params.stability; did you mean middle?");
  // With a robot the free-hand members do not apply and are refused, not ignored.
  ExpectInvalid("GraspPlan", R"({"object":{"scene_object":"bottle"},"robot":"jido","hand":"big"})",
                "params.hand applies to the free hand only");
  ExpectInvalid("GraspPlan", R"({"object":{"scene_object":"bottle","scale":2},"robot":"jido"})",
                "params.object.scale does not apply with params.robot");
  ExpectServerAnswers();
}

TEST_F(StrictParamsE2eTest, GeometryOutsideTheWorkingRangeIsRefusedAndTheServerLives) {
  // Defect 6: scale 1.8e19 aborted the daemon in Embree's ray.valid().
  ExpectInvalid("GraspPlan", R"({"object":{"shape":"box","scale":1.8e19}})",
                "params.object.scale must be a number in [1e-06, 1e+06]");
  ExpectServerAnswers();
  ExpectInvalid("GraspPlan", R"({"object":{"shape":"box","pose":{"position":[1e300,0,0]}}})",
                "params.object.pose.position must be [x, y, z] with |x|, |y|, |z| <= 10000");
  ExpectServerAnswers();
  const std::string tet = R"([[0,0,0],[0.1,0,0],[0,0.1,0],[0,0,0.1]],"triangles":[[0,2,1],[0,1,3],[0,3,2],[1,2,3]]})";
  for (const char* far : {"1e300", "2e4", "-10000.5"}) {
    const std::string mesh = std::string(R"({"object":{"mesh":{"vertices":[[0,0,0],[0.1,0,0],[0,0.1,0],[0,0,)") + far +
                             R"(]],"triangles":[[0,2,1],[0,1,3],[0,3,2],[1,2,3]]}}})";
    ExpectInvalid("GraspPlan", mesh, "params.object.mesh.vertices[3] must be within |x|, |y|, |z| <= 10000");
    ExpectInvalid("Inspect", mesh, "params.object.mesh.vertices[3] must be within");
    ExpectServerAnswers();
  }
  // In range by itself, out of it once scaled and posed: checked after both.
  ExpectInvalid("Inspect", std::string(R"({"object":{"mesh":{"vertices":)") + tet + R"(,"scale":1e6}})",
                "params.object.mesh.vertices[1] must be within");
  ExpectInvalid("Inspect", R"({"object":{"shape":"box","params":{"sx":1,"sy":1,"sz":1},"pose":{"position":[9999.9,0,0]}}})",
                "params.object vertex");
  ExpectInvalid("Decompose", R"({"object":{"shape":"icosphere","params":{"radius":2e4}}})",
                "params.object.params.radius must be a number in [1e-06, 10000]");
  ExpectInvalid("GraspPlan", std::string(R"({"object":)") + kBox + R"(,"obstacles":[{"shape":"cube","scale":1e6}]})",
                "params.obstacles[0] vertex");
  ExpectServerAnswers();
  // A scene document reaching beyond the range crashed FCL's broad phase (SIGSEGV) on LoadScene.
  ExpectInvalid("LoadScene",
                R"({"scene":{"name":"far","environment":[{"name":"wall","box":[1,1,1],"pose":{"xyz":[3,3,1e300]}},)"
                R"({"name":"tab","box":[1,1,0.5],"pose":{"xyz":[0,2.2,0.25]}}],"supports":[{"name":"t","top_of":"tab"}],)"
                R"("objects":[{"name":"c","box":[0.05,0.05,0.1],"pose":{"xyz":[0,2.2,0.55]}}],"robots":[]}})",
                "environment body 'wall' pose must be within |x|, |y|, |z| <= 10000 m");
  ExpectInvalid("LoadScene",
                R"({"scene":{"name":"far2","environment":[],"objects":[{"name":"c","box":[0.1,0.1,0.1],)"
                R"("pose":{"xyz":[0,0,9999.99]}}],"robots":[]}})",
                "object 'c' reaches");
  ExpectServerAnswers();
  // The edge of the range is inside it.
  std::string msg;
  EXPECT_EQ(Call("Inspect", Json::parse(R"({"object":{"shape":"cube","params":{"side":1},"pose":{"position":[9999.5,0,0]}}})"),
                 &msg),
            0)
      << msg;
}

}  // namespace
}  // namespace imap
