# yaml-language-server: $schema=mission.schema.json
# The paper's receipt inspection (as receipt-2x1-steel.yaml) driven through the Scorpion 2 CAN
# back end, with a crawler whose CAN frames are described field by field. Check a new crawler first with
# `planner drive check missions/scorpion2-frame-map.yaml` (spins nothing unless asked with --spin).
name: scorpion2-frame-map
description: Receipt grid on the 2 × 1 m plate, drive over CAN (frame-map profile).

plate:
  id: P-2024-0117
  length_mm: 2000
  width_mm: 1000
  thickness_mm: 12
  material: steel
  grade: S355J2+N
  heat_number: H-58213

pattern:
  preset: receipt-grid
  line_ratios: [0.25, 0.5, 0.75]
  edge_offset_mm: 50
  gauge_ratios: [0.25, 0.5, 0.75]
  min_coverage_percent: 10

crawler:
  model: scorpion-2
  footprint_length_mm: 280
  footprint_width_mm: 220
  track_width_mm: 200
  wheel_radius_mm: 30
  encoder_counts_per_rev: 1024
  max_speed_mm_s: 100
  camera:
    intrinsics: {width: 848, height: 480, fx: 426.0, fy: 426.0, ppx: 424.0, ppy: 240.0, depth_scale: 0.001}
    mount: {x_mm: 50, y_mm: 0, z_mm: 300, pitch_deg: 30, roll_deg: 0, yaw_deg: 0}
    max_range_mm: 2000
    # How far this camera sees the plate reach beyond its edges, px: measured once with
    # planner calibrate (docs/localization.md); these are the simulated reference D435's.
    edge_bleed:
      right: {along_rows_px: 1.519, along_columns_px: 0.996, uncertainty_px: 0.101, outward_mm: -0.14, frames: 60}
      left: {along_rows_px: 0.145, along_columns_px: 1.023, uncertainty_px: 0.058, outward_mm: -0.08, frames: 60}

localization:
  plugin: depth-edge
  config: {mode: robust}

drive:
  plugin: scorpion2-can
  config:
    # On the crawler: the SocketCAN interface. `sim` puts a simulated crawler speaking this
    # frame map on an in-memory bus, so this mission runs anywhere.
    interface: sim
    profile: frame-map
    frame_map:
      # Signals: physical = raw × scale + offset; speeds in mm/s, encoders in counts.
      command:
        id: 0x210
        length: 8
        left_speed:  {byte: 0, bits: 16, signed: true, scale: 0.1}   # 0.1 mm/s per bit
        right_speed: {byte: 2, bits: 16, signed: true, scale: 0.1}
        enable:      {byte: 4, bit: 0}
        estop:       {byte: 4, bit: 1}
        fault_reset: {byte: 4, bit: 2}
        counter:     {byte: 7, bit: 4, bits: 4}                      # rolling, 0–15
      feedback:
        - id: 0x290                   # encoders and speeds, every 20 ms
          period_ms: 20
          left_counts:  {byte: 0, bits: 32, signed: true}
          right_counts: {byte: 4, bits: 32, signed: true}
        - id: 0x291                   # status, every 50 ms
          period_ms: 50
          fault:      {byte: 0, bit: 0}
          enabled:    {byte: 0, bit: 1}
          fault_code: {byte: 1, bits: 8}
          left_speed:  {byte: 2, bits: 16, signed: true, scale: 0.1}
          right_speed: {byte: 4, bits: 16, signed: true, scale: 0.1}
      heartbeat: {id: 0x710, period_ms: 100, data: [0x05]}
      alive: [0x290, 0x291]           # the crawler is gone when either stops
      alive_timeout_ms: 250
      command_timeout_ms: 250         # the crawler's firmware stops after this long without commands

probe:
  plugin: sim-ut
  # A flat 2.25 MHz probe of 38 mm (1.5 in): its −6 dB beam is 35 mm wide at its
  # narrowest through the plate, so a 30 mm strip is what each pass covers.
  frequency_mhz: 2.25
  element_mm: 38
  footprint_width_mm: 30
  # On an arm to the crawler's right, so that the edge lines can be scanned with the
  # footprint well clear of the edge.
  x_mm: 0
  y_mm: -200
  gauge_dwell_s: 3

control:
  lookahead_mm: 150
  set_speed_mm_s: 40
  kp_mm_s_per_deg: 15
  rate_hz: 10

safety:
  min_edge_clearance_mm: 20
  slow_after_refused_frames: 5
  stop_after_refused_frames: 15

start:
  corner: south-west
  edge: south
  offset_mm: 200
  distance_to_edge_ahead_mm: 1400


simulation:
  seed: 1
  profile: steel-240lux
  pitch_error_deg: 0.5
  roll_error_deg: -0.3
  motor_mismatch_percent: 1
  slip_percent: 0.5
  thickness_variation_mm: 0.1
  defects:
    - {kind: lamination, x_mm: 1200, y_mm: 500, diameter_mm: 40, depth_mm: 6}
    - {kind: inclusion, x_mm: 700, y_mm: 250, diameter_mm: 10, depth_mm: 4}

# The run recording (run.mcap, for Foxglove): one depth image a second keeps it near 15 MB a
# minute (every frame, the default, is about 155 MB a minute).
recording:
  depth_image_every: 10
