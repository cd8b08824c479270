# The Franka Panda (pybullet_data's model) with a suction cup reaching past its closed hand.
version: 1
description: Franka Emika Panda, 7 joints, a suction cup past its hand
urdf: pybullet_data:franka_panda/panda.urdf
end_effector: panda_hand
tool: suction
tool_length: 0.13           # the hand's flange to the cup, 2.6 cm past the fingertips
