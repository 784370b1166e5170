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
    """Damped-least-squares IK for the 7 arm joints, with a pull towards a rest posture."""

    def __init__(self, model: mujoco.MjModel, damping: float = 1e-2, rest=HOME_QPOS):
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
        self._jacp = np.zeros((3, model.nv))
        self._jacr = np.zeros((3, model.nv))

    def fk(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """End-effector position (3,) and quaternion (4,) for arm joints ``q``."""
        self.data.qpos[self.qadr] = q
        mujoco.mj_kinematics(self.model, self.data)
        quat = np.zeros(4)
        mujoco.mju_mat2Quat(quat, self.data.site_xmat[self.site])
        return self.data.site_xpos[self.site].copy(), quat

    def solve(self, pos, quat, q0, iters: int = 60, tol: float = 5e-4,
              rot_weight: float = 0.5, null_gain: float = 0.3) -> tuple[np.ndarray, float]:
        """Joint angles reaching ``pos``/``quat`` starting from ``q0``; returns (q, position error).

        If the warm start gets stuck (far targets, near-singular seeds) it retries from the rest
        posture and keeps the better solution.
        """
        q, err = self._solve(pos, quat, q0, iters, tol, rot_weight, null_gain)
        # Only a clear failure (1 cm) justifies a restart: a restart may land on another branch,
        # and a jump between branches swings the arm through the scene.
        if err > 0.01:
            q2, err2 = self._solve(pos, quat, self.rest, 4 * iters, tol, rot_weight, null_gain)
            if err2 < err:
                return q2, err2
        return q, err

    def _solve(self, pos, quat, q0, iters, tol, rot_weight, null_gain):
        q = np.clip(np.asarray(q0, float).copy(), self.lo, self.hi)
        target_quat = np.asarray(quat, float)
        err = np.zeros(6)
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
            # Null-space pull to the rest posture keeps solutions smooth and away from limits.
            pinv = jac.T @ np.linalg.inv(jjt)
            dq += (np.eye(7) - pinv @ jac) @ (null_gain * (self.rest - q))
            step = np.linalg.norm(dq)
            if step > 0.3:
                dq *= 0.3 / step
            q = np.clip(q + dq, self.lo, self.hi)
        pos_err = float(np.linalg.norm(pos - self.fk(q)[0]))
        return q, pos_err
