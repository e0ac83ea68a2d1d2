# Seven drives on one 1 Mbit/s bus at 1 ms: more than the bus carries.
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
  j1: {node_id: 1}
  j2: {node_id: 2}
  j3: {node_id: 3}
  j4: {node_id: 4}
  j5: {node_id: 5}
  j6: {node_id: 6}
  j7: {node_id: 7}
