# expect-field: 
# expect-line: 5
# expect-text: missing field `width_mm`
plate:
  id: P-1
  length_mm: 2000
  thickness_mm: 12
  material: steel
pattern:
  preset: receipt-grid
start:
  edge: south
  offset_mm: 250
  distance_to_edge_ahead_mm: 1400
