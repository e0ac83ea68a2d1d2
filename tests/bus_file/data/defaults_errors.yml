# Errors in `defaults:` are reported once, where they are, not once per node;
# node_id is no default.
master:
  sync_period: 0.001
  buses: [vcan0]
defaults:
  node_id: 1
  eds: ../../../sim/drives/osftde_drive.eds
  gear_ratio: -2
  counts_per_turn: 131072
  rated_torque: 0.1
  max_torque: 1000
nodes:
  joint1: {node_id: 1}
  joint2: {node_id: 2}
  joint3: {node_id: 3}
