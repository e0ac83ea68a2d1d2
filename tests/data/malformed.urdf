<?xml version="1.0"?>
<robot name="malformed">
  <link name="a">
    <inertial>
  </link>
</robot>
