# mpteleop between joy_node and a differential-drive robot (an Xbox-style pad:
# left stick, LB to drive, RB for turbo). `mpteleop ros2 --print-params` lists every
# parameter with its default.
mpteleop:
  ros__parameters:
    condition: adaptive
    input_source: joy
    enable_button: 4
    enable_turbo_button: 5
    axis_linear.x: 1
    axis_angular.yaw: 0
    scale_linear.x: 0.25
    scale_angular.yaw: 1.5
    scale_linear_turbo.x: 0.5
    scale_angular_turbo.yaw: 3.0
    joy_timeout_s: 0.5
    keep_belief: true
joy_node:
  ros__parameters:
    autorepeat_rate: 20.0
    deadzone: 0.05
