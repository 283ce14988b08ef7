#!/usr/bin/env python3
"""Writes the bundled robot models (URDF + JSON sidecar) of deploy/models/robots/.

Run from anywhere: python3 deploy/models/robots/generate_robots.py
The URDFs use primitive collision geometry only (boxes, cylinders, spheres) written by us.

Dimension sources (also repeated in each URDF's header comment):
  * Mobile base: Neobotix MP-L655 class platform, footprint about 0.8 m x 0.6 m, top deck at
    0.6 m (issue 3; thesis 5.1.2 describes Jido as an MP-L655 with a PA10-6C arm).
  * Arm: Mitsubishi PA10-6C-like 6R arm with a spherical wrist. Link lengths from the public
    PA10 figures: shoulder height above the arm base 0.317 m, upper arm 0.450 m, forearm
    (elbow to wrist centre) 0.480 m, wrist centre to flange 0.070 m. Joint ranges approximate
    the figures published for the PA10 series (Mitsubishi Heavy Industries PA10 brochure,
    reproduced e.g. in Kennedy & Desai, "Modeling and control of the Mitsubishi PA-10 robot
    arm harmonic drive system", IEEE/ASME T-Mech 10(3), 2005): S1 +-177 deg, S2 +-94 deg,
    E1 +-137 deg, E2 +-255 deg, W1 +-165 deg, W2 +-255 deg. Not checked against a datasheet:
    treat them as plausible, not authoritative.
  * Barrett BH8 hand: joint placements, ranges and link lengths copied from the BH8-280 URDF
    exported from Barrett's SolidWorks files (jhu-lcsr-attic/bhand_model, robots/bhand_model.URDF,
    see ../shared/data/SOURCES.md); coupling tau = 0.785 / 2.44 (distal range / medial range).
  * Human: 50th-percentile adult proportions (about 1.75 m tall; upper arm 0.30 m, forearm
    0.26 m, hand 0.19 m), simplified hand of thesis 3.7.1 (three phalanges per finger,
    theta4 = 2/3 theta3 [Rijkema 91], theta3 = tau theta2).
"""
import json
import math
import os

HERE = os.path.dirname(os.path.abspath(__file__))
DEG = math.pi / 180.0


def f(x):
    return f"{x:.10g}"


def v3(v):
    return " ".join(f(x) for x in v)


class Urdf:
    def __init__(self, name, header):
        self.name = name
        self.parts = [f'<?xml version="1.0"?>\n<!-- {header} -->\n<robot name="{name}">']

    def link(self, name, shapes=()):
        s = [f'  <link name="{name}">']
        for kind, size, xyz, rpy in shapes:
            if kind == "box":
                g = f'<box size="{v3(size)}"/>'
            elif kind == "cylinder":
                g = f'<cylinder radius="{f(size[0])}" length="{f(size[1])}"/>'
            else:
                g = f'<sphere radius="{f(size[0])}"/>'
            s.append(f'    <collision><origin xyz="{v3(xyz)}" rpy="{v3(rpy)}"/><geometry>{g}</geometry></collision>')
        s.append("  </link>")
        self.parts.append("\n".join(s))

    def joint(self, name, kind, parent, child, xyz=(0, 0, 0), rpy=(0, 0, 0), axis=(0, 0, 1), limits=None,
              mimic=None):
        s = [f'  <joint name="{name}" type="{kind}">', f'    <parent link="{parent}"/>', f'    <child link="{child}"/>',
             f'    <origin xyz="{v3(xyz)}" rpy="{v3(rpy)}"/>']
        if kind != "fixed":
            s.append(f'    <axis xyz="{v3(axis)}"/>')
        if limits is not None:
            s.append(f'    <limit lower="{f(limits[0])}" upper="{f(limits[1])}" effort="100" velocity="1"/>')
        if mimic is not None:
            s.append(f'    <mimic joint="{mimic[0]}" multiplier="{f(mimic[1])}" offset="0"/>')
        s.append("  </joint>")
        self.parts.append("\n".join(s))

    def write(self, path):
        with open(path, "w") as out:
            out.write("\n".join(self.parts) + "\n</robot>\n")


Z = (0, 0, 0)


