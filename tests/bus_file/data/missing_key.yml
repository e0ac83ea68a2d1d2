# joint2 has no gear_ratio, and the file none in defaults.
master:
  sync_period: 0.001
  buses: [vcan0]
defaults:
  eds: ../../../sim/drives/osftde_drive.eds
  counts_per_turn: 131072
  rated_torque: 0.1
  max_torque: 1000
nodes:
  joint1: {node_id: 1, gear_ratio: 100}
  joint2: {node_id: 2}
