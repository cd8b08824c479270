"""Behaviours: YAML state machines (transitions' HierarchicalMachine) between the
recognizers and the robot, with the safety rules built in."""
