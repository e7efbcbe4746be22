# Seed 004: tendon-driven first finger of a Shadow-like hand, 3 independent DOF:
# abduction (j4, about the palm x axis), MCP flexion (j3), PIP flexion (j2), and DIP (j1)
# coupled 1:1 to PIP as the Shadow hand's shared J0 tendon. Finger along +z at q = 0.
# The paper gives only ~20 g and inertia < 1.7e-4 kg·m²; the lengths are the Shadow hand's
# (45, 25, 26 mm) and every tendon number is chosen here (docs/specs.md). The paper neglects
# gravity: set the parameter g = 0 for its quasi-static analysis.
name: seed004_tendon_finger
description: "Seed 004 tendon-driven 3-DOF finger (abduction, MCP, PIP; DIP coupled to PIP)."
parameters:
  l1: 0.045
  l2: 0.025
  l3: 0.026
  m1: 0.009
  m2: 0.006
  m3: 0.005
  g: 9.81
  pretension: 0.02
  backlash: 0.02
  k_tendon: 3.0
  f_tendon: 4.0e-3
gravity: [0, 0, "-g"]
joints:
  - name: j4
    type: revolute
    axis: [1, 0, 0]
    transmission: {type: tendon, pretension: pretension, backlash: backlash, stiffness: k_tendon, friction: f_tendon}
    friction: {viscous: 1.0e-4, coulomb: 2.0e-3, static: 3.0e-3}
  - name: j3
    type: revolute
    axis: [0, 1, 0]
    transmission: {type: tendon, pretension: pretension, backlash: backlash, stiffness: k_tendon, friction: f_tendon}
    friction: {viscous: 1.0e-4, coulomb: 2.0e-3, static: 3.0e-3}
    inertial:
      mass: m1
      com: [0, 0, "l1/2"]
      inertia: {ixx: "m1*l1**2/12", iyy: "m1*l1**2/12", izz: "m1*l1**2/100"}
  - name: j2
    type: revolute
    axis: [0, 1, 0]
    origin: {xyz: [0, 0, l1]}
    transmission: {type: tendon, pretension: pretension, backlash: backlash, stiffness: k_tendon, friction: f_tendon}
    friction: {viscous: 1.0e-4, coulomb: 2.0e-3, static: 3.0e-3}
    inertial:
      mass: m2
      com: [0, 0, "l2/2"]
      inertia: {ixx: "m2*l2**2/12", iyy: "m2*l2**2/12", izz: "m2*l2**2/100"}
  - name: j1
    type: revolute
    axis: [0, 1, 0]
    origin: {xyz: [0, 0, l2]}
    inertial:
      mass: m3
      com: [0, 0, "l3/2"]
      inertia: {ixx: "m3*l3**2/12", iyy: "m3*l3**2/12", izz: "m3*l3**2/100"}
frames:
  - {name: tip, parent: j1_link, xyz: [0, 0, l3]}
couplings:
  - {joint: j1, master: j2, ratio: 1.0}
