"""Kitchen geometry the tasks and experts share: table spots, fixture footprints, oven frame.

Everything here reads the world; nothing places objects or decides success.
"""

from __future__ import annotations

import numpy as np

from .kitchen import DRAWER_HALF, FINGERTIP_DEPTH, GRASPS, OVEN_HALF
from .world import KitchenWorld

OVEN_FRONT = -OVEN_HALF[0]      # oven-frame x of the opening
OVEN_TRAY_Z = 0.044             # oven-frame z of the tray's top
OVEN_TOP_Z = 2 * OVEN_HALF[2]   # oven-frame z of its top surface
BOWL_IN_OVEN_X = -0.035         # oven-frame x of a bowl set inside (its lug stays inside the door)
TOAST_IN_OVEN_X = -0.085


def noise(rng, jitter, half):
    """A uniform draw in [-half, half], scaled by the level's pose jitter."""
    return float(rng.uniform(-half, half) * jitter)


def table_spot(world: KitchenWorld, rng, jitter, center=(0.42, 0.0), half=(0.04, 0.07)) -> np.ndarray:
    return np.array([center[0] + noise(rng, jitter, half[0]), center[1] + noise(rng, jitter, half[1]), 0.0])


#: Rough footprint radius of each object on the table (m), to keep placements apart.
FOOTPRINT = {"bowl": 0.06, "plate": 0.07, "butter": 0.035, "towel": 0.05, "jar": 0.08, "jar_lid": 0.075,
             "mug": 0.06, "mug_lid": 0.06, "teabag": 0.02, "cup": 0.025, "banana": 0.06, "watermelon": 0.04,
             "toast": 0.045, "pot": 0.06, "sponge": 0.05}


def in_fixture(world: KitchenWorld, x: float, y: float, r: float) -> bool:
    """Whether a disc of radius ``r`` at (x, y) overlaps a fixture (or the oven's open door)."""
    def box(cx, cy, hx, hy):
        return abs(x - cx) < hx + r and abs(y - cy) < hy + r
    cab = world.fixture_pos("cabinet")
    q = world.joint("drawer_slide")
    oven = world.fixture_pos("oven")
    toaster = world.fixture_pos("toaster")
    if box(cab[0] + 0.02, cab[1] + q / 2, DRAWER_HALF[0] + 0.03, DRAWER_HALF[1] + abs(q) / 2 + 0.01):
        return True
    # the drawer's handle stands 2.6 cm further out in front: a lid set down there landed on it
    handle, (hx, hy, _) = world.site_pos("drawer_handle"), world.model.geom_size[world.ids.geom("drawer_handle")]
    if box(handle[0], handle[1], hx + 0.01, hy + 0.01):
        return True
    # the oven is tall: keep the hand (10 cm either side of the fingers) clear of it too
    if box(oven[0], oven[1], OVEN_HALF[0] + 0.08, OVEN_HALF[1] + 0.08):
        return True
    door = world.joint("oven_door_hinge")
    if door > 0.2:
        reach = 2 * OVEN_HALF[2] * np.sin(door) + 0.09
        if box(oven[0] + OVEN_FRONT - reach / 2, oven[1], reach / 2, OVEN_HALF[1]):
            return True
    return box(toaster[0] - 0.01, toaster[1], 0.08, 0.1)


#: The table's work area in front of the robot ((x range), (y range), m): where "on the table"
#: is, for a Place. Nearer the robot's base the arm's own links stand; further back, the fixtures.
TABLE_WORK_AREA = ((0.25, 0.57), (-0.35, 0.35))
#: How far inside the work area the experts aim (m): a set-down rests a few cm off its target.
WORK_AREA_MARGIN = 0.05


def in_work_area(p) -> bool:
    (x0, x1), (y0, y1) = TABLE_WORK_AREA
    return x0 < p[0] < x1 and y0 < p[1] < y1


