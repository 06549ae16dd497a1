# The paper's wind-tunnel experiment (Table 1): a 0.133 kg box on a 0.28 m rope from a fixed point,
# wind along +X rising from 0 to 5.3 m/s in 12 s. Topics, QoS and frames as in paper_crane.yaml.
# The "crane" is reduced to a fixed point: R0 = 0, l = 0, so the rope hangs from (0, 0, Z0).
/**/crane_wind_sim:
  ros__parameters:
    rate_hz: 100.0
    integrator:
      rtol: 1.0e-8
      atol: 1.0e-10
      max_steps_per_tick: 10000
    frame_id: world
    load_frame_id: load
    markers:
      rate_hz: 20.0
      wind_arrow_scale: 0.02   # m of arrow per m/s: 5.3 m/s draws 0.106 m beside the 0.1 m box
    load:
      mass: 0.133
      size: [0.1, 0.03, 0.07]
      hook_offset: []          # top-face centre
      inertia: []
      drag_coefficient: 1.05
    rope:
      length: 0.28
      model: rigid
    air:
      density: 1.225
    aero:
      relative_velocity: false
    wind:
      direction: 0.0
      profile: none
      timeout: 2.0
      stale_policy: hold
    safety:
      load_chart: {radii: [], rated_loads: []}   # a wind tunnel has no load chart
    crane:
      pivot_radius: 0.0
      pivot_height: 1.0
      initial: {slew: 0.0, telescope: 0.0, luff: 0.0}
    joints:
      slew: {min: 0.0, max: 0.0, max_velocity: 1.0, max_acceleration: 1.0}
      telescope: {min: 0.0, max: 0.0, max_velocity: 1.0, max_acceleration: 1.0}
      luff: {min: 0.0, max: 0.0, max_velocity: 1.0, max_acceleration: 1.0}
      winch: {min: 0.28, max: 0.28, max_velocity: 1.0, max_acceleration: 1.0}
    qos_overrides:
      /wind/speed:
        subscription: {reliability: best_effort, depth: 5}
      /wind/velocity:
        subscription: {reliability: best_effort, depth: 5}
