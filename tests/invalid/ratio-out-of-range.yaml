# expect-field: pattern.line_ratios[1]
# expect-line: 12
# expect-text: must lie in (0, 1)
plate:
  id: P-1
  length_mm: 2000
  width_mm: 1000
  thickness_mm: 12
  material: steel
pattern:
  preset: receipt-grid
  line_ratios: [0.25, 1.2]
start:
  edge: south
  offset_mm: 250
  distance_to_edge_ahead_mm: 1400
