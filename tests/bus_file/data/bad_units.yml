# Units no drive can give.
master:
  sync_period: 0.005
  buses: [vcan0]
defaults:
  eds: ../../../sim/drives/osftde_drive.eds
  gear_ratio: 100
  counts_per_turn: 131072
  rated_torque: 0.1
  max_torque: 1000
nodes:
  joint1: {node_id: 1, counts_per_turn: 0}
  joint2: {node_id: 2, rated_torque: 0}
  joint3:
    node_id: 3
    gear_ratio: -1
  joint4: {node_id: 4, rated_torque: .inf}
  joint5: {node_id: 5, rated_torque: 0.1234}
  joint6: {node_id: 6, gear_ratio: .nan}
