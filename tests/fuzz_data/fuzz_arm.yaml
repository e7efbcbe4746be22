# fuzz base: every feature of the spec format on four moving joints (valid, verified).
name: fuzz_arm
description: "Fuzz base: revolute, prismatic, fixed and coupled joints, actuation, an elastic drive."
parameters: {l1: 0.25, l2: 0.2, m1: 1.2, m2: 0.6, m3: 0.3, k: 40.0}
parameter_sets:
  light: {m1: 0.8, m2: 0.4}
gravity: [0, 0, -9.81]
base: world
joints:
  - name: shoulder
    type: revolute
    axis: [0, 0, 1]
    armature: 0.001
    friction: {viscous: 0.01, coulomb: 0.02, static: 0.03}
    inertial:
      mass: m1
      com: ["l1/2", 0, 0]
      inertia: {ixx: "m1*l1**2/100", iyy: "m1*l1**2/12", izz: "m1*l1**2/12"}
  - name: slide
    type: prismatic
    axis: [1, 0, 0]
    origin: {xyz: [l1, 0, 0], rpy: [0, 0, "pi/6"]}
    inertial:
      mass: m2
      com: [0, 0, 0.01]
      inertia: {ixx: 0.001, iyy: 0.002, izz: 0.002, ixy: 0.0001}
  - name: mount
    type: fixed
    origin: {xyz: [0.05, 0, 0]}
    inertial: {mass: 0.1, inertia: {ixx: 1.0e-4, iyy: 1.0e-4, izz: 1.0e-4}}
  - name: wrist
    type: revolute
    axis: [0, 1, 0]
    origin: {xyz: [0, 0, "l2/4"]}
    transmission: {type: elastic, stiffness: k, motor_inertia: 2.0e-4, motor_damping: 2.0e-3}
    inertial:
      mass: m3
      com: [0, 0, "l2/2"]
      inertia: {ixx: "m3*l2**2/12", iyy: "m3*l2**2/12", izz: "m3*l2**2/100"}
  - name: finger
    type: revolute
    axis: [0, 1, 0]
    origin: {xyz: [0, 0, l2]}
    inertial:
      mass: 0.05
      com: [0, 0, 0.02]
      inertia: {ixx: 1.0e-5, iyy: 1.0e-5, izz: 1.0e-6}
frames:
  - {name: tip, parent: finger_link, xyz: [0, 0, 0.04]}
  - {name: camera, parent: mount_link, xyz: [0, 0.02, 0], rpy: [0, "pi/2", 0]}
couplings:
  - {joint: finger, master: wrist, ratio: 0.5, offset: 0.1}
actuation:
  joints: [shoulder, slide]
  matrix: [[1, 0.5], [0, 1]]
  motors: [m_shoulder, m_slide]
  friction:
    - {viscous: 0.001, coulomb: 0.002}
    - {viscous: 0.002}
