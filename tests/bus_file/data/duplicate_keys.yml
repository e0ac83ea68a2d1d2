# A key twice in one node, and a joint name twice.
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
    node_id: 2
  joint2: {node_id: 3}
  joint2: {node_id: 4}
