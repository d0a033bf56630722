# expect-field: plate.width_mm
# expect-line: 7
# expect-text: smaller than the crawler plus clearances
plate:
  id: P-1
  length_mm: 300
  width_mm: 300
  thickness_mm: 12
  material: steel
pattern:
  preset: receipt-grid
start:
  edge: south
  offset_mm: 250
  distance_to_edge_ahead_mm: 1400
