"""One procedural sequence: the approach (walk to the object, reach, grasp: frames 0..T-1) and
the manipulation (the task: frames T-1..2T-2, sharing the touch frame), 2T-1 frames in all.

The person starts at the origin in the STAND pose facing `start_yaw`; the object stands on a
support (the floor, a low table, a table, a counter or a shelf) anywhere around them. The walk
is a series of steps, as many as the distance and the turn need, whose footprints lie on the
pelvis path, the legs solved by IK so planted feet do not slide; turning on the spot, side steps
and stepping back come out of the same plan. The right hand reaches by IK to a grasp whose palm
faces the object (from the side at table height, from above for low objects); a big object is
held by both hands on its sides. Low objects are reached by leaning and crouching. In the
manipulation the pelvis rises back to standing with the feet planted, the wrists follow the
task's object path, and the object is placed rigidly in the right hand actually reached, so it
never drifts.

Every function of τ here is analytic, so the same scene can be built at any frame count (the
data set's frame rate): denser frames are the same motion sampled more finely."""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from . import limbs, poses
from .rig import PosedBody
from .skeleton import (HEAD, L_ANKLE, L_SHOULDER, L_WRIST, NECK, PELVIS, R_ANKLE, R_SHOULDER, R_WRIST, SPINE1,
                       SPINE2, SPINE3, min_jerk, normalize, rot_x, rot_y, slerp, smoothstep)
from .tasks import UP, final_object_pose

REACH_LEAD = 0.2    # the reach starts this much τ before the walk ends
GRASP_LAG = 0.2     # the fingers start to close this much τ after the walk ends
PALM_GAP = 0.012    # palm marker to the object's surface at the grasp
BIG_OBJECT_CLEARANCE = 0.2  # m from the pelvis to a two-hand object's near side, when the task is done
MAX_TURN_PER_STEP = 0.75  # rad
# How much nearer (or, leaning far down, farther) than `front` the stance may be; least first.
STEP_IN = (0.0, 0.06, -0.06, 0.12, -0.12, 0.18, -0.18, 0.24, -0.24, -0.30)


class Unreachable(Exception):
    """The scene's object cannot be grasped by this body (too high or too far from any stance):
    the data set draws another scene."""


@dataclass
class Scene:
    betas: np.ndarray
    task: str
    object_points: np.ndarray   # object-local [N, 3]
    support_height: float       # the object's lowest point above the floor
    object_distance: float      # horizontal, from the start pelvis
    object_bearing: float       # radians from the start facing toward +x (the left)
    object_yaw: float
    side: float                 # how far right of the pelvis a one-hand object ends up
    front: float                # how far in front of the pelvis
    grasp_turn: float           # how much a one-hand grasp comes from the side (0 behind, 1 side)
    two_hands: bool             # a big object: both hands on its sides
    walk_end: float             # approach τ at which the feet are set
    step_length: float          # pelvis advance per step (m)
    start_yaw: float            # the person's facing at the start (the whole scene turns with it)


def heading_frame(psi):
    psi = np.asarray(psi, dtype=np.float64)
    f = np.stack([np.sin(psi), np.zeros_like(psi), np.cos(psi)], -1)
    left = np.stack([np.cos(psi), np.zeros_like(psi), -np.sin(psi)], -1)
    return f, left


def thumb_up(g: np.ndarray) -> np.ndarray:
    """The thumb direction of a hand whose palm faces `g`: as near up as the palm allows."""
    return normalize(UP - np.sum(UP * g, -1, keepdims=True) * g)


def right_hand_rotation(g: np.ndarray) -> np.ndarray:
    """Global rotation of a right hand whose palm faces `g`, thumb as near up as it can be: in the
    rest pose the fingers point -x, the palm faces -y and the thumb +z."""
    thumb = thumb_up(g)
    fingers = np.cross(g, thumb)
    return np.stack([-fingers, -g, thumb], -1)


def left_hand_rotation(g: np.ndarray) -> np.ndarray:
    """Left hand, palm toward `g`, thumb up (rest: fingers +x, palm -y, thumb +z)."""
    thumb = thumb_up(g)
    fingers = np.cross(thumb, g)
    return np.stack([fingers, -g, thumb], -1)


