# Universal Robots UR5 from example-robot-data: the 6-joint chain base_link → tool0.
name: ur5
description: "UR5 arm (6 joints) from example-robot-data."
urdf: example-robot-data://ur_description/urdf/ur5_robot.urdf
base: base_link
tip: tool0
