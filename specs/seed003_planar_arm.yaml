# Seed 003: planar 2-link arm (Zhao et al. 2009 form) in the x-y plane, gravity along -y.
# Point masses at the link ends (the paper's (m1 + m2) r1² term) plus rotational inertia j_i about
# the COM (izz; ixx = iyy = j/2, a flat body, for a valid 3-D inertia).
# Defaults: the paper's robots of simulation 1 and robot 1 of Table 2 (r = 0.3 m, m = 1 kg,
# j = 5 kg·m², the paper prints "kg·m"); parameter set table2_robot2: r = 0.2 m, m = 0.8 kg
# (j is not given for it; kept at 5).
name: seed003_planar_arm
description: "Seed 003 planar 2-link arm with uncertain kinematics (r1, r2) and dynamics."
parameters: {r1: 0.3, r2: 0.3, m1: 1.0, m2: 1.0, j1: 5.0, j2: 5.0}
parameter_sets:
  table2_robot2: {r1: 0.2, r2: 0.2, m1: 0.8, m2: 0.8}
gravity: [0, -9.81, 0]
joints:
  - name: q1
    type: revolute
    axis: [0, 0, 1]
    inertial: {mass: m1, com: [r1, 0, 0], inertia: {ixx: "j1/2", iyy: "j1/2", izz: j1}}
  - name: q2
    type: revolute
    axis: [0, 0, 1]
    origin: {xyz: [r1, 0, 0]}
    inertial: {mass: m2, com: [r2, 0, 0], inertia: {ixx: "j2/2", iyy: "j2/2", izz: j2}}
frames:
  - {name: tip, parent: q2_link, xyz: [r2, 0, 0]}
kinematic_parameters: [r1, r2]
