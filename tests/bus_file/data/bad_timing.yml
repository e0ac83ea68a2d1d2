# A consumer time no longer than its producer's heartbeat period, and an RPDO
# deadline within one sync period.
master:
  sync_period: 0.01
  heartbeat_producer: 100
  drive_heartbeat_consumer: 100
  heartbeat_timeout: 40
  rpdo_timeout: 5
  buses: [vcan0]
defaults:
  eds: ../../../sim/drives/osftde_drive.eds
  gear_ratio: 100
  counts_per_turn: 131072
  rated_torque: 0.1
  max_torque: 1000
nodes:
  joint1: {node_id: 1}
