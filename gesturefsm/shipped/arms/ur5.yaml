# Universal Robots UR5 (example-robot-data's ur_description) with a suction cup on tool0.
version: 1
description: Universal Robots UR5, 6 joints, a suction cup
urdf: example-robot-data:ur_description/urdf/ur5_robot.urdf
end_effector: tool0
tool: suction
