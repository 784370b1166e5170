"""Inverse kinematics on the simulated Panda with MuJoCo's site Jacobian (damped least squares).

The experts plan in end-effector space and the env is driven in joint space (as on the real
robot, whose teleoperation produced joint-position targets): every waypoint is turned into 7
joint targets here, on a scratch ``MjData`` so the simulation itself is never touched.
"""

from __future__ import annotations

import mujoco
import numpy as np

from .robot import ARM_JOINTS, EE_SITE, HOME_QPOS


def top_down_quat(yaw: float, pitch: float = 0.0) -> np.ndarray:
    """Gripper pointing down (site z = world -z), finger-closing axis (site y) at ``yaw``.

    ``pitch`` tilts the fingers forward (about the site's y axis), in radians.
    """
    c, s = np.cos(yaw), np.sin(yaw)
    x = np.array([c, s, 0.0])
    z = np.array([0.0, 0.0, -1.0])
    if pitch:
        x, z = np.cos(pitch) * x + np.sin(pitch) * np.array([0, 0, 1.0]), \
               np.cos(pitch) * z + np.sin(pitch) * np.array([c, s, 0.0])
    y = np.cross(z, x)
    mat = np.stack([x, y, z], axis=1)
    quat = np.zeros(4)
    mujoco.mju_mat2Quat(quat, mat.flatten())
    return quat


class ArmIK:
    """Damped-least-squares IK for the 7 arm joints, with a pull towards a rest posture.

    While tracking (a warm start one control step away) the pull, in the task's null space, moves
    the joints at most ``null_step`` radians per solve: over many control steps it keeps the arm
    off its joint limits, but it can never drag a converged solution across a wrist singularity
    onto another branch in one step, which would swing the hand through the scene (without the
    cap, picking the bowl from the oven failed 44%). A fresh solve (``null_step=inf``, and the
    restart from the rest posture) keeps the full pull, so it lands near the rest posture.
    """

    def __init__(self, model: mujoco.MjModel, damping: float = 1e-2, rest=HOME_QPOS, null_step: float = 0.05):
        self.model = model
        self.data = mujoco.MjData(model)
        self.site = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, EE_SITE)
        jids = [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, j) for j in ARM_JOINTS]
        self.qadr = np.array([model.jnt_qposadr[j] for j in jids])
        self.dadr = np.array([model.jnt_dofadr[j] for j in jids])
        self.lo = model.jnt_range[jids, 0] + 1e-3
        self.hi = model.jnt_range[jids, 1] - 1e-3
        self.damping = damping
        self.rest = np.asarray(rest, float)
        if null_step < 0:
            raise ValueError(f"null_step must be >= 0 (radians per solve), got {null_step}")
        self.null_step = float(null_step)
        self._jacp = np.zeros((3, model.nv))
        self._jacr = np.zeros((3, model.nv))

    def fk(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """End-effector position (3,) and quaternion (4,) for arm joints ``q``."""
        self.data.qpos[self.qadr] = q
        mujoco.mj_kinematics(self.model, self.data)
        quat = np.zeros(4)
        mujoco.mju_mat2Quat(quat, self.data.site_xmat[self.site])
        return self.data.site_xpos[self.site].copy(), quat

    def solve(self, pos, quat, q0, iters: int = 60, tol: float = 5e-4, rot_weight: float = 0.5,
              null_gain: float = 0.3, null_step: float | None = None) -> tuple[np.ndarray, float]:
        """Joint angles reaching ``pos``/``quat`` starting from ``q0``; returns (q, position error).

        ``null_step``: the most the rest pull may move the joints in this solve (None: the
        tracking cap given at construction; ``float("inf")``: uncapped, for a fresh solve).
        If the warm start gets stuck (far targets, joint limits) it first lets the orientation
        give way on the same branch, then retries from the rest posture and keeps the better
        solution.
        """
        cap = self.null_step if null_step is None else float(null_step)
        q, err = self._solve(pos, quat, q0, iters, tol, rot_weight, null_gain, cap)
        # Only a clear failure (1 cm) justifies a restart: a restart may land on another branch,
        # and a jump between branches swings the arm through the scene. First give way on the
        # orientation on this branch (at a joint limit, a few degrees off beats a swing).
        if err > 0.01:
            q1, err1 = self._solve(pos, quat, q0, 2 * iters, tol, 0.1 * rot_weight, null_gain, cap)
            if err1 <= 0.01:
                return q1, err1
            q2, err2 = self._solve(pos, quat, self.rest, 4 * iters, tol, rot_weight, null_gain, np.inf)
            if err2 < err:
                return q2, err2
        return q, err

    def _solve(self, pos, quat, q0, iters, tol, rot_weight, null_gain, null_step):
        q = np.clip(np.asarray(q0, float).copy(), self.lo, self.hi)
        target_quat = np.asarray(quat, float)
        err = np.zeros(6)
        null_left = null_step
        for _ in range(iters):
            self.data.qpos[self.qadr] = q
            mujoco.mj_kinematics(self.model, self.data)
            mujoco.mj_comPos(self.model, self.data)
            cur_quat = np.zeros(4)
            mujoco.mju_mat2Quat(cur_quat, self.data.site_xmat[self.site])
            err[:3] = pos - self.data.site_xpos[self.site]
            # mju_subQuat gives the rotation in the current site frame; the Jacobian is in world.
            local = np.zeros(3)
            mujoco.mju_subQuat(local, target_quat, cur_quat)
            err[3:] = rot_weight * (self.data.site_xmat[self.site].reshape(3, 3) @ local)
            if np.linalg.norm(err[:3]) < tol and np.linalg.norm(err[3:]) < 4 * tol:
                break
            mujoco.mj_jacSite(self.model, self.data, self._jacp, self._jacr, self.site)
            jac = np.vstack([self._jacp[:, self.dadr], rot_weight * self._jacr[:, self.dadr]])
            jjt = jac @ jac.T + self.damping ** 2 * np.eye(6)
            dq = jac.T @ np.linalg.solve(jjt, err)
            # Null-space pull to the rest posture, at most null_step per solve (class docstring).
            pinv = jac.T @ np.linalg.inv(jjt)
            pull = (np.eye(7) - pinv @ jac) @ (null_gain * (self.rest - q))
            size = float(np.linalg.norm(pull))
            if size > null_left:
                pull *= null_left / size
            null_left -= min(size, null_left)
            dq += pull
            step = np.linalg.norm(dq)
            if step > 0.3:
                dq *= 0.3 / step
            q = np.clip(q + dq, self.lo, self.hi)
        pos_err = float(np.linalg.norm(pos - self.fk(q)[0]))
        return q, pos_err
