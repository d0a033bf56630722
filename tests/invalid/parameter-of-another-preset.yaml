# expect-field: pattern.spacing_mm
# expect-line: 12
# expect-text: is not a parameter of receipt-grid
plate:
  id: P-1
  length_mm: 2000
  width_mm: 1000
  thickness_mm: 12
  material: steel
pattern:
  preset: receipt-grid
  spacing_mm: 225
start:
  edge: south
  offset_mm: 250
  distance_to_edge_ahead_mm: 1400
