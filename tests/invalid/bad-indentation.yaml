# expect-field: 
# expect-line: 12
# expect-text: did not find expected key
plate:
  id: P-1
  length_mm: 2000
  width_mm: 1000
  thickness_mm: 12
  material: steel
pattern:
   preset: receipt-grid
  oops
  preset: receipt-grid
start:
  edge: south
  offset_mm: 250
  distance_to_edge_ahead_mm: 1400