def base_and_arm(u):
    """MP-L655-size base and PA10-6C-like arm; returns the flange link name."""
    u.link("base_link", [
        ("box", (0.80, 0.60, 0.55), (0, 0, 0.325), Z),          # body, 0.05 m ground clearance
        ("cylinder", (0.03, 0.55), (-0.30, 0, 0.875), Z),       # camera mast (thesis fig. 5.2)
        ("box", (0.10, 0.25, 0.08), (-0.30, 0, 1.19), Z),       # pan-tilt stereo head
    ])
    u.link("arm_base", [("cylinder", (0.09, 0.10), (0, 0, 0.05), Z)])
    u.joint("arm_mount", "fixed", "base_link", "arm_base", xyz=(0.20, 0, 0.60))
    u.link("arm_link1", [("cylinder", (0.08, 0.20), (0, 0, 0.217), Z)])
    u.joint("arm_joint1", "revolute", "arm_base", "arm_link1", axis=(0, 0, 1), limits=(-177 * DEG, 177 * DEG))
    u.link("arm_link2", [("cylinder", (0.065, 0.33), (0, 0, 0.225), Z)])
    u.joint("arm_joint2", "revolute", "arm_link1", "arm_link2", xyz=(0, 0, 0.317), axis=(0, 1, 0),
            limits=(-94 * DEG, 94 * DEG))
    u.link("arm_link3", [("cylinder", (0.06, 0.10), (0, 0, 0.10), Z)])
    u.joint("arm_joint3", "revolute", "arm_link2", "arm_link3", xyz=(0, 0, 0.45), axis=(0, 1, 0),
            limits=(-137 * DEG, 137 * DEG))
    u.link("arm_link4", [("cylinder", (0.05, 0.16), (0, 0, 0.12), Z)])
    u.joint("arm_joint4", "revolute", "arm_link3", "arm_link4", xyz=(0, 0, 0.20), axis=(0, 0, 1),
            limits=(-255 * DEG, 255 * DEG))
    u.link("arm_link5", [("sphere", (0.055,), (0, 0, 0), Z)])
    u.joint("arm_joint5", "revolute", "arm_link4", "arm_link5", xyz=(0, 0, 0.28), axis=(0, 1, 0),
            limits=(-165 * DEG, 165 * DEG))
    u.link("arm_link6", [("cylinder", (0.04, 0.02), (0, 0, -0.01), Z)])
    u.joint("arm_joint6", "revolute", "arm_link5", "arm_link6", xyz=(0, 0, 0.07), axis=(0, 0, 1),
            limits=(-255 * DEG, 255 * DEG))
    return "arm_link6"


BASE_SIDECAR = {"type": "differential", "x": [-20, 20], "y": [-20, 20], "yaw": [-math.pi, math.pi]}
ARM_SIDECAR = {"base_link": "arm_base", "tip_link": "arm_link6", "ik": "analytic"}


def jido(name="jido"):
    u = Urdf(name, "Jido (LAAS): MP-L655-size base, PA10-6C-like arm, 3-fingertip gripper. "
                   "Generated by generate_robots.py, which documents the dimension sources.")
    flange = base_and_arm(u)
    # Gripper: palm, two fingers sliding along y (opening = 2 * gripper_joint).
    u.link("gripper_palm", [("box", (0.08, 0.16, 0.05), (0, 0, 0.025), Z)])
    u.joint("gripper_mount", "fixed", flange, "gripper_palm")
    tip_r, spacing = 0.01, 0.04
    u.link("gripper_finger_left", [("box", (0.06, 0.01, 0.08), (0, 0.005, 0.09), Z),
                                   ("sphere", (tip_r,), (spacing / 2, 0, 0.12), Z),
                                   ("sphere", (tip_r,), (-spacing / 2, 0, 0.12), Z)])
    u.link("gripper_finger_right", [("box", (0.06, 0.01, 0.08), (0, -0.005, 0.09), Z),
                                    ("sphere", (tip_r,), (0, 0, 0.12), Z)])
    # Fingers' inner planes at y = +-(0.01 + q): tips touch the centre plane at opening 0.
    u.joint("gripper_joint", "prismatic", "gripper_palm", "gripper_finger_left", xyz=(0, 0.01, 0),
            axis=(0, 1, 0), limits=(0.0, 0.05))
    u.joint("gripper_joint_mimic", "prismatic", "gripper_palm", "gripper_finger_right", xyz=(0, -0.01, 0),
            axis=(0, -1, 0), limits=(0.0, 0.05), mimic=("gripper_joint", 1.0))
    u.write(os.path.join(HERE, f"{name}.urdf"))
    side = {
        "name": name, "urdf": f"{name}.urdf", "base": BASE_SIDECAR, "arm": ARM_SIDECAR,
        "tool_frame": {"link": "gripper_palm", "xyz": [0, 0, 0.12], "rpy": [0, 0, 0]},
        "end_effector": {"type": "gripper3", "links": ["gripper_palm", "gripper_finger_left", "gripper_finger_right"],
                         "tip_radius": tip_r, "tip_spacing": spacing, "opening": [0.0, 0.10],
                         "opening_joint": "gripper_joint"},
    }
    with open(os.path.join(HERE, f"{name}.json"), "w") as out:
        json.dump(side, out, indent=2)
        out.write("\n")


