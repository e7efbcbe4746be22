# Seed 001: elastic-joint finger with a differential (2-motor) yaw/pitch base and a middle joint.
# The paper gives no geometry, masses, stiffness or motor data (see docs/seed_parameters.md);
# every number below is chosen here and documented in docs/specs.md:
# - layout as the seed-000 finger (finger up along +z, yaw about x, pitch and middle about y);
#   the middle link carries the distal phalanx rigidly (one link to the tip);
# - harmonic-drive-like series elasticity K = 15 N·m/rad per motor, reflected motor inertia
#   J_m = 2e-4 kg·m², motor damping B_m = 2e-3 N·m·s/rad. With the actuation map the rows of
#   elastic_params follow the drive coordinates (motor1, motor2, middle);
# - motor friction b, c for the EKF observer to estimate.
name: seed001_elastic_finger
description: "Seed 001 elastic finger: differential yaw/pitch base and middle joint, series-elastic drives."
parameters:
  l2: 0.050
  l3: 0.060
  m1: 0.010
  m2: 0.060
  m3: 0.040
  K: 15.0
  Jm: 2.0e-4
  Bm: 2.0e-3
gravity: [0, 0, -9.81]
joints:
  - name: yaw
    type: revolute
    axis: [1, 0, 0]
    transmission: {type: elastic, stiffness: K, motor_inertia: Jm, motor_damping: Bm}
    inertial:
      mass: m1
      inertia: {ixx: 1.0e-6, iyy: 1.0e-6, izz: 1.0e-6}
  - name: pitch
    type: revolute
    axis: [0, 1, 0]
    transmission: {type: elastic, stiffness: K, motor_inertia: Jm, motor_damping: Bm}
    inertial:
      mass: m2
      com: [0, 0, "l2/2"]
      inertia: {ixx: "m2*l2**2/12", iyy: "m2*l2**2/12", izz: "m2*l2**2/100"}
  - name: middle
    type: revolute
    axis: [0, 1, 0]
    origin: {xyz: [0, 0, l2]}
    transmission: {type: elastic, stiffness: K, motor_inertia: Jm, motor_damping: Bm}
    friction: {viscous: 3.0e-3, coulomb: 1.5e-2, static: 2.0e-2}
    inertial:
      mass: m3
      com: [0, 0, "l3/2"]
      inertia: {ixx: "m3*l3**2/12", iyy: "m3*l3**2/12", izz: "m3*l3**2/100"}
frames:
  - {name: tip, parent: middle_link, xyz: [0, 0, l3]}
actuation:
  joints: [yaw, pitch]
  matrix: [[-1, 1], [1, 1]]
  motors: [motor1, motor2]
  friction:
    - {viscous: 3.0e-3, coulomb: 1.5e-2, static: 2.0e-2}
    - {viscous: 4.0e-3, coulomb: 2.0e-2, static: 2.5e-2}
