"""Kinematics against Tables 9/10 and round trips."""

import numpy as np
import pytest

import jaxpallet as jp

# Tables 9/10. Table 9 prints θ2(t0) = 1.10251, a misprint: eq 59 and the kinematics
# give 1.0251 (docs/reference/model.md §1).
TABLE_9 = (0.9828, 1.0251, 2.6202)
TABLE_10 = (2.3562, 1.1519, 2.2028)


def test_inverse_kinematics_of_the_paper_poses(robot, task):
    q0 = np.asarray(jp.inverse_kinematics(robot, task.start))
    qf = np.asarray(jp.inverse_kinematics(robot, task.end))
    np.testing.assert_allclose(q0[:3], TABLE_9, atol=2e-4, rtol=0)
    np.testing.assert_allclose(qf[:3], TABLE_10, atol=2e-4, rtol=0)
    # Φ = 0 at both poses, so the wrist undoes the waist.
    assert q0[3] == pytest.approx(-q0[0]) and qf[3] == pytest.approx(-qf[0])


def _random_joint_angles(rng, n):
    return np.stack(
        [
            rng.uniform(-np.pi, np.pi, n),
            rng.uniform(0.3, 1.5, n),  # big arm raised
            rng.uniform(1.9, 3.0, n),  # forearm reaching out and down
            rng.uniform(-np.pi, np.pi, n),
        ],
        axis=-1,
    )


def test_fk_ik_round_trip(robot):
    rng = np.random.default_rng(0)
    q = _random_joint_angles(rng, 500)
    pose = np.asarray(jp.forward_kinematics(robot, q))
    q_back = np.asarray(jp.inverse_kinematics(robot, pose))
    pose_back = np.asarray(jp.forward_kinematics(robot, q_back))
    np.testing.assert_allclose(pose_back, pose, atol=1e-9, rtol=0)
    # These angles are on the elbow-up branch, so IK gives them back as well.
    np.testing.assert_allclose(q_back[:, 1:3], q[:, 1:3], atol=1e-9, rtol=0)


def test_kinematics_broadcast_over_leading_axes(robot):
    q = _random_joint_angles(np.random.default_rng(1), 12).reshape(3, 4, 4)
    pose = jp.forward_kinematics(robot, q)
    assert pose.shape == (3, 4, 4)
    np.testing.assert_allclose(np.asarray(pose[1, 2]), np.asarray(jp.forward_kinematics(robot, q[1, 2])), atol=1e-15)


def test_unreachable_pose_names_pose_and_reach(robot):
    with pytest.raises(jp.UnreachablePoseError, match=r"pose \(X, Y, Z, Φ\) = \(3, 1, 0\.8, 0\).*2\.400 m"):
        jp.inverse_kinematics(robot, np.array([3.0, 1.0, 0.8, 0.0]))
    # The whole batch is checked: one bad pose among good ones is named.
    poses = np.array([[1.2, 1.8, 0.8, 0.0], [0.5, 0.0, 0.372, 0.0]])
    with pytest.raises(jp.UnreachablePoseError, match=r"\(0\.5, 0, 0\.372, 0\)"):
        jp.inverse_kinematics(robot, poses)