# The Barrett palm's face above its mount (the tool frame) [m].
PALM_FACE = 0.062


def rpy_of(m):
    """Roll, pitch, yaw of a rotation matrix (rows), URDF's fixed-axis X-Y-Z convention."""
    pitch = math.asin(max(-1.0, min(1.0, -m[2][0])))
    return (math.atan2(m[2][1], m[2][2]), pitch, math.atan2(m[1][0], m[0][0]))


def matrix_of(rpy):
    r, p, y = rpy
    cr, sr, cp, sp, cy, sy = math.cos(r), math.sin(r), math.cos(p), math.sin(p), math.cos(y), math.sin(y)
    return [[cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
            [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
            [-sp, cp * sr, cp * cr]]


def matmul(a, b):
    return [[sum(a[i][k] * b[k][j] for k in range(3)) for j in range(3)] for i in range(3)]


def barrett_hand(u, flange):
    """BH8-280 joints from bhand_model.URDF; primitive links of our own. The fingers are straight
    (along the palm normal) at zero and close to 2.44 rad; their knuckle axes lie 13.4 mm above the
    palm face (the tool frame), so that the links clear the palm when straight and as they close."""
    u.link("bh_palm", [("box", (0.089, 0.11, PALM_FACE), (0, -0.010, PALM_FACE / 2), Z)])
    u.joint("bh_mount", "fixed", flange, "bh_palm")
    med_len, dist_len = 0.069936, 0.0593
    # The links run along -X of the medial frames: a quarter turn about the knuckle axis makes
    # -X the palm normal at zero.
    straight = matrix_of((0, 0, -math.pi / 2))
    for k in (1, 2):
        sx = 0.025 if k == 1 else -0.025
        knuckle = PALM_FACE - 0.0415  # the knuckle housing from its spread joint up to the palm face
        u.link(f"bh_finger_{k}_prox", [("cylinder", (0.012, knuckle), (-0.025, 0, knuckle / 2), Z)])
        if k == 2:
            u.joint("bh_spread", "revolute", "bh_palm", "bh_finger_2_prox", xyz=(sx, 0, 0.0415),
                    rpy=(0, 0, -math.pi / 2), limits=(0.0, 3.141))
        else:
            u.joint("bh_finger_1_prox_joint", "revolute", "bh_palm", "bh_finger_1_prox", xyz=(sx, 0, 0.0415),
                    rpy=(0, 0, -math.pi / 2), limits=(-3.141, 0.0), mimic=("bh_spread", -1.0))
    for k, parent, xyz, rpy in ((1, "bh_finger_1_prox", (-0.05, 0, 0.0339), (math.pi / 2, 0, 0)),
                                (2, "bh_finger_2_prox", (-0.05, 0, 0.0339), (math.pi / 2, 0, 0)),
                                (3, "bh_palm", (0, -0.05, 0.0754), (math.pi / 2, 0, math.pi / 2))):
        u.link(f"bh_finger_{k}_med", [("box", (0.062, 0.022, 0.02), (-0.037, 0.0, 0), Z)])
        u.joint(f"bh_finger_{k}_med_joint", "revolute", parent, f"bh_finger_{k}_med", xyz=xyz,
                rpy=rpy_of(matmul(matrix_of(rpy), straight)), limits=(-2.44, 0.0))
        # The fingertip sphere ends the distal link (dist_len from its joint to the tip's end),
        # the link box inside its silhouette (a 12 mm square section) so that the tip makes the contacts.
        u.link(f"bh_finger_{k}_dist", [("box", (0.04, 0.012, 0.012), (-0.022, 0, 0), Z),
                                       ("sphere", (0.01,), (-(dist_len - 0.01), 0, 0), Z)])
        u.joint(f"bh_finger_{k}_dist_joint", "revolute", f"bh_finger_{k}_med", f"bh_finger_{k}_dist",
                xyz=(-med_len, 0.003, 0), limits=(-0.785, 0.0), mimic=(f"bh_finger_{k}_med_joint", 0.785 / 2.44))
    return {"type": "barrett",
            "links": ["bh_palm"] + [f"bh_finger_{k}_{p}" for k in (1, 2) for p in ("prox", "med", "dist")] +
                     ["bh_finger_3_med", "bh_finger_3_dist"],
            "inner_link_length": med_len, "outer_link_length": dist_len, "coupling": 0.785 / 2.44,
            "inner_range": [0.0, 2.44], "spread_range": [0.0, 3.141], "finger_radius": 0.01}


def jido_barrett(name="jido_barrett"):
    u = Urdf(name, "Jido with a Barrett BH8-280 hand (joint data from bhand_model.URDF). "
                   "Generated by generate_robots.py, which documents the dimension sources.")
    flange = base_and_arm(u)
    ee = barrett_hand(u, flange)
    u.write(os.path.join(HERE, f"{name}.urdf"))
    side = {"name": name, "urdf": f"{name}.urdf", "base": BASE_SIDECAR, "arm": ARM_SIDECAR,
            "tool_frame": {"link": "bh_palm", "xyz": [0, 0, PALM_FACE], "rpy": [0, 0, 0]}, "end_effector": ee}
    with open(os.path.join(HERE, f"{name}.json"), "w") as out:
        json.dump(side, out, indent=2)
        out.write("\n")


def human():
    u = Urdf("human", "Simplified standing human (about 1.75 m) with a 7-DOF right arm and the hand of "
                      "thesis 3.7.1. Generated by generate_robots.py, which documents the sources.")
    u.link("pelvis", [("box", (0.30, 0.36, 0.90), (0, 0, 0.45), Z),        # legs and hips
                      ("box", (0.24, 0.40, 0.55), (0, 0, 1.175), Z),      # torso up to 1.45 m
                      ("cylinder", (0.05, 0.10), (0, 0, 1.50), Z),        # neck
                      ("sphere", (0.11,), (0, 0, 1.64), Z),               # head
                      ("box", (0.10, 0.09, 0.55), (0, 0.245, 1.15), Z)])  # left arm hanging
    # Right shoulder: flexion (y), abduction (x), rotation (z) meeting at the shoulder centre.
    u.link("r_shoulder_1")
    u.joint("r_shoulder_flexion", "revolute", "pelvis", "r_shoulder_1", xyz=(0, -0.245, 1.40), axis=(0, 1, 0),
            limits=(-180 * DEG, 60 * DEG))
    u.link("r_shoulder_2")
    u.joint("r_shoulder_abduction", "revolute", "r_shoulder_1", "r_shoulder_2", axis=(-1, 0, 0),
            limits=(-10 * DEG, 150 * DEG))
    u.link("r_upper_arm", [("cylinder", (0.045, 0.24), (0, 0, -0.15), Z)])
    u.joint("r_shoulder_rotation", "revolute", "r_shoulder_2", "r_upper_arm", axis=(0, 0, 1),
            limits=(-90 * DEG, 90 * DEG))
    u.link("r_forearm_1")
    u.joint("r_elbow", "revolute", "r_upper_arm", "r_forearm_1", xyz=(0, 0, -0.30), axis=(0, 1, 0),
            limits=(-150 * DEG, 0.0))
    u.link("r_forearm", [("cylinder", (0.035, 0.20), (0, 0, -0.13), Z)])
    u.joint("r_forearm_rotation", "revolute", "r_forearm_1", "r_forearm", axis=(0, 0, 1),
            limits=(-90 * DEG, 90 * DEG))
    u.link("r_wrist_1")
    u.joint("r_wrist_flexion", "revolute", "r_forearm", "r_wrist_1", xyz=(0, 0, -0.26), axis=(0, 1, 0),
            limits=(-70 * DEG, 70 * DEG))
    # The hand is the grasp planner's thesis-3.7.1 model (core/grasp/multi_finger.h,
    # MakeHumanHand) so that planned grasps and the robot's own geometry agree: the palm frame
    # r_palm has Z distal (the approach), the knuckles in its XY plane, the palm plate behind it;
    # thumb at y = -0.04 closing towards +y, index and middle at y = +0.04 closing towards -y.
    # A finger's link k points at angle phi_k from Z towards its closing direction d (axis Z x d);
    # flex2 = tau flex1 and flex3 = 2/3 flex2 give the model's link angles theta, (1 + tau) theta,
    # (1 + 5/3 tau) theta (eq. 3.19). Ring and little fingers are not modelled (3.7.1 uses three).
    u.link("r_hand", [("box", (0.05, 0.07, 0.07), (0, 0, -0.035), Z)])  # back of the hand, wrist to palm
    u.joint("r_wrist_deviation", "revolute", "r_wrist_1", "r_hand", axis=(1, 0, 0), limits=(-20 * DEG, 30 * DEG))
    u.link("r_palm", [("box", (0.09, 0.09, 0.03), (0, 0, -0.015), Z)])
    u.joint("r_palm_mount", "fixed", "r_hand", "r_palm", xyz=(0, 0, -0.10), rpy=(math.pi, 0, 0))
    fingers = [  # name, base (x, y) on the palm plane, phalanx lengths, flexion axis (Z x d)
        ("thumb", (0.0, -0.04), (0.040, 0.032, 0.025), (-1, 0, 0)),
        ("index", (0.015, 0.04), (0.045, 0.025, 0.020), (1, 0, 0)),
        ("middle", (-0.015, 0.04), (0.050, 0.030, 0.022), (1, 0, 0)),
    ]
    tau, tip_radius = 1.0, 0.008
    ee_links, ee_fingers = ["r_hand", "r_palm"], []
    for fname, (x, y), lengths, axis in fingers:
        parent, xyz = "r_palm", (x, y, 0.0)
        for i, length in enumerate(lengths):
            child = f"r_{fname}_{i + 1}"
            # The distal phalanx is slimmer than its tip sphere, which makes the contacts.
            width = 0.016 if i < 2 else 0.010
            shapes = [("box", (width, width, length), (0, 0, length / 2), Z)]
            if i == 2:
                shapes.append(("sphere", (tip_radius,), (0, 0, length), Z))
            u.link(child, shapes)
            jn = f"r_{fname}_flex{i + 1}"
            if i == 0:
                u.joint(jn, "revolute", parent, child, xyz=xyz, axis=axis, limits=(-0.5, 1.6))
            elif i == 1:
                u.joint(jn, "revolute", parent, child, xyz=xyz, axis=axis, limits=(-0.5, 1.6),
                        mimic=(f"r_{fname}_flex1", tau))
            else:
                u.joint(jn, "revolute", parent, child, xyz=xyz, axis=axis, limits=(-0.34, 1.07),
                        mimic=(f"r_{fname}_flex2", 2.0 / 3.0))
            parent, xyz = child, (0.0, 0.0, length)
            ee_links.append(child)
        ee_fingers.append({"name": fname, "link_lengths": list(lengths), "coupling": tau,
                           "distal_coupling": 2.0 / 3.0})
    u.write(os.path.join(HERE, "human.urdf"))
    side = {"name": "human", "urdf": "human.urdf",
            "base": {"type": "holonomic", "x": [-20, 20], "y": [-20, 20], "yaw": [-math.pi, math.pi]},
            "arm": {"base_link": "pelvis", "tip_link": "r_palm", "ik": "numeric"},
            "tool_frame": {"link": "r_palm", "xyz": [0, 0, 0], "rpy": [0, 0, 0]},
            "end_effector": {"type": "human_hand", "links": ee_links, "fingers": ee_fingers}}
    with open(os.path.join(HERE, "human.json"), "w") as out:
        json.dump(side, out, indent=2)
        out.write("\n")


if __name__ == "__main__":
    jido("jido")
    jido_barrett("jido_barrett")
    jido_barrett("jido2")
    human()
    print("wrote", sorted(p for p in os.listdir(HERE) if p.endswith((".urdf", ".json"))))
