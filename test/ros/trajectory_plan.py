"""What the planner of trajectory_client.py sends, for it and for the test that checks the outcome."""

SLEW0, TELESCOPE0, LUFF0 = 1.5707963267948966, 8.0, 0.3490658503988659
"""The initial joint positions of msg_config/paper_crane.yaml."""
THREE = [(2.0, [SLEW0 + 0.1, LUFF0 + 0.03], [0.05, 0.01]),
         (4.0, [SLEW0 + 0.25, LUFF0 + 0.06], [0.05, 0.0]),
         (6.0, [SLEW0 + 0.3, LUFF0 + 0.06], [0.0, 0.0])]
"""(time from start s, slew and luff positions, velocities) of the three points."""
GOAL_TOLERANCE = {'slew': 0.005, 'luff': 0.002}
WINCH_TARGET = 3.6
