# LeRobot's SO-101 follower arm (example-robot-data's so_arm_description): 5 joints and a jaw.
version: 1
description: LeRobot SO-101, 5 joints and a jaw
urdf: example-robot-data:so_arm_description/urdf/so101.urdf
end_effector: gripper_frame_link
tool: gripper
tool_length: 0.007          # the jaw's tips, 7 mm past gripper_frame_link: where the tool touches first
