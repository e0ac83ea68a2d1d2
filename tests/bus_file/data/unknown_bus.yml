# A bus that master.buses does not name, and a node without a bus on two buses.
master:
  sync_period: 0.002
  buses: [vcan0, vcan1]
defaults:
  eds: ../../../sim/drives/osftde_drive.eds
  gear_ratio: 100
  counts_per_turn: 131072
  rated_torque: 0.1
  max_torque: 1000
nodes:
  joint1: {node_id: 1, bus: vcan0}
  joint2: {node_id: 2, bus: vcan2}
  joint3: {node_id: 3}
