"""Part of experiment ``max-torque-force`` (seed 004): two seed-004 fingers rotate a cylinder by
20° with the pseudo-stiffness grasp law on the max-torque force loop (the paper's in-hand
manipulation demonstration). Plant, loop, sensor and gain settings are those of
:mod:`modelgen.experiments.max_torque_force`; its ``run`` calls :func:`rotation`.
"""

from __future__ import annotations

import numpy as np

from modelgen.experiments.max_torque_force import LOOP, MT, PLANT, Q0, TS, _model, _sensors

K_GRASP, SQUEEZE_M, R_OBJ = 150.0, 8e-3, 0.02
PSI_END = np.radians(20.0)
HOLD_BELOW = 7e-3  # N·m: joint static + tendon-path friction of one joint (B_fr)


def _rz(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def rotation(progress=print, duration=3.5, dt=5e-4):
    """Two fingers hold a vertical cylinder (radius 20 mm, I = 2e-5 kg·m², bearing damping
    1e-3 N·m·s/rad, free to turn about its vertical axis only) and rotate it by 20° with the
    pseudo-stiffness law F_d = k(X_0 − X_c), k = 150 N/m, X_0 8 mm inside the surface (1.2 N
    squeeze), X_0 turned about the axis by ψ_d(t) (quintic 0 → 20° in 2 s). Hybrid: the flexion
    joints run the max-torque loop on F_d; the abduction joint, whose Jᵀ F_d stays below its dry
    friction (no dominance, Prop. 4.2 does not apply), tracks the inverse kinematics of the turned
    surface point (letting it switch into force mode when |τ_d| crosses the threshold made the
    object run away in a first version). Finger B is finger A
    turned by 180° about the object axis. Each contact is the tangent plane at the contact point
    (10 kN/m, 20 N·s/m, μ = 0.8) turned with the object (point, normal and stick anchor)."""
    from runtime.controllers.max_torque_force import MaxTorqueForce, PseudoStiffnessGrasp
    from runtime.controllers.trajectories import rest_to_rest
    from runtime.sim.api import Measurement, Reference
    from runtime.sim.contact import Contact
    from runtime.sim.integrators import semi_implicit
    from runtime.sim.tendon import JointPositionLoop, TendonPlant
    m, p = _model()
    tip = m.fk_reduced(Q0, p)[:3, 3]
    c = tip + np.array([R_OBJ, 0.0, 0.0])
    frames = [(np.eye(3), np.zeros(3)), (_rz(np.pi), np.array([2 * c[0], 2 * c[1], 0.0]))]
    fingers = []
    for R, t0 in frames:
        c_f = R.T @ (c - t0)
        side = R.T @ np.array([-1.0, 0.0, 0.0]) if t0[0] == 0 else R.T @ np.array([1.0, 0.0, 0.0])
        contact = Contact(point=c_f + R_OBJ * side, normal=side, stiffness=10e3, damping=20.0, mu=0.8)
        plant = TendonPlant(m, p=p, inner_loop=JointPositionLoop(3, **LOOP), contact=contact, q0=Q0, **PLANT)
        inner = MaxTorqueForce(model=m, p=p, dt=TS, tau_limit=0.3, hold_below=HOLD_BELOW, force_joints=(False, True, True), **MT)
        ctrl = PseudoStiffnessGrasp(controller=inner, k=K_GRASP)
        plant.reset(), ctrl.reset()
        sens = _sensors()
        sens.reset(np.random.default_rng(len(fingers)))
        x, v = plant.initial_state()
        fingers.append({"R": R, "t": t0, "c": c_f, "side0": side, "plant": plant, "ctrl": ctrl, "sens": sens,
                        "x": x, "v": v, "u": plant.default_command()})
    I_o, b_o = 2e-5, 1e-3
    psi, w = 0.0, 0.0
    hist, ferr = [], []
    sub = int(round(TS / dt))
    for k in range(int(round(duration / TS)) + 1):
        t = k * TS
        psi_d = float(rest_to_rest(t, 2.0, 0.0, PSI_END)[0])
        for f in fingers:
            X0 = f["c"] + _rz(psi_d) @ (f["side0"] * (R_OBJ - SQUEEZE_M))
            out = f["plant"].outputs(f["x"], f["v"])
            q, qd, extra = f["sens"].measure(out, TS)
            surf = f["c"] + _rz(psi_d) @ (f["side0"] * R_OBJ)
            cmd = f["ctrl"].update(t, Measurement(q, qd, extra),
                                   Reference(X0, np.zeros(3), np.zeros(3), extra={"position": surf}))
            f["u"] = f["plant"].full_command(cmd)
            if t > 0.3:
                ferr.append(float(np.linalg.norm(f["ctrl"].last_F_d - out["force"])))
        hist.append((t, psi, psi_d))
        for j in range(sub):
            tau = 0.0
            for f in fingers:
                pl = f["plant"]
                pl.on_physics_step(t + j * dt, f["x"], f["v"], f["u"])
                f["x"], f["v"] = semi_implicit(pl, f["x"], f["v"], f["u"], dt)
                pos, J = pl._contact(f["x"][:3], f["v"][:3])
                F_obj = -(f["R"] @ pl.contact.force(pos, J @ f["v"][:3]))   # finger on object, world
                tau += np.cross(f["R"] @ pos + f["t"] - c, F_obj)[2]
            w += dt * (tau - b_o * w) / I_o
            dpsi = dt * w
            psi += dpsi
            Rd = _rz(dpsi)
            for f in fingers:  # the object surface turns: contact point, normal and stick anchor
                f["plant"].contact.turn(Rd, f["c"])
    h = np.array(hist)
    res = {"angle_deg": float(np.degrees(psi)), "angle_cmd_deg": float(np.degrees(PSI_END)),
           "max_force_err_N": float(max(ferr)), "rms_force_err_N": float(np.sqrt(np.mean(np.square(ferr)))),
           "model": "vertical cylinder r = 20 mm on a damped bearing (I = 2e-5 kg·m², 1e-3 N·m·s/rad), two "
                    "opposed seed-004 fingers, pseudo-stiffness F_d = k(X_0 − X_c) with k = 150 N/m (F = force of "
                    "the finger on the object, so the paper's k(X_c − X_0) is the sensor-reaction form), X_0 "
                    f"turned 20° about the axis in 2 s; flexion joints force-controlled (max-torque), abduction "
                    f"position-controlled on the turned surface point; the object turned {np.degrees(psi):.1f}°."}
    progress(f"  rotation: {res['angle_deg']:.2f} deg, max |F_d − F_c| {res['max_force_err_N']:.3f} N")
    return res, (h[:, 0], h[:, 1], h[:, 2])
