"""The arm tube against geometry: closed and outward-facing, from inside the palm to the shoulder,
an elbow that respects both bones, and the back of the arm where the back of the hand is."""

import numpy as np
import pytest
import trimesh

from generator.scene import arm


def _frame(R=None, wrist=(0.05, 0.35, -0.25)):
    F = np.eye(4)
    F[:3, :3], F[:3, 3] = np.eye(3) if R is None else R, wrist
    return F


def _tube(hand=None, elbow=(0.0, 0.2, -0.45), side="left"):
    hand = _frame() if hand is None else hand
    shape = arm.ArmShape.for_hand(1.0)
    v = arm.arm_vertices(hand, np.array(elbow), arm.shoulder(side), shape)
    return v, shape


def test_tube_is_closed_and_faces_outwards():
    v, shape = _tube()
    faces = arm.arm_faces(shape.ring_points)
    tris = [f for f in faces if len(f) == 3]
    tris += [t for f in faces if len(f) == 4 for t in ((f[0], f[1], f[2]), (f[0], f[2], f[3]))]
    m = trimesh.Trimesh(v, np.array(tris), process=False)
    assert m.is_watertight and m.is_winding_consistent
    assert m.volume > 0  # outward normals: positive signed volume


def test_tube_runs_from_inside_the_palm_to_the_shoulder():
    v, shape = _tube()
    n = shape.ring_points
    first, last = v[:n].mean(0), v[(arm.RINGS - 1) * n : arm.RINGS * n].mean(0)
    np.testing.assert_allclose(first, np.array([0.05, 0.35 + arm.WRIST_INSET, -0.25]), atol=1e-9)
    np.testing.assert_allclose(last, arm.shoulder("left"), atol=1e-9)


def test_solved_elbow_keeps_both_bone_lengths_and_hangs_down_and_out():
    s, w = arm.shoulder("right"), np.array([0.1, 0.35, -0.3])
    e = arm.solve_elbow(s, w, arm.UPPER_ARM_LENGTH, arm.FOREARM_LENGTH)
    assert np.linalg.norm(e - s) == pytest.approx(arm.UPPER_ARM_LENGTH, abs=1e-9)
    assert np.linalg.norm(w - e) == pytest.approx(arm.FOREARM_LENGTH, abs=1e-9)
    mid = (s + w) / 2
    assert e[2] < mid[2] and e[0] > mid[0]  # below the shoulder-wrist line and out (right arm: +x)


@pytest.mark.parametrize("turn", [0.0, 1.0, 2.5])
def test_back_of_the_arm_is_on_the_back_of_the_hand(turn):
    """Weight 0 ("back of the arm") on the first ring sits on the hand's dorsal side (-z of the
    hand frame), weight 1 on the palm's side, whatever the hand's orientation."""
    c, s = np.cos(turn), np.sin(turn)
    R = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]) @ np.array(
        [
            [1.0, 0.0, 0.0],
            [0.0, np.cos(turn / 2), -np.sin(turn / 2)],
            [0.0, np.sin(turn / 2), np.cos(turn / 2)],
        ]
    )
    hand = _frame(R)
    wrist = hand[:3, 3]
    v, shape = _tube(hand, elbow=wrist - 0.25 * R[:, 1])
    n = shape.ring_points
    w = arm.palmar_weights(n)
    assert w.shape == (len(v),) and w.min() >= 0 and w.max() <= 1
    ring, centre = v[:n], v[:n].mean(0)
    palmar = (ring - centre) @ R[:, 2]
    assert palmar[w[:n].argmin()] == pytest.approx(-shape.wrist[1], rel=1e-6)
    assert palmar[w[:n].argmax()] == pytest.approx(shape.wrist[1], rel=1e-6)
    assert np.corrcoef(w[:n], palmar)[0, 1] > 0.99
