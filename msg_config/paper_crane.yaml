# The paper's rotary crane (Cekus, Kwiaton & Geisler, Meccanica 56, 2021, Table 2): the default.
#
# Topics (relative to the node's namespace; remap with --ros-args -r from:=to):
#   inputs   wind/speed         std_msgs/msg/Float64               sensor data (best effort, depth 5)
#            wind/velocity      geometry_msgs/msg/Vector3Stamped   sensor data (best effort, depth 5)
#            joint_commands     sensor_msgs/msg/JointState         reliable, depth 10
#            ~/commands         std_msgs/msg/Float64MultiArray     reliable, depth 10
#   outputs  load/pose          geometry_msgs/msg/PoseStamped      reliable, depth 10
#            load/odom          nav_msgs/msg/Odometry              reliable, depth 10
#            load/bryant_angles geometry_msgs/msg/Vector3Stamped   reliable, depth 10
#            rope/tension       geometry_msgs/msg/WrenchStamped    reliable, depth 10
#            joint_states       sensor_msgs/msg/JointState         reliable, depth 10
#            crane/boom_tip     geometry_msgs/msg/PointStamped     reliable, depth 10
#            load/wind          geometry_msgs/msg/Vector3Stamped   reliable, depth 10
#            load/wind_force    geometry_msgs/msg/WrenchStamped    reliable, depth 10
#            load/effective_area std_msgs/msg/Float64              reliable, depth 10
#            /clock             rosgraph_msgs/msg/Clock            best effort, depth 1 (publish_clock)
#            /diagnostics       diagnostic_msgs/msg/DiagnosticArray 1 Hz
#            ~/markers          visualization_msgs/msg/MarkerArray reliable, depth 10 (markers.rate_hz)
#            /tf                tf2_msgs/msg/TFMessage             reliable, depth 100 (publish_tf, tf_rate_hz)
#            /tf_static         tf2_msgs/msg/TFMessage             reliable, transient local, depth 1
# Frames: world-frame outputs in frame_id (ENU, origin on the slew axis at ground level, REP 103);
# load/odom's twist in load_frame_id (the load's body frame: x along a, y along b, z along c).
# TF (where tf2_msgs is installed): frame_id -> boom_tip_frame_id and -> load_frame_id on /tf,
# load_frame_id -> hook_frame_id on /tf_static; see docs/visualisation.md.
# All values SI (m, kg, s, rad, N). Doubles are written with a decimal point, as ROS requires.
/**/crane_wind_sim:
  ros__parameters:
    rate_hz: 100.0
    integrator:
      rtol: 1.0e-8
      atol: 1.0e-10
      max_steps_per_tick: 10000
    frame_id: world
    load_frame_id: load
    boom_tip_frame_id: boom_tip   # TF: the rope's upper end, z up, x along the jib
    hook_frame_id: hook           # TF: the hook point on the load (static)
    publish_clock: false
    publish_tf: true              # /tf and /tf_static, if tf2_msgs imports (else said once at start)
    tf_rate_hz: 0.0               # /tf in sim time, Hz; 0.0 = every tick
    real_time_factor: 1.0
    lockstep: false
    steps_per_call: 1
    markers:
      rate_hz: 20.0            # ~/markers for RViz and Foxglove, in sim time; 0.0 = none (headless)
      wind_arrow_scale: 0.2    # m of arrow per m/s: 18 m/s draws 3.6 m
    load:
      mass: 1200.0
      # The paper gives 2.21 x 0.85 m; the height is not given: 0.85 m (square section) is ours.
      size: [2.21, 0.85, 0.85]
      hook_offset: []          # [] = top-face centre [0, 0, c/2]
      inertia: []              # [] = homogeneous box
      drag_coefficient: 1.05
    rope:
      length: 3.0
      model: rigid
      stiffness: 5.0e7
      damping: 1.0e5
    air:
      density: 1.225
    aero:
      relative_velocity: false # the paper's v_r = W
    wind:
      direction: 0.0           # wind/speed blows towards +X, as in the paper
      direction_convention: enu_towards   # or met_from: from, clockwise from north
      profile: none            # or power_law, from the anemometer to the load's height
      anemometer_mount: boom_tip          # or fixed, at anemometer_height
      anemometer_height: 10.0
      profile_exponent: 0.14
      timeout: 2.0
      stale_policy: hold
    # Further anemometers (parallel lists), fused with wind/speed and wind/velocity: the fresh one
    # with the highest 3-s gust at the boom tip's height wins.
    anemometers:
      topics: []
      types: []                # speed (std_msgs/Float64) or velocity (geometry_msgs/Vector3Stamped)
      heights: []              # m
    # The wind-safety monitor: the paper's 10/17/20 m/s bands and EN 13000's permissible speed.
    safety:
      chart_wind_speed: 9.0    # the load chart's v_max (3-s gust at the boom tip), m/s
      wind_coefficient: 0.0    # c_W; 0 = load.drag_coefficient
      projected_area: 0.0      # A_P, m^2; 0 = from the box
      # The load-moment indicator's chart: rated load (kg) against the working radius (m, the
      # load's horizontal distance from the slew axis), linear between the points, nothing rated
      # beyond the last. The paper gives no chart: this is an EXAMPLE for a small (8 t) mobile
      # crane on outriggers, 1.9-2.25 t at the paper's 8-9 m (docs/safety.md).
      load_chart:
        radii:       [2.5, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0, 10.0, 11.0, 12.0]
        rated_loads: [8000.0, 7000.0, 5200.0, 4100.0, 3300.0, 2700.0, 2250.0, 1900.0, 1600.0, 1350.0, 1150.0]
    diagnostics_rate_hz: 1.0
    gravity: 9.81
    commands:
      timeout: 0.5
    command_interface: velocity
    crane:
      pivot_radius: 1.25
      pivot_height: 1.55
      initial:
        slew: 1.5707963267948966     # 90 deg
        telescope: 8.0
        luff: 0.3490658503988659     # 20 deg
    # Accelerations give the paper's 0.5 s start-up and braking at its control speeds
    # (slew 0.2 rad/s, telescope 0.1 m/s, luff 0.025 rad/s, winch 0.15 m/s).
    joints:
      slew: {min: -1.0e6, max: 1.0e6, max_velocity: 0.3, max_acceleration: 0.4}
      telescope: {min: 4.0, max: 20.0, max_velocity: 0.2, max_acceleration: 0.2}
      luff: {min: 0.0, max: 1.4, max_velocity: 0.05, max_acceleration: 0.05}
      winch: {min: 0.1, max: 40.0, max_velocity: 0.3, max_acceleration: 0.3}
    initial:
      rope_angles: [0.0, 0.0]
      bryant_angles: [0.0, 0.0, 0.0]
      angular_velocity: [0.0, 0.0, 0.0]
    qos_overrides:
      /wind/speed:
        subscription: {reliability: best_effort, depth: 5}
      /wind/velocity:
        subscription: {reliability: best_effort, depth: 5}
      /joint_commands:
        subscription: {reliability: reliable, depth: 10}
