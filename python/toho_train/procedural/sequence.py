"""One procedural sequence: the approach (walk to the table, reach, grasp: frames 0..T-1) and
the manipulation (the task: frames T-1..2T-2, sharing the touch frame), 2T-1 frames in all.

The person starts at the origin facing +z in the STAND pose; the object stands on a table
ahead. Walking is four steps (right, left, right, left) whose footprints lie on the pelvis path,
the legs solved by IK so planted feet do not slide; the right arm reaches by IK to a side grasp
(palm toward the object, thumb up); in the manipulation the wrist follows the task's object path
and the object is then placed rigidly in the hand actually reached, so it never drifts."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import limbs, poses
from .rig import PosedBody
from .skeleton import (HEAD, L_ANKLE, L_SHOULDER, L_WRIST, NECK, PELVIS, R_ANKLE, R_SHOULDER, R_WRIST, SPINE1,
                       SPINE2, SPINE3, axis_angle, min_jerk, normalize, rot_x, rot_y, slerp, smoothstep)
from .tasks import UP, final_object_pose

WALK_END = 0.62     # approach τ at which the feet are set at the table
REACH_START = 0.42  # approach τ at which the right arm starts to reach
GRASP_START = 0.82  # approach τ at which the fingers start to close


@dataclass
class Scene:
    betas: np.ndarray
    task: str
    object_points: np.ndarray   # object-local [N, 3]
    table_height: float
    object_distance: float
    object_bearing: float       # radians from +z toward +x
    object_yaw: float
    side: float                 # how far right of the pelvis the object ends up
    front: float                # how far in front of the pelvis
    grasp_turn: float           # how much the grasp comes from the side (0 behind, 1 side)


def heading_frame(psi):
    psi = np.asarray(psi, dtype=np.float64)
    f = np.stack([np.sin(psi), np.zeros_like(psi), np.cos(psi)], -1)
    left = np.stack([np.cos(psi), np.zeros_like(psi), -np.sin(psi)], -1)
    return f, left


def right_hand_rotation(g: np.ndarray) -> np.ndarray:
    """Global rotation of a right hand whose palm faces `g` with the thumb up: in the rest pose
    the fingers point -x, the palm faces -y and the thumb +z."""
    fingers = np.cross(g, UP)
    return np.stack([-fingers, -g, np.broadcast_to(UP, g.shape)], -1)


def left_hand_rotation(g: np.ndarray) -> np.ndarray:
    """Left hand, palm toward `g`, thumb up (rest: fingers +x, palm -y, thumb +z)."""
    fingers = np.cross(UP, g)
    return np.stack([fingers, -g, np.broadcast_to(UP, g.shape)], -1)


def look_at(local, P, G, target, weight=1.0):
    """Turns neck and head (40 / 60 %) toward world `target` [F, 3], by `weight` [F] of the way;
    P, G from fk up to SPINE3."""
    d = np.einsum("fji,fj->fi", G[:, SPINE3], target - P[:, SPINE3])  # into spine3's frame
    yaw = np.clip(np.arctan2(d[:, 0], d[:, 2]), -1.0, 1.0) * weight
    pitch = np.clip(np.arctan2(-(d[:, 1] - 0.25), np.hypot(d[:, 0], d[:, 2])), -0.5, 0.6) * weight
    local[:, NECK] = rot_y(0.4 * yaw) @ rot_x(0.4 * pitch)
    local[:, HEAD] = rot_y(0.6 * yaw) @ rot_x(0.6 * pitch)


def lean_spine(local, lean):
    """Bends the three spine joints forward by `lean` [F] radians in all."""
    for j in (SPINE1, SPINE2, SPINE3):
        local[:, j] = rot_x(lean / 3.0)


class SequenceBuilder:
    def __init__(self, body: PosedBody, scene: Scene, frames: int, rng: np.random.Generator):
        self.body, self.scene, self.T, self.rng = body, scene, frames, rng
        self.skel = body.skeleton
        self.stand = poses.stand()
        self.ground_y = body.sole_transl_y(self.stand)  # transl y standing
        P, _ = self.skel.fk(self.stand[None], np.zeros((1, 3)))
        self.stand_joints = P[0]  # pelvis-relative, facing +z
        self.arm_reach = limbs.chain_reach(self.skel, limbs.RIGHT_ARM)

    # --- the scene ----------------------------------------------------------------------------
    def place_object(self):
        s = self.scene
        pts = s.object_points
        lift = s.table_height - pts[:, 1].min()
        O = np.array([s.object_distance * np.sin(s.object_bearing), lift, s.object_distance * np.cos(s.object_bearing)])
        R0 = rot_y(s.object_yaw)
        return O, R0

    def pose_at_table(self, O, R0, front):
        """Where to stand, how far to lean and the grasp, for the object at (O, R0)."""
        s = self.scene
        psi = np.arctan2(O[0], O[2]) + 0.1 * (s.side - 0.2)
        f, left = heading_frame(psi)
        g = normalize((1.0 - s.grasp_turn) * f + s.grasp_turn * left)
        world_pts = self.scene.object_points @ R0.T + O
        near = np.abs(world_pts[:, 1] - O[1]) < 0.03
        radius = float(np.max((world_pts[near] - O) @ -g)) if near.any() else 0.04
        palm = O - g * (radius + 0.012)
        R_hand = right_hand_rotation(g)
        palm_offset = self.body.shaped([self.body.arrays.markers[0]])[0] - self.skel.rest[R_WRIST]
        wrist = palm - R_hand @ palm_offset
        best = None
        for lean in np.linspace(0.0, 0.8, 9):  # lean before stepping closer: a table is in the way
            for step_in in np.arange(0.0, 0.17, 0.04):
                ground = O - (front - step_in) * f + s.side * left  # the object is to the right
                ground[1] = 0.0
                local = self.stand[None].copy()
                local[:, PELVIS] = rot_y(psi)[None]
                lean_spine(local, np.array([lean]))
                transl = np.array([[ground[0], self.ground_y, ground[2]]]) - self.skel.rest[PELVIS] * [1, 0, 1]
                P, _ = self.skel.fk(local, transl, upto=R_SHOULDER + 1)
                gap = np.linalg.norm(wrist - P[0, R_SHOULDER]) - 0.97 * self.arm_reach
                plan = dict(psi=psi, ground=ground, lean=lean, wrist=wrist, R_hand=R_hand, radius=radius, gap=gap)
                if gap < 0:
                    return plan
                if best is None or gap < best["gap"]:
                    best = plan
        return best

    # --- the approach -------------------------------------------------------------------------
    def approach(self, O, R0, plan):
        T = self.T
        tau = np.linspace(0.0, 1.0, T)
        u = np.clip(tau / WALK_END, 0.0, 1.0)
        progress = min_jerk(u)
        psi_end = plan["psi"]
        psi = psi_end * smoothstep(u)
        start = np.zeros(3)
        end = plan["ground"]
        ground = start + progress[:, None] * (end - start)
        f, left = heading_frame(psi)

        # Footprints: right lands at u = 0.25 and 0.75, left at 0.5 and 1, each where the pelvis
        # will be a half step later (the last ones beside the final stance).
        def stance(ankle, at_progress, at_psi):
            rel = self.stand_joints[ankle] - self.stand_joints[PELVIS]
            p = start + at_progress * (end - start)
            return p + rot_y(at_psi) @ np.array([rel[0], 0.0, rel[2]]) + [0, self.ground_y + rel[1] + self.stand_joints[PELVIS][1], 0]

        def prog(x):
            return float(min_jerk(np.clip(x, 0, 1)))

        def yaw(x):
            return float(psi_end * smoothstep(np.clip(x, 0, 1)))

        steps = {R_ANKLE: [(0.0, 0.25, 0.0, 0.375), (0.5, 0.75, 0.375, 1.0)],
                 L_ANKLE: [(0.25, 0.5, 0.0, 0.625), (0.75, 1.0, 0.625, 1.0)]}
        feet = {}
        for ankle, plan_steps in steps.items():
            pos = np.repeat(stance(ankle, 0.0, 0.0)[None], T, 0)
            rot = np.repeat(np.eye(3)[None], T, 0)
            for (u0, u1, p_from, p_to) in plan_steps:
                a = stance(ankle, prog(p_from), yaw(p_from))
                b = stance(ankle, prog(p_to), yaw(p_to))
                v = smoothstep((u - u0) / (u1 - u0))
                moving = u >= u0
                lift_h = 0.06 * np.sin(np.pi * v) * (np.linalg.norm(b - a) > 0.02)
                pos[moving] = (a + v[:, None] * (b - a) + lift_h[:, None] * UP)[moving]
                rot[moving] = rot_y(yaw(p_from) + v * (yaw(p_to) - yaw(p_from)))[moving]
            feet[ankle] = (pos, rot)

        local = np.repeat(self.stand[None], T, 0)
        lean_final = plan["lean"]
        reach = smoothstep((tau - REACH_START) / (1.0 - REACH_START))
        lean = lean_final * reach + 0.04 * np.sin(np.pi * u) * (u < 1)
        local[:, PELVIS] = rot_y(psi)
        lean_spine(local, lean)
        # Pelvis height: as high as the legs allow over both feet (a natural bob).
        leg = limbs.chain_reach(self.skel, limbs.LEFT_LEG)
        hip_off = self.stand_joints[PELVIS] - self.stand_joints[[1, 2]]  # pelvis above each hip
        height = np.full(T, self.ground_y)
        for ankle, hip in ((L_ANKLE, 0), (R_ANKLE, 1)):
            hip_xz = ground + np.einsum("fij,j->fi", rot_y(psi), -hip_off[hip] * [1, 0, 1])
            horiz = np.linalg.norm((feet[ankle][0] - hip_xz) * [1, 0, 1], axis=-1)
            ankle_y = feet[ankle][0][:, 1]
            hip_y = ankle_y + np.sqrt(np.maximum((0.985 * leg) ** 2 - horiz ** 2, 0.01))
            height = np.minimum(height, hip_y + hip_off[hip][1] - self.stand_joints[PELVIS][1])
        transl = np.stack([ground[:, 0], height, ground[:, 2]], -1) - self.skel.rest[PELVIS] * [1, 0, 1]

        for ankle, chain in ((L_ANKLE, limbs.LEFT_LEG), (R_ANKLE, limbs.RIGHT_LEG)):
            limbs.solve_chain(self.skel, local, chain, feet[ankle][0] - transl, f, feet[ankle][1])

        # Arms swing against the legs; the right one then reaches for the grasp.
        swing = 0.22 * np.sin(2 * np.pi * 2 * u) * np.sin(np.pi * u)
        local[:, L_SHOULDER] = rot_x(swing) @ self.stand[L_SHOULDER]
        local[:, R_SHOULDER] = rot_x(-swing) @ self.stand[R_SHOULDER]
        P, G = self.skel.fk(local, transl)
        free_wrist, free_rot = P[:, R_WRIST], G[:, R_WRIST]
        # Interpolate in the moving body frame so the reach starts from the swinging hand.
        body_rot = rot_y(psi)
        rel_free = np.einsum("fji,fj->fi", body_rot, free_wrist - ground)
        rel_goal = np.einsum("fji,fj->fi", body_rot, plan["wrist"] - ground)
        rel = rel_free + reach[:, None] * (rel_goal - rel_free)
        wrist = ground + np.einsum("fij,fj->fi", body_rot, rel)
        R_hand = slerp(free_rot, np.broadcast_to(plan["R_hand"], free_rot.shape), reach)
        pole = normalize(-f * 0.5 - UP * 0.8 - left * 0.6)
        # IK only once the reach has begun, faded in over the first frames: the swinging arm
        # and the IK arm hold the hand alike but turn the elbow differently.
        reaching = tau > REACH_START
        solved = local[reaching].copy()
        limbs.solve_chain(self.skel, solved, limbs.RIGHT_ARM, (wrist - transl)[reaching], pole[reaching], R_hand[reaching])
        fade = smoothstep((tau[reaching] - REACH_START) / 0.15)
        for j in limbs.RIGHT_ARM:
            solved[:, j] = slerp(local[reaching, j], solved[:, j], fade)
        local[reaching] = solved
        curl = 0.15 + (self.grasp_curl(plan) - 0.15) * smoothstep((tau - GRASP_START) / (1.0 - GRASP_START))
        local[:, 40:55] = poses.right_hand_curl(curl)
        P, G = self.skel.fk(local, transl, upto=SPINE3 + 1)
        look_at(local, P, G, np.broadcast_to(O, (T, 3)), smoothstep(tau / 0.3))  # frame 0 stays STAND
        return local, transl

    def grasp_curl(self, plan) -> float:
        return float(np.clip(0.95 - 6.0 * plan["radius"], 0.35, 0.8))

    # --- the manipulation ---------------------------------------------------------------------
    def manipulation(self, O, R0, plan, touch_local, touch_transl):
        T = self.T
        tau = np.linspace(0.0, 1.0, T)
        s = min_jerk(tau)
        psi = plan["psi"]
        f, left = heading_frame(psi)
        P_touch, G_touch = self.skel.fk(touch_local[None], touch_transl[None])
        shoulder_y = float(P_touch[0, R_SHOULDER, 1])
        head = P_touch[0, HEAD]
        t_final, R_final = final_object_pose(self.scene.task, plan["ground"], f, left, shoulder_y, head, R0, self.rng)
        # The wanted object path: up off the table first, then to the task's pose.
        path = O + s[:, None] * (t_final - O) + (0.06 * np.sin(np.pi * s))[:, None] * UP
        R_obj = slerp(np.broadcast_to(R0, (T, 3, 3)), np.broadcast_to(R_final, (T, 3, 3)), smoothstep(tau * 1.2 - 0.1))
        # The wrist keeps its grasp: wrist = object pose o (object at touch)^-1 o wrist at touch.
        W_rot0, W_pos0 = G_touch[0, R_WRIST], P_touch[0, R_WRIST]
        D = R_obj @ R0.T
        wrist_rot = D @ W_rot0
        wrist = path + np.einsum("fij,j->fi", D, W_pos0 - O)

        local = np.repeat(touch_local[None], T, 0)
        transl = np.repeat(touch_transl[None], T, 0)
        lean = plan["lean"] * (1 - s)
        lean_spine(local, lean)
        pole = normalize(-f * 0.4 - UP * 0.8 - left * 0.7)
        limbs.solve_chain(self.skel, local, limbs.RIGHT_ARM, wrist - transl, np.broadcast_to(pole, (T, 3)), wrist_rot)
        if self.scene.task == "offhand":
            self.left_takes(local, transl, tau, path, R_obj, f, left)
        P, G = self.skel.fk(local, transl)
        look_at(local, P, G, path)
        # The object goes where the hand actually is (IK may fall a little short).
        P, G = self.skel.fk(local, transl)
        R_hold = G[:, R_WRIST] @ W_rot0.T
        obj_R = R_hold @ R0
        obj_t = P[:, R_WRIST] + np.einsum("fij,j->fi", R_hold, O - W_pos0)
        return local, transl, obj_R, obj_t

    def left_takes(self, local, transl, tau, path, R_obj, f, left):
        """Offhand: the left hand comes to the object's left side in the second half."""
        s = smoothstep((tau - 0.45) / 0.55)
        P, G = self.skel.fk(local, transl)
        g = normalize(0.4 * f - left)
        target = path - g * (0.05 + 0.012)
        right_palm = self.body.shaped([self.body.arrays.markers[0]])[0] - self.skel.rest[R_WRIST]
        palm_offset = right_palm * [-1, 1, 1]  # the body is left-right symmetric
        goal_rot = left_hand_rotation(np.broadcast_to(g, path.shape))
        goal = target - np.einsum("fij,j->fi", goal_rot, palm_offset)
        free, free_rot = P[:, L_WRIST], G[:, L_WRIST]
        wrist = free + s[:, None] * (goal - free)
        rot = slerp(free_rot, goal_rot, s)
        pole = normalize(-f * 0.5 - UP * 0.8 + left * 0.6)
        limbs.solve_chain(self.skel, local, limbs.LEFT_ARM, wrist - transl, np.broadcast_to(pole, wrist.shape), rot)

    def build(self):
        O, R0 = self.place_object()
        plan = self.pose_at_table(O, R0, self.scene.front)
        a_local, a_transl = self.approach(O, R0, plan)
        m_local, m_transl, obj_R, obj_t = self.manipulation(O, R0, plan, a_local[-1], a_transl[-1])
        local = np.concatenate([a_local, m_local[1:]])
        transl = np.concatenate([a_transl, m_transl[1:]])
        obj_R = np.concatenate([np.repeat(R0[None], self.T - 1, 0), obj_R])
        obj_t = np.concatenate([np.repeat(O[None], self.T - 1, 0), obj_t])
        return local, transl, obj_R, obj_t
