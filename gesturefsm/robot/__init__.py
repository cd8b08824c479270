"""The robot side: the iiwa's kinematics and IK, YAML scenes, the pybullet simulation,
the 100 Hz controller, and the mapping from the hand's space to the robot's."""
