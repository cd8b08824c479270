# KUKA LBR iiwa 14 R820 (pybullet_data's model) with a suction cup on its flange: the default arm.
version: 1
description: KUKA LBR iiwa, 7 joints, a suction cup
urdf: pybullet_data:kuka_iiwa/model.urdf
end_effector: lbr_iiwa_link_7
tool: suction
tool_length: 0.105          # link 7's origin to its flange (0.045) and the cup (0.06)
home: [0.0, 0.6, 0.0, -1.4, 0.0, 1.1, 0.0]
