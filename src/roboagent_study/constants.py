"""Names shared by every layer: data keys, cameras, dimensions (one place, no magic strings)."""

CAMERAS: tuple[str, ...] = ("left", "right", "top", "wrist")
#: Camera order the released MT-ACT training code stacks images in.
POLICY_CAMERA_ORDER: tuple[str, ...] = ("left", "top", "right", "wrist")

RGB_KEYS = {cam: f"rgb_{cam}" for cam in CAMERAS}
DEPTH_KEYS = {cam: f"d_{cam}" for cam in CAMERAS}

QP_ARM = "qp_arm"      # (7,) measured joint positions
QV_ARM = "qv_arm"      # (7,) measured joint velocities
QP_EE = "qp_ee"        # (1,) measured gripper opening, 0 = closed ... 1 = open (normalised)
QV_EE = "qv_ee"
CTRL_ARM = "ctrl_arm"  # (7,) commanded joint positions
CTRL_EE = "ctrl_ee"    # (1,) commanded gripper, 0 = open ... 1 = closed
POSE_EE = "pose_ee"    # (7,) end-effector position + quaternion (w, x, y, z)

ARM_DOF = 7
ACTION_DIM = 8         # 7 joint targets + 1 gripper command, the RoboSet convention
CONTROL_HZ = 5
LANG_DIM = 384         # all-MiniLM-L6-v2 sentence embedding size

#: RoboSet image size (height, width); our default is smaller but keeps the aspect ratio.
ROBOSET_IMAGE_HW = (240, 424)
