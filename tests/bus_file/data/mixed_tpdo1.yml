# One TPDO1 layout for all drives: joint2 adds torque actual, joint1 does not.
master:
  sync_period: 0.001
  buses: [vcan0]
defaults:
  eds: ../../../sim/drives/osftde_drive.eds
  gear_ratio: 100
  counts_per_turn: 131072
  rated_torque: 0.1
  max_torque: 1000
nodes:
  joint1:
    node_id: 1
    tpdo: {1: {mapping: [{index: 0x6041}, {index: 0x6064}]}}
  joint2:
    node_id: 2
    tpdo: {1: {mapping: [{index: 0x6041}, {index: 0x6064}, {index: 0x6077}]}}
