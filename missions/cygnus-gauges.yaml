# yaml-language-server: $schema=mission.schema.json
# A thickness survey of the paper's 2 × 1 m, 12 mm plate with a Cygnus ROV / Mark 2+ gauge on
# its RS-422 line: twelve spot gauges on a 4 × 3 grid, no line scans (the gauge reads 4 times a
# second, too slow to scan). `port: sim` is a simulated gauge speaking the real serial format on
# a pseudo-terminal; on the crawler, name the adapter's device (`port: /dev/ttyUSB0`).
name: cygnus-gauges
description: Spot thickness survey with a Cygnus gauge on the simulated 2 × 1 m plate.

plate:
  id: P-2024-0118
  length_mm: 2000
  width_mm: 1000
  thickness_mm: 12
  material: steel
  grade: S355J2+N
  heat_number: H-58213

pattern:
  preset: gauge-survey
  gauges: {counts: [4, 3], margin_mm: 250}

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
    edge_bleed:
      right: {along_rows_px: 1.519, along_columns_px: 0.996, uncertainty_px: 0.101, outward_mm: -0.14, frames: 60}
      left: {along_rows_px: 0.145, along_columns_px: 1.023, uncertainty_px: 0.058, outward_mm: -0.08, frames: 60}

localization:
  plugin: depth-edge
  config: {mode: robust}

drive:
  plugin: sim

probe:
  plugin: cygnus
  config:
    port: sim
    # A dwell of 3 s gives 12 readings: at least 6 valid, within 0.3 mm of each other.
    min_readings: 6
    max_spread_mm: 0.3
  # The gauge's dual-element probe, on the arm to the crawler's right.
  frequency_mhz: 5
  element_mm: 10
  footprint_width_mm: 5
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

acceptance:
  standard: en10160
  class: S1/E1
  complete_loss_percent: 95
  thickness_minus_mm: 0.3
  thickness_plus_mm: 1.0

report:
  report_id: TS-2024-0118
  site: Barrow yard, bay 3
  instrument: Cygnus ROV gauge (simulated, on a pseudo-terminal)
  probe: dual-element 5 MHz 10 mm
  operator: A. Inspector

simulation:
  seed: 1
  profile: steel-240lux
  pitch_error_deg: 0.5
  roll_error_deg: -0.3
  motor_mismatch_percent: 1
  slip_percent: 0.5
  thickness_variation_mm: 0.1
  defects:
    - {kind: lamination, x_mm: 1250, y_mm: 500, diameter_mm: 60, depth_mm: 6}

recording:
  depth_image_every: 10
