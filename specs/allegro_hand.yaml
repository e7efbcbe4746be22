# The whole Allegro hand (right) from example-robot-data: 16 joints, four fingers on a fixed palm.
# Joints are numbered finger by finger (index joint_0.0-3.0, middle 4.0-7.0, ring 8.0-11.0, thumb
# 12.0-15.0); the fingertip frames keep their URDF link names (link_3.0_tip, ... : the centres of
# the 12 mm fingertip spheres) and `tip` is the index fingertip. Limits, damping (10) and friction
# (12) are the URDF's own.
name: allegro_hand
description: "Allegro right hand (16 joints) from example-robot-data, fingertip frames link_3.0_tip (index), link_7.0_tip (middle), link_11.0_tip (ring), link_15.0_tip (thumb)."
urdf: example-robot-data://allegro_hand_description/urdf/allegro_right_hand.urdf
base: palm_link
tips: [link_3.0_tip, link_7.0_tip, link_11.0_tip, link_15.0_tip]
