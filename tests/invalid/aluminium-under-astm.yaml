# expect-field: plate.material
# expect-line: 9
# expect-text: outside the scope of ASTM A435
plate:
  id: P-1
  length_mm: 2000
  width_mm: 1000
  thickness_mm: 20
  material: aluminium
pattern:
  preset: astm-a435-grid
start:
  edge: south
  offset_mm: 250
  distance_to_edge_ahead_mm: 1400
