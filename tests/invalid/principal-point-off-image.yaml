# expect-field: crawler.camera.intrinsics.ppx
# expect-line: 18
# expect-text: on the image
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
crawler:
  camera:
    intrinsics: {width: 848, height: 480, fx: 426, fy: 426, ppx: 900, ppy: 240}
