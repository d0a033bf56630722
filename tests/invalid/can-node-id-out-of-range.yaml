# expect-field: drive.config.cia402.nodes[1].node_id
# expect-line: 25
# expect-text: 200 is not a CANopen node id (1–127)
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
    profile: cia402
    cia402:
      nodes:
        - node_id: 1
          side: left
        - node_id: 200
          side: right
