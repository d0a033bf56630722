# expect-field: start.offset_mm
# expect-line: 14
# expect-text: closer than the 20 mm clearance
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
  offset_mm: 60
  distance_to_edge_ahead_mm: 1400
