# A KUKA iiwa run by ICube-Robotics' iiwa_ros2 (iiwa_arm_controller, a joint
# trajectory controller), reached through zenoh-bridge-ros2dds.
endpoint: tcp/127.0.0.1:7447
keys: ros2dds
command: trajectory
joints: [joint_a1, joint_a2, joint_a3, joint_a4, joint_a5, joint_a6, joint_a7]
topics:
  joint_states: /joint_states
  position: null                # iiwa_ros2 loads no forward position controller
  trajectory: /iiwa_arm_controller/joint_trajectory
  twist: /servo_node/delta_twist_cmds
  tool: /tool/command
  reset: null                 # a real arm: no sim-robot to reset
base_frame: iiwa_base         # its servo's robot_link_command_frame
twist: {units: unitless, linear: 0.2, angular: 0.4}   # iiwa_moveit2_servo_config.yaml
# iiwa_ros2's controllers time out after 0.1 s without a command: ours stops well inside that
stale_s: 0.2
hold_s: 0.05
