# expect-field: start.edge
# expect-line: 13
# expect-text: must be south (heading east) or west
plate:
  id: P-1
  length_mm: 2000
  width_mm: 1000
  thickness_mm: 12
  material: steel
pattern:
  preset: receipt-grid
start:
  edge: north
  offset_mm: 250
  distance_to_edge_ahead_mm: 1400
