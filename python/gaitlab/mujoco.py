"""A plan replayed in MuJoCo with gaitlab's controller, judged by gaitlab's own comparison.

MuJoCo is the second simulator of the validation harness: the robot is the MJCF gaitlab
exports (`Robot.to_mjcf()`, the chain, inertias, limits and sole boxes of the robot file), and
the walk is the harness's (src/sim/replay.rs, ported step for step):

* start: the stance (right) sole flat at the origin, the plan's q(0) and q̇(0), the stance foot
  at rest;
* each step the targets are the reference at the END of the step (relabelled by the leg
  exchange E during a left-foot stance); torque = feed-forward + kp (q_ref − q) and the
  damping kd (q̇_ref − q̇), the damping part integrated implicitly by MuJoCo (joint damping =
  kd, so the 0.05 ms step is stable);
* passive impacts: once the swing sole's lowest corner would reach the ground within
  `passive_lead`, the PD is off and only open-loop feed-forward acts (the ending half step's
  until the landing foot takes the force pulse, then the next half step's) for
  `impact_record_steps` steps after the touchdown; tracking then resumes from the simulated
  state, blending into the reference over `resume_blend`;
* touchdown: the swing foot's normal impulse over a step becomes positive at t ≥ T_s −
  touchdown_early; after T_s the final posture is held; falls stop the run.

Each step records what the rapier harness records (joint states, each foot's mean contact
wrench over the step from MuJoCo's contact forces, its contact points' normal impulses, the sole
poses and twists), as the dict `gaitlab.compare` takes; `replay` returns the records and
gaitlab's metrics on them.

Needs the `mujoco` package (`pip install ./python[mujoco]`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable, Optional

import numpy as np

import gaitlab

try:
    import mujoco as _mj
except ImportError as e:  # pragma: no cover - the optional extra
    raise ImportError("gaitlab.mujoco needs MuJoCo: pip install mujoco") from e

NJ = 12
RIGHT, LEFT = 0, 1
UP = np.array([0.0, 0.0, 1.0])


def _cross(a, b):
    """a × b for 3-vectors (numpy.cross costs ~20× more on tiny arrays)."""
    return np.array([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]])


def load_model(robot: "gaitlab.Robot", fixed_base: bool = False, friction: float = 0.7,
               timestep: float = 5e-5, solref=None, solimp=None, impratio=None) -> "_mj.MjModel":
    """The robot's MJCF (`robot.to_mjcf(...)`) compiled by MuJoCo; `solref`, `solimp`
    (MuJoCo's contact softness) and `impratio` (its friction-to-normal impedance ratio)
    override the export's contact settings when given."""
    m = _mj.MjModel.from_xml_string(robot.to_mjcf(fixed_base=fixed_base, friction=friction,
                                                  timestep=timestep))
    if solref is not None:
        m.geom_solref[:] = solref
    if solimp is not None:
        m.geom_solimp[:, :len(solimp)] = solimp
    if impratio is not None:
        m.opt.impratio = impratio
    return m


@dataclass
class MujocoReplay:
    """A MuJoCo replay: `records` (the dict `gaitlab.compare` takes), `metrics` (gaitlab's
    comparison of them with the model and the plan), `fell`, `fall_reason`, `seconds`."""

    records: dict
    metrics: dict
    fell: bool
    fall_reason: Optional[str]
    half_steps_completed: int
    seconds: float


class _Walk:
    def __init__(self, plan, half_steps, dt, friction, progress, contact=None):
        self.plan = plan
        self.robot = plan.robot
        s = gaitlab.harness_settings(plan, half_steps=half_steps, dt=dt, friction=friction)
        self.s = s
        self.dt = s["dt"]
        self.ts = plan.ts
        self.ts_steps = max(1, round(self.ts / self.dt))
        self.early = round(s["touchdown_early"] / self.dt)
        self.late = round(s["touchdown_late"] / self.dt)
        self.timeout = round(s["touchdown_timeout"] / self.dt)
        self.record_steps = s["impact_record_steps"]
        self.kp = np.asarray(s["kp"])
        self.kd = np.asarray(s["kd"])
        self.threshold = s["impact_settle_frac"] * s["weight"]
        self.progress = progress
        summ = self.robot.summary()
        self.signs = np.asarray(summ["exchange_signs"])
        ft = summ["foot"]
        hy, hz = 0.5 * ft["width"], 0.5 * ft["length"]
        cy, cz = ft["center"]
        self.corners = np.array([[0.0, cy - hy, cz - hz], [0.0, cy + hy, cz - hz],
                                 [0.0, cy + hy, cz + hz], [0.0, cy - hy, cz + hz]])
        # The reference at the ends of the steps of a half step: index kk-1 is t = kk·dt
        # (kk = ts_steps is T_s itself); index -1 … handled by `ref0`.
        times = np.arange(1, self.ts_steps + 1) * self.dt
        times[-1] = self.ts
        self.ref = plan.sample(times)
        self.ref0 = plan.sample(0.0)
        self.s_end = plan.sample(self.ts)
        tau_h, w_h, _ = self.robot.inverse_dynamics(self.s_end["q"], np.zeros(NJ), np.zeros(NJ))
        self.hold_tau, self.hold_w = tau_h, w_h
        self.dq_plus = np.asarray(s["dq_plus"])

        self.m = load_model(self.robot, friction=s["friction"], timestep=self.dt, **(contact or {}))
        self.d = _mj.MjData(self.m)
        m = self.m
        self.body = [_mj.mj_name2id(m, _mj.mjtObj.mjOBJ_BODY, summ["links"][k]["name"])
                     for k in range(13)]
        self.foot_body = [self.body[0], self.body[12]]
        self.sole_site = [_mj.mj_name2id(m, _mj.mjtObj.mjOBJ_SITE, n) for n in ("sole0", "sole13")]
        self.foot_geom = [_mj.mj_name2id(m, _mj.mjtObj.mjOBJ_GEOM, n)
                          for n in ("sole0_box", "sole13_box")]
        self.floor = _mj.mj_name2id(m, _mj.mjtObj.mjOBJ_GEOM, "floor")
        self.total_mass = float(np.sum(m.body_mass))
        self.inner = np.array(self.body[1:12])  # links 1..11: no foot
        self._f6 = np.zeros(6)
        # Start: right sole flat at the origin, q(0), q̇(0), the stance foot at rest.
        q0, dq0 = self.ref0["q"], self.ref0["dq"]
        self.d.qpos[7:] = q0
        self.d.qvel[6:] = dq0
        _mj.mj_forward(m, self.d)
        self.side = RIGHT
        self.phase = "walking"
        self.tail_left = 0
        self.tail_done = 0
        self.half = 0
        self.k = 0
        self.n = 0
        self.prev_swing = False
        self.control = "tracking"
        self.limp = None  # (landing, left, loaded, pre_tau)
        self.resume = None  # (t0, dq_, ddq_, dtau)
        self.half_steps = half_steps
        self.q_prev = self.d.qpos[7:].copy()
        self.dq_prev = self.d.qvel[6:].copy()
        self.stance_start = self.d.site_xpos[self.sole_site[RIGHT]].copy()
        pelvis = self.body[6]
        self.h0 = float(self.d.xpos[pelvis] @ UP)
        self.pelvis_axis = self.d.xmat[pelvis].reshape(3, 3).T @ UP
        self.cos_tilt = math.cos(math.radians(s["fall_tilt_deg"]))
        self.touchdowns = []
        est = half_steps * (self.ts_steps + self.late) + self.record_steps + 8
        self.rec = _Records(est)

    def relabel(self, side, v):
        return v if side == RIGHT else self.signs * v[::-1]

    def sample_at(self, i):
        """The reference at step end index i (t = (i+1)·dt)."""
        i = min(i, self.ts_steps - 1)
        r = self.ref
        return r["q"][i], r["dq"][i], r["tau"][i], r["wrench"][i]

    def targets(self):
        kk = self.k + 1
        if self.phase == "tail":
            t = (self.tail_done + 1) * self.dt
            q = self.s_end["q"] + self.dq_plus * t
            dq, tau, plan_w, holding = self.dq_plus, self.hold_tau, self.hold_w, True
        elif kk > self.ts_steps:
            q, dq, tau, plan_w, holding = self.s_end["q"], np.zeros(NJ), self.hold_tau, self.hold_w, True
        else:
            q, dq, tau, plan_w = self.sample_at(kk - 1)
            holding = False
        side = self.side
        passive = self.control != "tracking"
        if passive:
            if self.control == "limp" and not self.limp[2]:
                tau_ff = self.limp[3]
            elif self.control == "limp" and self.phase == "tail":
                tau_ff = self.relabel(1 - side, self.sample_at(self.tail_done)[2])
            else:
                tau_ff = self.relabel(side, tau)
            return self.q_prev.copy(), np.zeros(NJ), tau_ff, plan_w, holding, True
        if self.resume is not None and self.phase == "walking":
            t0, rq, rdq, rtau = self.resume
            t_end = self.ts if kk == self.ts_steps else kk * self.dt
            tau_c = self.s["resume_blend"] / 4.0
            dd = t_end - t0
            decay = math.exp(-dd / tau_c)
            a = rdq + rq / tau_c
            q = q + (rq + a * dd) * decay
            dq = dq + (rdq - a * dd / tau_c) * decay
            tau = tau + rtau * decay
        return (self.relabel(side, q), self.relabel(side, dq), self.relabel(side, tau), plan_w,
                holding, False)

    def advance(self, tg):
        q_ref, dq_ref, tau_ff, plan_w, holding, passive = tg
        m, d = self.m, self.d
        q, dq = d.qpos[7:], d.qvel[6:]
        if passive:
            m.dof_damping[6:] = 0.0
            applied = tau_ff
        else:
            m.dof_damping[6:] = self.kd
            applied = tau_ff + self.kp * (q_ref - q) + self.kd * dq_ref
        d.qfrc_applied[6:] = applied
        _mj.mj_step(m, d)
        self.k += 1
        self.n += 1
        feet = self.contacts()
        # Kinematics and velocities at the end of the step (the contact forces above are the
        # step's; these do not touch them).
        _mj.mj_kinematics(m, d)
        _mj.mj_comPos(m, d)
        _mj.mj_comVel(m, d)
        q_new, dq_new = d.qpos[7:].copy(), d.qvel[6:].copy()
        tau = applied - (0.0 if passive else self.kd * dq_new)
        soles = [(d.site_xmat[i].reshape(3, 3).copy(), d.site_xpos[i].copy()) for i in self.sole_site]
        twists = []
        res = np.zeros(6)
        for b in self.foot_body:
            _mj.mj_objectVelocity(m, d, _mj.mjtObj.mjOBJ_BODY, b, res, 0)
            twists.append((res[3:].copy(), res[:3].copy()))
        _mj.mj_subtreeVel(m, d)
        root = self.body[0]
        momentum = self.total_mass * d.subtree_linvel[root]
        com = d.subtree_com[root].copy()
        st_rot, st_pos = soles[self.side]
        normal = st_rot[:, 0] if self.side == RIGHT else -st_rot[:, 0]
        dd = st_pos - self.stance_start
        tang = dd - UP * (dd @ UP)
        slip = float(np.linalg.norm(tang))
        tilt = math.acos(max(-1.0, min(1.0, float(normal @ UP))))
        r = dict(t=self.n * self.dt, half_step=self.half, t_half=self.k * self.dt, stance=self.side,
                 holding=holding, passive=passive, q=q_new, dq=dq_new, tau=tau, tau_ff=tau_ff,
                 q_ref=q_ref, dq_ref=dq_ref, plan_reaction=plan_w, feet=feet, soles=soles,
                 twists=twists, momentum=momentum, com=com, slip=slip, tilt=tilt)
        self.q_prev, self.dq_prev = q_new, dq_new
        return r

    def contacts(self):
        """Each foot's mean ground wrench over the step (about its sole origin, world axes),
        its normal impulse and impulse-weighted contact points, from MuJoCo's contacts."""
        m, d, dt = self.m, self.d, self.dt
        acc = [[np.zeros(3), np.zeros(3), 0.0, np.zeros(3), 0] for _ in range(2)]  # Σf, Σp×f, Σfn·dt, Σp·fn·dt, n
        f6 = self._f6
        for i in range(d.ncon):
            c = d.contact[i]
            g1, g2 = c.geom1, c.geom2
            if g1 != self.floor and g2 != self.floor:
                continue
            if g1 == self.foot_geom[0] or g1 == self.foot_geom[1]:
                foot, sign = self.foot_geom.index(g1), -1.0
            elif g2 == self.foot_geom[0] or g2 == self.foot_geom[1]:
                foot, sign = self.foot_geom.index(g2), 1.0
            else:
                continue
            _mj.mj_contactForce(m, d, i, f6)
            # mj_contactForce: the force geom1 exerts on geom2, in the contact frame (rows of
            # `frame`: normal, tangents).
            fw = sign * (f6[:3] @ c.frame.reshape(3, 3))
            p = c.pos
            a = acc[foot]
            a[0] += fw
            a[1] += _cross(p, fw)
            imp = f6[0] * dt
            a[2] += imp
            a[3] += p * imp
            if f6[0] > 0:
                a[4] += 1
        out = []
        for f in range(2):
            o = d.site_xpos[self.sole_site[f]].copy()
            sf, spf, imp, pimp, n = acc[f]
            # Σ (p − o) × f = Σ p × f − o × Σ f
            out.append([sf, spf - _cross(o, sf), o, imp, pimp, n])
        return out

    def landing_within(self, lead):
        side = 1 - self.side
        rot, pos = (self.d.site_xmat[self.sole_site[side]].reshape(3, 3),
                    self.d.site_xpos[self.sole_site[side]])
        b = self.foot_body[side]
        res = np.zeros(6)
        _mj.mj_objectVelocity(self.m, self.d, _mj.mjtObj.mjOBJ_BODY, b, res, 0)
        w, v = res[:3], res[3:]
        com = self.d.xipos[b]
        for c in self.corners:
            p = pos + rot @ c
            vp = v + _cross(w, p - com)
            if p @ UP + min(vp @ UP, 0.0) * lead <= 0.0:
                return True
        return False

    def fall(self, t):
        d, s = self.d, self.s
        pelvis = self.body[6]
        h = float(d.xpos[pelvis] @ UP)
        if h < s["fall_height_frac"] * self.h0:
            return f"pelvis at {h * 1e3:.1f} mm, below {s['fall_height_frac'] * 100:.0f}% of its initial {self.h0 * 1e3:.1f} mm"
        c = float((d.xmat[pelvis].reshape(3, 3) @ self.pelvis_axis) @ UP)
        if c < self.cos_tilt:
            return f"pelvis tilted {math.degrees(math.acos(max(-1, min(1, c)))):.1f}°"
        low = np.minimum(d.xpos[self.inner, 2], d.xipos[self.inner, 2])
        k = int(np.argmin(low))
        if low[k] < s["fall_clearance"]:
            return f"link {k + 1} touched the ground ({low[k] * 1e3:.1f} mm)"
        return None

    def update_control(self, r):
        up_force = lambda f: float(r["feet"][f][0] @ UP)  # noqa: E731
        if self.control == "limp":
            landing, left, loaded, pre_tau = self.limp
            if left > 1:
                self.limp = (landing, left - 1, loaded or up_force(landing) >= self.threshold, pre_tau)
            else:
                self.control = "tracking"
                self.limp = None
                if self.phase == "walking":
                    self.resume = self.resume_from(r)
        elif (self.control == "tracking" and self.s["passive_impacts"] and self.phase == "walking"
              and self.k + self.early >= self.ts_steps and not r["feet"][1 - self.side][3] > 0
              and self.landing_within(self.s["passive_lead"])):
            self.control = "approach"

    def resume_from(self, r):
        i = min(self.k, self.ts_steps) - 1
        if i < 0:
            sq, sdq, stau = self.ref0["q"], self.ref0["dq"], self.ref0["tau"]
        else:
            sq, sdq, stau, _ = self.sample_at(i)
        q = self.relabel(self.side, r["q"])
        dq = self.relabel(self.side, r["dq"])
        tau = self.relabel(self.side, r["tau_ff"])
        return (r["t_half"], q - sq, dq - sdq, tau - stau)

    def is_touchdown(self, r):
        touching = r["feet"][1 - self.side][3] > 0
        in_window = self.k + self.early >= self.ts_steps
        rising = touching and not self.prev_swing
        double = touching and self.prev_swing and self.k >= self.ts_steps
        if in_window and (rising or double):
            self.touchdowns.append((self.half, self.rec.n - 1, r["t_half"],
                                    self.k > self.ts_steps + self.late, double))
            return True
        self.prev_swing = touching
        return False

    def touchdown(self, r):
        if self.s["passive_impacts"]:
            landing = 1 - self.side
            force = float(r["feet"][landing][0] @ UP)
            self.control = "limp"
            self.limp = (landing, self.record_steps, force >= self.threshold, r["tau_ff"])
        self.resume = None
        if self.half + 1 == self.half_steps:
            self.phase = "tail"
            self.tail_left, self.tail_done = self.record_steps, 0
            return
        self.half += 1
        self.side = 1 - self.side
        self.k = 0
        self.stance_start = self.d.site_xpos[self.sole_site[self.side]].copy()
        self.prev_swing = r["feet"][1 - self.side][3] > 0

    def after(self, r):
        reason = self.fall(r["t"])
        if reason is not None:
            return True, f"{reason} at t = {r['t']:.4f} s (half step {self.half})"
        self.update_control(r)
        if self.phase == "tail":
            if self.tail_left == 1 or (self.s["passive_impacts"] and self.control == "tracking"):
                return True, None
            self.tail_left -= 1
            self.tail_done += 1
            return False, None
        if self.is_touchdown(r):
            self.touchdown(r)
            return False, None
        if self.k > self.ts_steps + self.timeout:
            return True, f"no touchdown of the swing foot by T_s + {self.s['touchdown_timeout']:.3f} s (half step {self.half})"
        return False, None

    def run(self):
        every = max(1, round(0.01 / self.dt))
        while True:
            tg = self.targets()
            r = self.advance(tg)
            if not (np.all(np.isfinite(r["q"])) and np.all(np.isfinite(r["dq"]))):
                return f"non-finite state at t = {r['t']:.4f} s"
            self.rec.push(r)
            if self.n % every == 0:
                if self.progress is not None:
                    self.progress(self.half, r["t_half"])
            stop, reason = self.after(r)
            if stop:
                return reason


class _Records:
    """Preallocated arrays of the records (grown when needed)."""

    SHAPES = dict(t=(), half_step=(), t_half=(), stance=(), holding=(), passive=(), q=(NJ,),
                  dq=(NJ,), tau=(NJ,), tau_ff=(NJ,), q_ref=(NJ,), dq_ref=(NJ,), plan_reaction=(6,),
                  foot_force=(2, 3), foot_moment=(2, 3), foot_point=(2, 3), normal_impulse=(2,),
                  normal_moment=(2, 3), active_points=(2,), sole_rot=(2, 3, 3), sole_pos=(2, 3),
                  foot_vel=(2, 3), foot_omega=(2, 3), momentum=(3,), com=(3,), stance_slip=(),
                  stance_tilt=())

    def __init__(self, n):
        self.cap = max(16, n)
        self.a = {k: np.zeros((self.cap,) + s) for k, s in self.SHAPES.items()}
        self.n = 0

    def push(self, r):
        if self.n == self.cap:
            self.cap *= 2
            self.a = {k: np.concatenate([v, np.zeros_like(v)]) for k, v in self.a.items()}
        a, i = self.a, self.n
        for k in ("t", "half_step", "t_half", "stance", "holding", "passive", "q", "dq", "tau",
                  "tau_ff", "q_ref", "dq_ref", "plan_reaction", "momentum", "com"):
            a[k][i] = r[k]
        a["stance_slip"][i] = r["slip"]
        a["stance_tilt"][i] = r["tilt"]
        for f in range(2):
            force, moment, point, imp, nmom, act = r["feet"][f]
            a["foot_force"][i, f] = force
            a["foot_moment"][i, f] = moment
            a["foot_point"][i, f] = point
            a["normal_impulse"][i, f] = imp
            a["normal_moment"][i, f] = nmom
            a["active_points"][i, f] = act
            a["sole_rot"][i, f] = r["soles"][f][0]
            a["sole_pos"][i, f] = r["soles"][f][1]
            a["foot_vel"][i, f] = r["twists"][f][0]
            a["foot_omega"][i, f] = r["twists"][f][1]
        self.n += 1

    def done(self, dt, touchdowns, gravity):
        out = {k: np.ascontiguousarray(v[: self.n]) for k, v in self.a.items()}
        out["dt"] = dt
        out["gravity"] = np.array(gravity, dtype=float)
        td = np.array(touchdowns, dtype=float).reshape(-1, 5)
        out["touchdowns"] = {k: np.ascontiguousarray(td[:, j]) for j, k in enumerate(
            ("half_step", "record", "t_half", "late", "double_support"))}
        return out


def replay(plan: "gaitlab.Plan", half_steps: int = 10, dt: float = 5e-5,
           friction: Optional[float] = None,
           progress: Optional[Callable[[int, float], None]] = None,
           contact: Optional[dict] = None) -> MujocoReplay:
    """Replays `plan` in MuJoCo for `half_steps` half steps at time step `dt` (s) with the
    harness's controller and passive impact windows, and judges the records with
    `gaitlab.compare` (gaitlab's comparison, the one rapier's replay goes through).
    progress(half_step, t_half) every 10 ms of simulated time. `contact`: `load_model`'s
    solref / solimp / impratio overrides."""
    import time

    t0 = time.perf_counter()
    w = _Walk(plan, half_steps, dt, friction, progress, contact)
    reason = w.run()
    records = w.rec.done(w.dt, w.touchdowns, w.m.opt.gravity)
    metrics = gaitlab.compare(plan, records, half_steps=half_steps)
    return MujocoReplay(records=records, metrics=metrics, fell=reason is not None,
                        fall_reason=reason, half_steps_completed=len(w.touchdowns),
                        seconds=time.perf_counter() - t0)


#: The metrics the three-way table shows by default: the plan and the model against each
#: simulator, impacts, and how the controller behaved.
THREE_WAY_METRICS = (
    "half_steps_completed",
    "plan_normal_force_rms_frac_weight",
    "normal_force_rms_frac_weight",
    "mb_normal_force_rms_frac_weight",
    "mb_momentum_force_rms_frac_weight",
    "tangential_force_rms_frac_weight",
    "plan_cop_rms_mm",
    "cop_rms_mm",
    "mb_cop_rms_mm",
    "mb_torque_rms_nm",
    "impact_velocity_jump_rel_err",
    "impact_impulse_rel_err",
    "plan_impact_velocity_jump_rel_err",
    "tracking_rms_rad",
    "stance_slip_max_mm",
    "stance_tilt_max_deg",
)


def validate(paths, out=None, progress=None, dt: float = 5e-5) -> list:
    """Validation scenarios in rapier and in MuJoCo: `gaitlab.validate(paths, out)` (rapier, the
    scenario's own settings, verdicts and report), and each scenario's plan
    (`gaitlab.Plan.for_scenario`) replayed in MuJoCo at `dt` for the scenario's half steps and
    judged by the same comparison (`gaitlab.compare`). Each result dict gains `engines`:
    {"rapier": metrics, "mujoco": metrics} and `mujoco_fell`. `three_way_table(result)` renders
    one as Markdown. A scenario that could not run keeps its `error` and gets no `engines`."""
    results = gaitlab._gaitlab.validate(list(paths), out, progress)
    for path, res in zip(paths, results):
        if "error" in res:
            continue
        plan = gaitlab.Plan.for_scenario(path)
        mj = replay(plan, half_steps=res["half_steps"], dt=dt)
        res["engines"] = {"rapier": res["metrics"], "mujoco": mj.metrics}
        res["mujoco_fell"] = mj.fell
        res["mujoco_dt"] = dt
    return results


def three_way_table(result: dict, metrics=THREE_WAY_METRICS, agree: float = 2.0) -> str:
    """One scenario of `validate(...)` as a Markdown table: per metric, the model's (or the
    plan's) error in rapier and in MuJoCo, how far the two simulators differ, and what that
    says. An error both simulators show, larger than `agree` × their difference, is the model's
    (or the plan's) own; an error within that spread is the simulators' floor. Names, units and
    labels come from `gaitlab.metric_table()`."""
    info = {m["name"]: m for m in gaitlab._gaitlab.metric_table()}
    r, m = result["engines"]["rapier"], result["engines"]["mujoco"]
    lines = [
        f"| metric ({result['name']}) | unit | rapier (dt {result['dt'] * 1e3:g} ms) "
        f"| MuJoCo (dt {result['mujoco_dt'] * 1e3:g} ms) | simulators differ by | reading |",
        "|---|---|---|---|---|---|",
    ]
    for key in metrics:
        a, b = r.get(key), m.get(key)
        facts = info[key]
        cell = lambda v: "—" if v is None else f"{v:.3g}"  # noqa: E731
        if a is None or b is None:
            spread, reading = None, "not measured by both"
        elif facts["worse"] == "lower":
            spread, reading = abs(a - b), "a count"
        elif facts["group"] == "behaviour":
            spread, reading = abs(a - b), "how the walk went (not a model error)"
        else:
            spread = abs(a - b)
            what = "the plan's" if facts["group"] == "plan" else "the model's"
            if min(a, b) > agree * spread:
                reading = f"{what} error: both simulators see it"
            else:
                reading = "within the simulators' spread (their floor)"
        lines.append(f"| {facts['label']} | {facts['unit']} | {cell(a)} | {cell(b)} | {cell(spread)} | {reading} |")
    return "\n".join(lines) + "\n"
