# mpteleop assisting another node's velocity commands (a planner, a keyboard teleop,
# teleop_twist_joy): run it with
#   mpteleop ros2 --ros-args --params-file assist_planner.yaml -r cmd_vel_in:=/planner/cmd_vel
# The source's Twist (linear.x, angular.z) is the "stick"; it is always enabled (the
# source has its own enable logic), and a source that stops publishing is stopped after
# joy_timeout_s.
mpteleop:
  ros__parameters:
    condition: adaptive
    input_source: twist
    joy_timeout_s: 0.5
