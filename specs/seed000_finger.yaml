# Seed 000: base joint of a modular dexterous finger (yaw + pitch through a 2-motor differential),
# middle joint, and a distal joint coupled 1:1 to the middle joint. SI units, radians.
#
# From the paper's CAD table: m2, m3, m4, l2, l3 and I2..I4.
# Chosen here (the paper leaves them out), documented in docs/specs.md:
# - Geometry: the finger points up along +z at q = 0; yaw about the base x axis, pitch about the
#   y axis after yaw (the two axes intersect: l1 = 0), middle and distal parallel to pitch.
# - l4 = 0.020 m (fingertip beyond the distal joint); COMs at mid-link (d_i = l_i/2).
# - Link 1 (the differential's cross piece between yaw and pitch): m1 = 0.010 kg, COM on the axes.
# - I2..I4 are not possible as link inertias about the COM (radii of gyration of 36 mm and 87 mm on
#   links 25 mm long), so they are read as reflected drive (rotor) inertia at each joint: joint
#   armature. The differential gives yaw the same reflected inertia as pitch
#   (Aᵀ diag(J, J) A = 2J·1), so I1 = I2. Links get slender-rod inertias m l²/12.
# - Friction acts on the two motors (different on each, as the experiment needs) and on joint 3.
name: seed000_finger
description: "Seed 000 finger: differential yaw/pitch base, middle joint, distal coupled 1:1 to middle."
parameters:
  l2: 0.055
  l3: 0.025
  l4: 0.020
  m1: 0.010
  m2: 0.0607
  m3: 0.0145
  m4: 0.0216
  I2: 1.91e-4
  I3: 1.91e-5
  I4: 1.64e-4
gravity: [0, 0, -9.81]
joints:
  - name: yaw
    type: revolute
    axis: [1, 0, 0]
    armature: I2
    inertial:
      mass: m1
      com: [0, 0, 0]
      inertia: {ixx: 1.0e-6, iyy: 1.0e-6, izz: 1.0e-6}
  - name: pitch
    type: revolute
    axis: [0, 1, 0]
    armature: I2
    inertial:
      mass: m2
      com: [0, 0, "l2/2"]
      inertia: {ixx: "m2*l2**2/12", iyy: "m2*l2**2/12", izz: "m2*l2**2/100"}
  - name: middle
    type: revolute
    axis: [0, 1, 0]
    origin: {xyz: [0, 0, l2]}
    armature: I3
    friction: {viscous: 2.0e-4, coulomb: 3.0e-3, static: 4.0e-3}
    inertial:
      mass: m3
      com: [0, 0, "l3/2"]
      inertia: {ixx: "m3*l3**2/12", iyy: "m3*l3**2/12", izz: "m3*l3**2/100"}
  - name: distal
    type: revolute
    axis: [0, 1, 0]
    origin: {xyz: [0, 0, l3]}
    armature: I4
    inertial:
      mass: m4
      com: [0, 0, "l4/2"]
      inertia: {ixx: "m4*l4**2/12", iyy: "m4*l4**2/12", izz: "m4*l4**2/100"}
frames:
  - {name: tip, parent: distal_link, xyz: [0, 0, l4]}
couplings:
  - {joint: distal, master: middle, ratio: 1.0}
actuation:
  # motor positions [θ_d1, θ_d2] = [[-1, 1], [1, 1]] [yaw, pitch] (the paper's (^j_dL)^-1)
  joints: [yaw, pitch]
  matrix: [[-1, 1], [1, 1]]
  motors: [motor1, motor2]
  friction:
    - {viscous: 1.0e-4, coulomb: 6.0e-3, static: 8.0e-3}
    - {viscous: 1.5e-4, coulomb: 9.0e-3, static: 1.2e-2}
