# twist_mux after mpteleop: the assisted joystick (mpteleop's cmd_vel remapped to
# cmd_vel_joy) wins over navigation while it publishes. mpteleop publishes nothing while
# the enable button is released (after one zero command), so twist_mux falls back to
# navigation after the joystick entry's timeout.
twist_mux:
  ros__parameters:
    topics:
      joystick:
        topic: cmd_vel_joy
        timeout: 0.5
        priority: 100
      navigation:
        topic: cmd_vel_nav
        timeout: 0.5
        priority: 10
