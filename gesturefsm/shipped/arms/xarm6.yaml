# UFACTORY xArm 6 (pybullet_data's model) with a suction cup on its flange.
version: 1
description: UFACTORY xArm 6, 6 joints, a suction cup
urdf: pybullet_data:xarm/xarm6_robot.urdf
end_effector: link6
tool: suction
