# An operator's gamepad (joy_node's axes and buttons for an Xbox-style pad) for the crane's four
# joints; load it after the crane's file:
#   crane_sim --ros-args --params-file msg_config/paper_crane.yaml --params-file msg_config/joy.yaml
# With joy_node publishing /joy, hold the dead-man button (LB) and move the sticks. A scale is the
# joint's velocity at full deflection (rad/s, m/s); crane_wind_sim/control/joy.py says more.
/**/crane_wind_sim:
  ros__parameters:
    joy:
      enable_button: 4   # LB
      deadzone: 0.05
      slew: {axis: 0, scale: 0.3}        # left stick, left-right
      luff: {axis: 1, scale: 0.05}       # left stick, up-down
      telescope: {axis: 4, scale: 0.2}   # right stick, up-down
      winch: {axis: 3, scale: -0.3}      # right stick, left-right (right pays out)
