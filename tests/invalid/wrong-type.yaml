# expect-field: 
# expect-line: 6
# expect-text: invalid type
plate:
  id: P-1
  length_mm: two metres
  width_mm: 1000
  thickness_mm: 12
  material: steel
pattern:
  preset: receipt-grid
start:
  edge: south
  offset_mm: 250
  distance_to_edge_ahead_mm: 1400