def look_at(local, P, G, target, weight=1.0):
    """Turns neck and head (40 / 60 %) toward world `target` [F, 3], by `weight` [F] of the way;
    P, G from fk up to SPINE3."""
    d = np.einsum("fji,fj->fi", G[:, SPINE3], target - P[:, SPINE3])  # into spine3's frame
    yaw = np.clip(np.arctan2(d[:, 0], d[:, 2]), -1.0, 1.0) * weight
    pitch = np.clip(np.arctan2(-(d[:, 1] - 0.25), np.hypot(d[:, 0], d[:, 2])), -0.5, 0.8) * weight
    local[:, NECK] = rot_y(0.4 * yaw) @ rot_x(0.4 * pitch)
    local[:, HEAD] = rot_y(0.6 * yaw) @ rot_x(0.6 * pitch)


HIP_SHARE = 0.65  # of a forward bend, the part taken at the hips (the rest by the spine)


def bend(local, psi, lean):
    """Faces the pelvis `psi` [F] and bends the body forward by `lean` [F] radians in all: a hip
    hinge (the pelvis pitched; the legs are solved after this) and the three spine joints."""
    lean = np.asarray(lean, dtype=np.float64)
    local[:, PELVIS] = rot_y(psi) @ rot_x(HIP_SHARE * lean)
    for j in (SPINE1, SPINE2, SPINE3):
        local[:, j] = rot_x((1.0 - HIP_SHARE) * lean / 3.0)


def extent_along(points: np.ndarray, centre: np.ndarray, direction: np.ndarray, slab: float = 0.03) -> float:
    """How far the object's surface reaches from `centre` along `direction`, over the points
    within `slab` of that line (all points when none is)."""
    rel = points - centre
    along = rel @ direction
    off = np.linalg.norm(rel - along[:, None] * direction, axis=1)
    near = off < slab
    return float(along[near].max() if near.any() else along.max())


