# expect-field: plate.thickness_mm
# expect-line: 8
# expect-text: outside the scope of EN 10160 (6 to 150 mm
plate:
  id: P-1
  length_mm: 2000
  width_mm: 1000
  thickness_mm: 4
  material: steel
pattern:
  preset: en10160
  body_spacing_mm: 200
start:
  edge: south
  offset_mm: 250
  distance_to_edge_ahead_mm: 1400
