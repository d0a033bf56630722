# expect-field: drive.config
# expect-line: 18
# expect-text: must be a map of the plugin's settings
plate:
  id: P-1
  length_mm: 2000
  width_mm: 1000
  thickness_mm: 12
  material: steel
pattern:
  preset: receipt-grid
start:
  edge: south
  offset_mm: 250
  distance_to_edge_ahead_mm: 1400
drive:
  plugin: sim
  config: [1, 2]
