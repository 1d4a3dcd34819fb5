"""COCO-18 joints grouped as the data pipeline maps them from a rig: the body (every rig has these)
and the face (placed from the head where a rig lacks them). The skeleton itself is motionscribe.skeleton."""

FACE_JOINTS = ("nose", "right_eye", "left_eye", "right_ear", "left_ear")
BODY_JOINTS = (
    "neck",
    "right_shoulder", "right_elbow", "right_wrist",
    "left_shoulder", "left_elbow", "left_wrist",
    "right_hip", "right_knee", "right_ankle",
    "left_hip", "left_knee", "left_ankle",
)
