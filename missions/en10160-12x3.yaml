# yaml-language-server: $schema=mission.schema.json
# A 12 × 3 m, 40 mm plate to EN 10160: a 50 mm edge zone scanned along every edge (two probe
# passes) and body lines along the length every 200 mm. The body spacing is the order's figure:
# EN 10160's own is not verified here, so the planner insists it is given.
name: en10160-12x3

plate:
  id: P-2024-0388
  length_mm: 12000
  width_mm: 3000
  thickness_mm: 40
  material: steel
  grade: S460ML
  heat_number: 7C2231

pattern:
  preset: en10160
  body_spacing_mm: 200
  body_direction: longitudinal
  min_coverage_percent: 10

localization:
  plugin: depth-edge
  # A body line 1.3 m from the nearer edge puts the raster 1.4–2 m ahead, where an image row
  # spans 2–3 cm of plate: under 30 rows in all. A 40 mm step stands far out of the noise
  # there, so fewer edge points than the default 40 will do.
  # Single frames there pin the edge to some tens of millimetres (each says how well: its
  # standard error) and two in five are refused as no evidence; the fusion weighs what they
  # say, and holds the line to a few millimetres (measured: 2.4 mm RMS at 1.3 m).
  config: {min_edge_points: 20}
  # Such a leg's raster starts 1.42 m ahead and needs most of its 0.6 m: its last 1.9 m before
  # the edge ahead (where the stop is, on the edge ahead seen) are driven on odometry and the
  # fused heading.
  max_dead_reckoning_mm: 2000

probe:
  plugin: sim-ut
  # A flat 2.25 MHz probe of 38 mm (1.5 in): its −6 dB beam is 29 mm wide at its
  # narrowest through the plate, so a 28 mm strip is what each pass covers.
  frequency_mhz: 2.25
  element_mm: 38
  footprint_width_mm: 28
  # The probe arm on the crawler's left: the middle body line is then driven with its edge on
  # the right, where the camera reaches 1.33 m (the D435's left band with no depth costs its
  # left side 50 mm of reach).
  y_mm: 200

start:
  edge: south
  offset_mm: 250
  distance_to_edge_ahead_mm: 11500

safety:
  # On the far body lines a run of refused frames is no fault: 4 s is 160 mm of travel on
  # odometry and the fused heading.
  stop_after_refused_frames: 40
