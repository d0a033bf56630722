# expect-field: control.set_speed_mm_s
# expect-line: 17
# expect-text: exceeds the crawler's max_speed_mm_s (100)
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
control:
  set_speed_mm_s: 250
