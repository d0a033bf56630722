# expect-field: drive.config.frame_map.command.right_speed
# expect-line: 26
# expect-text: bit 8 (byte 1, bit 0) is already used by another signal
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
drive:
  plugin: scorpion2-can
  config:
    interface: can0
    profile: frame-map
    frame_map:
      command:
        id: 0x210
        left_speed: {byte: 0, bits: 16, signed: true}
        right_speed:
          byte: 1
      feedback:
        - id: 0x290
          period_ms: 20
          left_counts: {byte: 0, bits: 32}
          right_counts: {byte: 4, bits: 32}
