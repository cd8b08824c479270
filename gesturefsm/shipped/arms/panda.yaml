# Franka Emika Panda (pybullet_data's model) with its own two-finger hand as the gripper.
version: 1
description: Franka Emika Panda, 7 joints, its two-finger hand
urdf: pybullet_data:franka_panda/panda.urdf
end_effector: panda_hand
tool: gripper
tool_length: 0.1034         # the hand's flange to between the fingertips, as Franka's TCP
home: [0.0, -0.3, 0.0, -2.2, 0.0, 2.0, 0.785]
