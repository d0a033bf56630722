# expect-field: plate.thickness_mm
# expect-line: 8
# expect-text: must be a positive number of mm
plate:
  id: P-1
  length_mm: 2000
  width_mm: 1000
  thickness_mm: .nan
  material: steel
pattern:
  preset: receipt-grid
start:
  edge: south
  offset_mm: 250
  distance_to_edge_ahead_mm: 1400
