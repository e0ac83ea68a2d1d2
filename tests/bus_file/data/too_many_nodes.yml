# 13 drives: one more than sim::kMaxRobotJoints (the master's kMaxDrives is 16).
master:
  sync_period: 0.01
  buses: [vcan0, vcan1, vcan2]
defaults:
  eds: ../../../sim/drives/osftde_drive.eds
  gear_ratio: 100
  counts_per_turn: 131072
  rated_torque: 0.1
  max_torque: 1000
nodes:
  j1: {node_id: 1, bus: vcan0}
  j2: {node_id: 2, bus: vcan0}
  j3: {node_id: 3, bus: vcan0}
  j4: {node_id: 4, bus: vcan0}
  j5: {node_id: 5, bus: vcan1}
  j6: {node_id: 6, bus: vcan1}
  j7: {node_id: 7, bus: vcan1}
  j8: {node_id: 8, bus: vcan1}
  j9: {node_id: 9, bus: vcan2}
  j10: {node_id: 10, bus: vcan2}
  j11: {node_id: 11, bus: vcan2}
  j12: {node_id: 12, bus: vcan2}
  j13: {node_id: 13, bus: vcan2}
