# Extra SDO writes that cannot be sent: an object the master writes itself,
# a value out of its type's range, an unknown type, a missing value.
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
    sdo:
      - {index: 0x6072, sub_index: 0, value: 1000, type: u16}
      - {index: 0x2000, sub_index: 0, value: 300, type: u8}
      - {index: 0x2001, sub_index: 0, value: 1, type: float}
      - {index: 0x2002, sub_index: 0, type: i32}
