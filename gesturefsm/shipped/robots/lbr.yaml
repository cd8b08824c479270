# A KUKA LBR iiwa run by lbr_fri_ros2_stack (robot_name: lbr), reached through
# zenoh-bridge-ros2dds on the robot computer. These are the backend's defaults,
# written out: copy this file and change what your setup names differently.
endpoint: tcp/127.0.0.1:7447   # the bridge's listen endpoint: tcp/<robot computer>:7447
keys: ros2dds                  # zenoh-bridge-ros2dds (rmw_zenoh: robots that run rmw_zenoh_cpp)
namespace: ""                  # the bridge's --namespace, if it was started with one
domain: 0                      # ROS_DOMAIN_ID (the bridge's -d; part of the keys with rmw_zenoh)
command: position              # forward_position_controller; trajectory: joint_trajectory_controller;
                               # twist: MoveIt Servo
rate_hz: 100
joints: [lbr_A1, lbr_A2, lbr_A3, lbr_A4, lbr_A5, lbr_A6, lbr_A7]
topics:
  joint_states: /lbr/joint_states
  position: /lbr/forward_position_controller/commands
  trajectory: /lbr/joint_trajectory_controller/joint_trajectory
  twist: /lbr/servo_node/delta_twist_cmds
  tool: /lbr/tool/command       # your suction or gripper driver's topic
  contacts: /gesturefsm/contacts   # only sim-robot publishes this: leave it, or null
  reset: /gesturefsm/reset         # only sim-robot answers it (a run starts afresh); a real arm: null
  objects: /objects/{name}/pose    # one PoseStamped per scene object (mocap, perception), base frame
base_frame: lbr_link_0
twist: {units: unitless, linear: 0.2, angular: 0.2}   # as lbr_bringup's moveit_servo.yaml
tool: {type: std_msgs/msg/Bool}
stale_s: 0.2          # joint state older than this: stop commanding
trust_s: 0.3          # joint states believed once plausible this long without a break
hold_s: 0.1           # then repeat the last command (zero twists) this long, then go quiet
max_joint_speed: 1.5  # rad/s, our limit on top of the robot's (at most pi)
max_tool_speed: 0.25  # m/s (at most 1.0; gesturefsm/safety_limits.py has every bound)
# listen: []          # where this side listens too: nowhere by default (it connects to endpoint)
# security:           # Zenoh's own authentication and TLS: docs/safety.md
#   user: gesturefsm
#   password: change-me
#   tls: {root_ca: ca.pem, cert: client.pem, key: client.key, mtls: true}
