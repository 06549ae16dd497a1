"""crane_wind_sim: a rotary crane and its load swinging under wind, for ROS 2."""

__version__ = '0.1.0'
