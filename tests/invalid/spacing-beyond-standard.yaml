# expect-field: pattern.spacing_mm
# expect-line: 12
# expect-text: must lie in (0, 100] mm
plate:
  id: P-1
  length_mm: 2000
  width_mm: 1000
  thickness_mm: 20
  material: steel
pattern:
  preset: astm-a435-transverse
  spacing_mm: 150
start:
  edge: south
  offset_mm: 250
  distance_to_edge_ahead_mm: 1400