def free_table_spot(world: KitchenWorld, rng, obj: str, region=None) -> np.ndarray:
    """A random table spot where ``obj`` fits clear of every other placed object and fixture
    (``region``: ((x range), (y range)); default the work area less its margin)."""
    if region is None:
        m = WORK_AREA_MARGIN
        region = tuple((lo + m, hi - m) for lo, hi in TABLE_WORK_AREA)
    r = FOOTPRINT.get(obj, 0.05)
    xs = np.linspace(*region[0], 12)
    ys = np.linspace(*region[1], 31)
    cands = np.array([(x, y) for x in xs for y in ys])
    ok = np.ones(len(cands), bool)
    for other in world.placed:
        if other == obj or other.startswith("d_"):
            continue
        p = world.obj_pos(other)
        if p[2] > 0.2:   # not on the table
            continue
        ok &= np.linalg.norm(cands - p[:2], axis=1) > r + FOOTPRINT.get(other, 0.05) + 0.01
    for c in np.flatnonzero(ok):
        ok[c] = not in_fixture(world, *cands[c], r)
    good = np.flatnonzero(ok)
    if len(good) == 0:
        raise RuntimeError(f"no free table spot for {obj}")
    x, y = cands[int(rng.choice(good))]
    return np.array([x, y, 0.0])


def oven_frame(world: KitchenWorld, p) -> np.ndarray:
    """World point -> oven frame (the oven is never rotated, only moved)."""
    return np.asarray(p, float) - world.fixture_pos("oven")


def oven_point(world: KitchenWorld, x, y=0.0, z=0.0) -> np.ndarray:
    return world.fixture_pos("oven") + np.array([x, y, z])


def drawer_exposed_spot(world: KitchenWorld, q: float, rng, jitter) -> np.ndarray:
    """A point on the drawer bed that lies outside the cabinet when the drawer is at ``q``."""
    cab = world.fixture_pos("cabinet")
    side = np.sign(q) if q != 0 else 1.0
    y = cab[1] + q + side * (DRAWER_HALF[1] - 0.065) + noise(rng, jitter, 0.01)
    return np.array([cab[0] + 0.01 + noise(rng, jitter, 0.01), y, 0.018])


def container_rim(world: KitchenWorld, name: str) -> np.ndarray:
    return world.site_pos(f"{name}_rim")


def in_drawer_xy(world, p) -> bool:
    cab = world.fixture_pos("cabinet")
    rel = p[:2] - cab[:2] - np.array([0.0, world.joint("drawer_slide")])
    return abs(rel[0]) < DRAWER_HALF[0] and abs(rel[1]) < DRAWER_HALF[1]


def inside_oven_xy(world, p, margin=0.0) -> bool:
    o = oven_frame(world, p)
    return OVEN_FRONT + margin < o[0] < OVEN_HALF[0] and abs(o[1]) < OVEN_HALF[1] - 0.012


def grasp_point(world: KitchenWorld, obj: str) -> np.ndarray:
    """Where the end-effector site goes to hold ``obj``: its grasp site, raised so that the
    fingertips stay just above the surface the object stands on (its base)."""
    site, pitch, _ = GRASPS[obj]
    pos = world.site_pos(site)
    pos[2] = max(pos[2], world.obj_pos(obj)[2] + FINGERTIP_DEPTH * np.cos(pitch) + 0.004)
    return pos


#: How far each open fingertip reaches across from a grasp point (m).
FINGER_REACH = 0.05


#: How far the wrist of a leaning grasp (pitch > 0) lies back from the grasp point (m).
WRIST_REACH = 0.09


def fingertips_clear(world: KitchenWorld, obj: str) -> bool:
    """Whether both open fingertips, around ``obj``'s grasp point, clear every fixture, and so
    does the wrist of a hand that leans back along the object (the bowl's lug)."""
    site, pitch, yaw_off = GRASPS[obj]
    yaw = world.obj_yaw(obj) + yaw_off
    across = np.array([np.sin(yaw), -np.cos(yaw)])   # the fingers' closing axis
    grasp = world.site_pos(site)[:2]
    if any(in_fixture(world, *(grasp + k * FINGER_REACH * across), 0.01) for k in (-1, 1)):
        return False
    if pitch > 0:   # the hand leans away from where the fingers point
        wrist = grasp - WRIST_REACH * np.array([np.cos(yaw), np.sin(yaw)])
        return not in_fixture(world, *wrist, 0.04)
    return True
