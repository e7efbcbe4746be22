# Franka Emika Panda from example-robot-data: the 7-joint chain panda_link0 → panda_hand_tcp.
# The finger joints are locked at zero (their bodies stay, as fixed mass on the hand).
name: panda
description: "Franka Panda arm (7 joints) from example-robot-data, tip at the hand TCP."
urdf: example-robot-data://panda_description/urdf/panda.urdf
base: panda_link0
tip: panda_hand_tcp