class SequenceBuilder:
    def __init__(self, body: PosedBody, scene: Scene, frames: int, rng: np.random.Generator):
        self.body, self.scene, self.T, self.rng = body, scene, frames, rng
        self.skel = body.skeleton
        self.stand = poses.stand()
        self.ground_y = body.sole_transl_y(self.stand)  # transl y standing
        P, _ = self.skel.fk(self.stand[None], np.zeros((1, 3)))
        self.stand_joints = P[0]  # pelvis-relative, facing +z
        self.arm_reach = limbs.chain_reach(self.skel, limbs.RIGHT_ARM)
        self.right_palm = self.body.shaped([self.body.arrays.markers[0]])[0] - self.skel.rest[R_WRIST]
        self.left_palm = self.right_palm * [-1, 1, 1]  # the body is left-right symmetric

    # --- the scene ----------------------------------------------------------------------------
    def place_object(self):
        s = self.scene
        lift = s.support_height - s.object_points[:, 1].min()  # a turn about y keeps the heights
        O = np.array([s.object_distance * np.sin(s.object_bearing), lift, s.object_distance * np.cos(s.object_bearing)])
        return O, rot_y(s.object_yaw)

    def grasp(self, world_pts, O, g, right: bool):
        """(wrist position, hand rotation) of a palm facing `g` on the object's surface."""
        palm = O - g * (extent_along(world_pts, O, -g) + PALM_GAP)
        R_hand = right_hand_rotation(g) if right else left_hand_rotation(g)
        return palm - R_hand @ (self.right_palm if right else self.left_palm), R_hand

    def pose_at_object(self, O, R0):
        """Where to stand, how far to lean and crouch, and the grasp(s), for the object at (O, R0)."""
        s = self.scene
        psi = math.atan2(O[0], O[2]) + (0.0 if s.two_hands else 0.1 * (s.side - 0.2))
        f, left = heading_frame(psi)
        world_pts = s.object_points @ R0.T + O
        hands = {}
        if s.two_hands:  # palms on the object's left and right sides, facing each other
            hands[R_WRIST] = self.grasp(world_pts, O, left, right=True)
            hands[L_WRIST] = self.grasp(world_pts, O, -left, right=False)
            side, front = 0.0, extent_along(world_pts, O, -f) + s.front - 0.08
        else:
            # From the side at chest height, more and more from above for lower objects.
            shoulder_y = self.stand_joints[R_SHOULDER][1] + self.ground_y  # standing, world
            pitch = float(np.clip((shoulder_y - 0.45 - O[1]) / 0.7, 0.0, 1.0))
            g_flat = normalize((1.0 - s.grasp_turn) * f + s.grasp_turn * left)
            g = normalize(g_flat * math.cos(pitch) - UP * math.sin(pitch))
            hands[R_WRIST] = self.grasp(world_pts, O, g, right=True)
            side = s.side
            front = max(s.front, extent_along(world_pts, O, -f) + 0.16)
        shoulders = {R_WRIST: R_SHOULDER, L_WRIST: L_SHOULDER}
        radius = extent_along(world_pts, O, left)  # how far the fingers must wrap (grasp_curl)
        best = None
        for crouch in (0.0, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6):  # lean, then crouch: the support is in the way
            for lean in np.linspace(0.0, 1.6, 9):
                for step_in in STEP_IN:
                    ground = O - (front - step_in) * f + side * left  # a one-hand object is to the right
                    ground[1] = 0.0
                    local = self.stand[None].copy()
                    bend(local, np.array([psi]), np.array([lean]))
                    transl = np.array([[ground[0], self.ground_y - crouch, ground[2]]]) - self.skel.rest[PELVIS] * [1, 0, 1]
                    P, _ = self.skel.fk(local, transl, upto=R_SHOULDER + 1)
                    gap = max(np.linalg.norm(wrist - P[0, shoulders[w]]) - 0.97 * self.arm_reach
                              for w, (wrist, _) in hands.items())
                    plan = dict(psi=psi, ground=ground, lean=lean, crouch=crouch, hands=hands, gap=gap, radius=radius)
                    if gap < 0:
                        return plan
                    if best is None or gap < best["gap"]:
                        best = plan
        if best["gap"] > 0.01:
            raise Unreachable(f"the object at {O.round(2)} is {best['gap']:.2f} m beyond the arm's reach")
        return best

    # --- the approach -------------------------------------------------------------------------
    def footsteps(self, end, psi_end):
        """[(foot, u0, u1, progress from, progress to)]: the steps of the walk, in u (the walk's
        own 0..1); each foot lands where the pelvis will be a half step later, the last ones
        beside the final stance."""
        s = self.scene
        distance = float(np.linalg.norm(end[[0, 2]]))
        n = max(2, math.ceil(distance / s.step_length), math.ceil(abs(psi_end) / MAX_TURN_PER_STEP))
        if psi_end > 0.3:      # turning left: the left foot leads
            first, second = L_ANKLE, R_ANKLE
        elif psi_end < -0.3:
            first, second = R_ANKLE, L_ANKLE
        else:
            first, second = (R_ANKLE, L_ANKLE) if self.rng.random() < 0.5 else (L_ANKLE, R_ANKLE)
        last = {first: 0.0, second: 0.0}
        steps = []
        for k in range(n):
            foot = first if k % 2 == 0 else second
            to = (k + 1.5) / n if k < n - 2 else 1.0
            steps.append((foot, k / n, (k + 1) / n, last[foot], to))
            last[foot] = to
        return steps

    def approach(self, O, R0, plan):
        T, s = self.T, self.scene
        tau = np.linspace(0.0, 1.0, T)
        u = np.clip(tau / s.walk_end, 0.0, 1.0)
        progress = min_jerk(u)
        psi_end = plan["psi"]
        psi = psi_end * smoothstep(u)
        start = np.zeros(3)
        end = plan["ground"]
        ground = start + progress[:, None] * (end - start)
        f, left = heading_frame(psi)

        def stance(ankle, at_progress, at_psi):
            rel = self.stand_joints[ankle] - self.stand_joints[PELVIS]
            p = start + at_progress * (end - start)
            return p + rot_y(at_psi) @ np.array([rel[0], 0.0, rel[2]]) + [0, self.ground_y + rel[1] + self.stand_joints[PELVIS][1], 0]

        def prog(x):
            return float(min_jerk(np.clip(x, 0, 1)))

        def yaw(x):
            return float(psi_end * smoothstep(np.clip(x, 0, 1)))

        feet = {ankle: (np.repeat(stance(ankle, 0.0, 0.0)[None], T, 0), np.repeat(np.eye(3)[None], T, 0))
                for ankle in (L_ANKLE, R_ANKLE)}
        for foot, u0, u1, p_from, p_to in self.footsteps(end, psi_end):
            pos, rot = feet[foot]
            a = stance(foot, prog(p_from), yaw(p_from))
            b = stance(foot, prog(p_to), yaw(p_to))
            v = smoothstep((u - u0) / (u1 - u0))
            moving = u >= u0
            lifts = np.linalg.norm(b - a) > 0.02 or abs(yaw(p_to) - yaw(p_from)) > 0.1
            lift_h = 0.06 * np.sin(np.pi * v) * lifts
            pos[moving] = (a + v[:, None] * (b - a) + lift_h[:, None] * UP)[moving]
            rot[moving] = rot_y(yaw(p_from) + v * (yaw(p_to) - yaw(p_from)))[moving]

        reach_start = max(0.1, s.walk_end - REACH_LEAD)
        reach = smoothstep((tau - reach_start) / (1.0 - reach_start))
        local = np.repeat(self.stand[None], T, 0)
        lean = plan["lean"] * reach + 0.04 * np.sin(np.pi * u) * (u < 1)
        bend(local, psi, lean)
        # Pelvis height: as high as the legs allow over both feet (a natural bob), then lowered
        # by the crouch as the hands reach.
        leg = limbs.chain_reach(self.skel, limbs.LEFT_LEG)
        hip_off = self.stand_joints[PELVIS] - self.stand_joints[[1, 2]]  # pelvis above each hip
        height = np.full(T, self.ground_y)
        for ankle, hip in ((L_ANKLE, 0), (R_ANKLE, 1)):
            hip_xz = ground + np.einsum("fij,j->fi", rot_y(psi), -hip_off[hip] * [1, 0, 1])
            horiz = np.linalg.norm((feet[ankle][0] - hip_xz) * [1, 0, 1], axis=-1)
            ankle_y = feet[ankle][0][:, 1]
            hip_y = ankle_y + np.sqrt(np.maximum((0.985 * leg) ** 2 - horiz ** 2, 0.01))
            height = np.minimum(height, hip_y + hip_off[hip][1] - self.stand_joints[PELVIS][1])
        height = height - plan["crouch"] * reach
        transl = np.stack([ground[:, 0], height, ground[:, 2]], -1) - self.skel.rest[PELVIS] * [1, 0, 1]
        for ankle, chain in ((L_ANKLE, limbs.LEFT_LEG), (R_ANKLE, limbs.RIGHT_LEG)):
            limbs.solve_chain(self.skel, local, chain, feet[ankle][0] - transl, f, feet[ankle][1])

        # Arms swing against the legs; then the grasping hand(s) reach.
        swing = 0.22 * np.sin(2 * np.pi * 2 * u) * np.sin(np.pi * u)
        local[:, L_SHOULDER] = rot_x(swing) @ self.stand[L_SHOULDER]
        local[:, R_SHOULDER] = rot_x(-swing) @ self.stand[R_SHOULDER]
        for wrist_joint, (wrist_goal, rot_goal) in plan["hands"].items():
            self.reach(local, transl, tau, ground, psi, wrist_joint, wrist_goal, rot_goal, reach, reach_start)
        grasp_start = min(0.92, s.walk_end + GRASP_LAG)
        closing = smoothstep((tau - grasp_start) / (1.0 - grasp_start))
        curl = 0.15 + (self.grasp_curl(plan) - 0.15) * closing
        local[:, 40:55] = poses.right_hand_curl(curl)
        if L_WRIST in plan["hands"]:
            local[:, 25:40] = poses.left_hand_curl(curl)
        P, G = self.skel.fk(local, transl, upto=SPINE3 + 1)
        look_at(local, P, G, np.broadcast_to(O, (T, 3)), smoothstep(tau / 0.3))  # frame 0 stays STAND
        return local, transl

    def reach(self, local, transl, tau, ground, psi, wrist_joint, wrist_goal, rot_goal, reach, reach_start):
        """The arm of `wrist_joint` from its swing to the grasp, interpolated in the moving body
        frame so the reach starts from the swinging hand; IK faded in over its first frames (the
        swinging arm and the IK arm hold the hand alike but turn the elbow differently)."""
        right = wrist_joint == R_WRIST
        chain = limbs.RIGHT_ARM if right else limbs.LEFT_ARM
        f, left = heading_frame(psi)
        P, G = self.skel.fk(local, transl)
        free_wrist, free_rot = P[:, wrist_joint], G[:, wrist_joint]
        body_rot = rot_y(psi)
        rel_free = np.einsum("fji,fj->fi", body_rot, free_wrist - ground)
        rel_goal = np.einsum("fji,fj->fi", body_rot, wrist_goal - ground)
        rel = rel_free + reach[:, None] * (rel_goal - rel_free)
        wrist = ground + np.einsum("fij,fj->fi", body_rot, rel)
        R_hand = slerp(free_rot, np.broadcast_to(rot_goal, free_rot.shape), reach)
        pole = normalize(-f * 0.5 - UP * 0.8 + (-0.6 if right else 0.6) * left)
        reaching = tau > reach_start
        solved = local[reaching].copy()
        limbs.solve_chain(self.skel, solved, chain, (wrist - transl)[reaching], pole[reaching], R_hand[reaching])
        fade = smoothstep((tau[reaching] - reach_start) / 0.15)
        for j in chain:
            solved[:, j] = slerp(local[reaching, j], solved[:, j], fade)
        local[reaching] = solved

    def grasp_curl(self, plan) -> float:
        if self.scene.two_hands:
            return 0.3  # flat hands pressing on the sides
        return float(np.clip(0.95 - 6.0 * plan["radius"], 0.35, 0.8))

    # --- the manipulation ---------------------------------------------------------------------
    def manipulation(self, O, R0, plan, touch_local, touch_transl):
        T = self.T
        tau = np.linspace(0.0, 1.0, T)
        s = min_jerk(tau)
        psi = plan["psi"]
        f, left = heading_frame(psi)
        P_touch, G_touch = self.skel.fk(touch_local[None], touch_transl[None])
        # The task's pose is set relative to the person standing up straight at the stance.
        upright = touch_local[None].copy()
        bend(upright, np.array([psi]), np.zeros(1))
        stand_transl = touch_transl + [0.0, plan["crouch"], 0.0]
        P_up, _ = self.skel.fk(upright, stand_transl[None])
        t_final, R_final = final_object_pose(self.scene.task, plan["ground"], f, left, float(P_up[0, R_SHOULDER, 1]),
                                             P_up[0, HEAD], R0, self.rng)
        if self.scene.two_hands:  # a big object stays clear of the chest and face
            world_final = self.scene.object_points @ R_final.T + t_final
            ahead = float((t_final - plan["ground"]) @ f)
            need = extent_along(world_final, t_final, -f, slab=1.0) + BIG_OBJECT_CLEARANCE
            t_final = t_final + f * max(0.0, need - ahead)
        # The wanted object path: up off its support first, then to the task's pose.
        path = O + s[:, None] * (t_final - O) + (0.06 * np.sin(np.pi * s))[:, None] * UP
        R_obj = slerp(np.broadcast_to(R0, (T, 3, 3)), np.broadcast_to(R_final, (T, 3, 3)), smoothstep(tau * 1.2 - 0.1))
        D = R_obj @ R0.T

        local = np.repeat(touch_local[None], T, 0)
        transl = np.repeat(touch_transl[None], T, 0)
        transl[:, 1] += plan["crouch"] * s  # rise back to standing
        bend(local, np.full(T, psi), plan["lean"] * (1 - s))
        for ankle, chain in ((L_ANKLE, limbs.LEFT_LEG), (R_ANKLE, limbs.RIGHT_LEG)):  # the feet stay planted
            target = np.broadcast_to(P_touch[0, ankle], (T, 3))
            limbs.solve_chain(self.skel, local, chain, target - transl, np.broadcast_to(f, (T, 3)),
                              np.broadcast_to(G_touch[0, ankle], (T, 3, 3)))
        for wrist_joint in plan["hands"]:  # each wrist keeps its grasp: wrist = D o wrist at touch
            right = wrist_joint == R_WRIST
            W_rot0, W_pos0 = G_touch[0, wrist_joint], P_touch[0, wrist_joint]
            wrist = path + np.einsum("fij,j->fi", D, W_pos0 - O)
            pole = normalize(-f * 0.4 - UP * 0.8 + (-0.7 if right else 0.7) * left)
            limbs.solve_chain(self.skel, local, limbs.RIGHT_ARM if right else limbs.LEFT_ARM, wrist - transl,
                              np.broadcast_to(pole, (T, 3)), D @ W_rot0)
        if self.scene.task == "offhand" and L_WRIST not in plan["hands"]:
            self.left_takes(local, transl, tau, path, R_obj, f, left)
        P, G = self.skel.fk(local, transl)
        look_at(local, P, G, path)  # neck and head only: the wrists of P, G stay as they are
        # The object goes where the right hand actually is (IK may fall a little short).
        W_rot0, W_pos0 = G_touch[0, R_WRIST], P_touch[0, R_WRIST]
        R_hold = G[:, R_WRIST] @ W_rot0.T
        obj_R = R_hold @ R0
        obj_t = P[:, R_WRIST] + np.einsum("fij,j->fi", R_hold, O - W_pos0)
        return local, transl, obj_R, obj_t

    def left_takes(self, local, transl, tau, path, R_obj, f, left):
        """Offhand: the left hand comes to the object's left side in the second half."""
        s = smoothstep((tau - 0.45) / 0.55)
        P, G = self.skel.fk(local, transl)
        g = normalize(0.4 * f - left)
        target = path - g * (0.05 + PALM_GAP)
        goal_rot = left_hand_rotation(np.broadcast_to(g, path.shape))
        goal = target - np.einsum("fij,j->fi", goal_rot, self.left_palm)
        free, free_rot = P[:, L_WRIST], G[:, L_WRIST]
        wrist = free + s[:, None] * (goal - free)
        rot = slerp(free_rot, goal_rot, s)
        pole = normalize(-f * 0.5 - UP * 0.8 + left * 0.6)
        limbs.solve_chain(self.skel, local, limbs.LEFT_ARM, wrist - transl, np.broadcast_to(pole, wrist.shape), rot)

    # --- the whole sequence -------------------------------------------------------------------
    def turn_scene(self, local, transl, obj_R, obj_t):
        """Turns everything about the vertical through the origin by the scene's start yaw. SMPL-X
        turns the body about its rest pelvis J0 and then adds transl, so t' = Y (J0 + t) - J0."""
        Y = rot_y(self.scene.start_yaw)
        J0 = self.skel.rest[PELVIS]
        local[:, PELVIS] = Y @ local[:, PELVIS]
        return local, (J0 + transl) @ Y.T - J0, Y @ obj_R, obj_t @ Y.T

    def build(self):
        O, R0 = self.place_object()
        plan = self.pose_at_object(O, R0)
        a_local, a_transl = self.approach(O, R0, plan)
        m_local, m_transl, obj_R, obj_t = self.manipulation(O, R0, plan, a_local[-1], a_transl[-1])
        local = np.concatenate([a_local, m_local[1:]])
        transl = np.concatenate([a_transl, m_transl[1:]])
        obj_R = np.concatenate([np.repeat(R0[None], self.T - 1, 0), obj_R])
        obj_t = np.concatenate([np.repeat(O[None], self.T - 1, 0), obj_t])
        return self.turn_scene(local, transl, obj_R, obj_t)
