# yaml-language-server: $schema=../../missions/mission.schema.json
# The yard tests' template: the receipt example without flaws, one depth image in 100.
# Receipt inspection of the paper's 2 × 1 m, 12 mm carbon-steel plate (Gilmour et al., Fig. 1
# and Fig. 3): three line scans along the length at quarter widths, an edge line 50 mm in from
# each long edge, and spot gauges where the lines cross the quarter lengths.
name: yard-test
description: Paper set-up, 240 lux yard lighting; start 200 mm from the south edge, 1400 mm from the east edge ahead.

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
  plugin: sim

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

# What the plate must meet (the evaluation is indicative: the standards' figures are recalled).
acceptance:
  standard: en10160
  class: S1/E1
  complete_loss_percent: 95
  thickness_minus_mm: 0.3
  thickness_plus_mm: 1.0

# The report's header.
report:
  report_id: RI-2024-0117
  site: Barrow yard, bay 3
  customer: Hull programme
  standard_edition: EN 10160:1999
  procedure: UT-RI-07 rev C
  # Frequency and size are printed from the probe section.
  probe_type: single element, flat
  couplant: water
  instrument: simulated flaw detector (planner sim-ut)
  probe: simulated single-element 2.25 MHz 38 mm
  calibration_block: simulated step wedge 5–25 mm
  reference_sensitivity_db: 42
  scanning_level_db: 48
  recording_level: 50 % of the reference echo
  surface_condition: as rolled, dry
  operator: A. Inspector
  certification_scheme: PCN
  certification_level: "2"
  certification_number: "123456"

# The simulated world `planner run` drives in (ignored on hardware): steel at 240 lux, the
# camera 0.5° steeper and 0.3° rolled against its nominal mount, a 1 % motor mismatch, and two
# flaws under the scan lines for the probe to find.
simulation:
  seed: 1
  profile: steel-240lux
  pitch_error_deg: 0.5
  roll_error_deg: -0.3
  motor_mismatch_percent: 1
  slip_percent: 0.5
  thickness_variation_mm: 0.1
# The run recording (run.mcap, for Foxglove): one depth image a second keeps it near 15 MB a
# minute (every frame, the default, is about 155 MB a minute).
recording:
  depth_image_every: 100
