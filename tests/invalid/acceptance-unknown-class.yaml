# expect-field: acceptance.class
# expect-line: 17
# expect-text: must be a body class S0–S3 and an edge class E0–E4
plate:
  id: P-1
  length_mm: 2000
  width_mm: 1000
  thickness_mm: 12
  material: steel
pattern:
  preset: receipt-grid
start:
  edge: south
  offset_mm: 250
  distance_to_edge_ahead_mm: 1400
acceptance:
  class: S5/E3
