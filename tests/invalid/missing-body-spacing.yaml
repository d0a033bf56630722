# expect-field: pattern.body_spacing_mm
# expect-line: 11
# expect-text: is required for en10160
plate:
  id: P-1
  length_mm: 2000
  width_mm: 1000
  thickness_mm: 12
  material: steel
pattern:
  preset: en10160
start:
  edge: south
  offset_mm: 250
  distance_to_edge_ahead_mm: 1400
