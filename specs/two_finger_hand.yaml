# A small branched hand, written by hand: a fixed palm (the base) with two fingers.
# Palm facing +x, fingers along +z at q = 0; flexion about y curls a finger toward +x.
# - index: abduction (about x), MCP, PIP and DIP flexion (about y); DIP coupled to PIP (0.75:1).
# - thumb: rotation about the palm z axis, MCP and IP flexion; its base is tilted toward −y.
# Fingertip frames index_tip and thumb_tip; `tip` (the default frame of fk, jacobian, ...) is
# named explicitly at the index fingertip, since by the hand-written rule it would otherwise be
# the last joint's child (the thumb's distal link). Lengths and masses are of a ~1:1 human hand;
# the joint limits (plain numbers, or formulas of pi) are chosen here.
name: two_finger_hand
description: "Two-finger hand (index 4 joints with DIP coupled to PIP, thumb 3 joints) on a fixed palm."
parameters:
  l1: 0.045
  l2: 0.030
  l3: 0.022
  lt1: 0.040
  lt2: 0.030
  m1: 0.020
  m2: 0.012
  m3: 0.008
  mt1: 0.025
  mt2: 0.012
joints:
  - name: index_abd
    type: revolute
    parent: base
    child: index_knuckle
    origin: {xyz: [0, 0.02, 0.09]}
    axis: [1, 0, 0]
    limits: {lower: -0.35, upper: 0.35, velocity: 6.0, effort: 0.8}
    friction: {viscous: 2.0e-4, coulomb: 2.0e-3}
    inertial:
      mass: 0.004
      inertia: {ixx: 2.0e-7, iyy: 2.0e-7, izz: 2.0e-7}
  - name: index_mcp
    type: revolute
    parent: index_knuckle
    child: index_proximal
    axis: [0, 1, 0]
    limits: {lower: -0.2, upper: "pi/2", velocity: 8.0, effort: 1.2}
    friction: {viscous: 2.0e-4, coulomb: 2.0e-3}
    inertial:
      mass: m1
      com: [0, 0, "l1/2"]
      inertia: {ixx: "m1*l1**2/12", iyy: "m1*l1**2/12", izz: "m1*l1**2/100"}
  - name: index_pip
    type: revolute
    parent: index_proximal
    child: index_middle
    origin: {xyz: [0, 0, l1]}
    axis: [0, 1, 0]
    limits: {lower: 0.0, upper: 1.8, velocity: 8.0, effort: 0.8}
    inertial:
      mass: m2
      com: [0, 0, "l2/2"]
      inertia: {ixx: "m2*l2**2/12", iyy: "m2*l2**2/12", izz: "m2*l2**2/100"}
  - name: index_dip
    type: revolute
    parent: index_middle
    child: index_distal
    origin: {xyz: [0, 0, l2]}
    axis: [0, 1, 0]
    limits: {lower: 0.0, upper: 1.2, velocity: 8.0}
    inertial:
      mass: m3
      com: [0, 0, "l3/2"]
      inertia: {ixx: "m3*l3**2/12", iyy: "m3*l3**2/12", izz: "m3*l3**2/100"}
  - name: thumb_rot
    type: revolute
    parent: base
    child: thumb_base
    origin: {xyz: [0.01, -0.025, 0.03], rpy: [-0.7, 0, 0]}
    axis: [0, 0, 1]
    limits: {lower: 0.0, upper: 1.5, velocity: 5.0, effort: 1.0}
    friction: {viscous: 2.0e-4, coulomb: 2.0e-3}
    inertial:
      mass: 0.006
      com: [0, 0, 0.005]
      inertia: {ixx: 4.0e-7, iyy: 4.0e-7, izz: 3.0e-7}
  - name: thumb_mcp
    type: revolute
    parent: thumb_base
    child: thumb_proximal
    origin: {xyz: [0, 0, 0.01]}
    axis: [0, 1, 0]
    limits: {lower: -0.3, upper: 1.2, velocity: 8.0, effort: 1.0}
    inertial:
      mass: mt1
      com: [0, 0, "lt1/2"]
      inertia: {ixx: "mt1*lt1**2/12", iyy: "mt1*lt1**2/12", izz: "mt1*lt1**2/100"}
  - name: thumb_ip
    type: revolute
    parent: thumb_proximal
    child: thumb_distal
    origin: {xyz: [0, 0, lt1]}
    axis: [0, 1, 0]
    limits: {lower: 0.0, upper: 1.5, velocity: 8.0, effort: 0.6}
    inertial:
      mass: mt2
      com: [0, 0, "lt2/2"]
      inertia: {ixx: "mt2*lt2**2/12", iyy: "mt2*lt2**2/12", izz: "mt2*lt2**2/100"}
frames:
  - {name: index_tip, parent: index_distal, xyz: [0, 0, l3]}
  - {name: thumb_tip, parent: thumb_distal, xyz: [0, 0, lt2]}
  - {name: tip, parent: index_distal, xyz: [0, 0, l3]}
couplings:
  - {joint: index_dip, master: index_pip, ratio: 0.75}
