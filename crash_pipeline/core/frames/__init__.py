"""Geometry of the project: body → global frames, planar and 3-D, attitude, lever arm.

Conventions (one set, used by the kinematics, the models and the identification)
--------------------------------------------------------------------------------
- Body frame B at the sensor/CG, REP-103: x forward, y left, z up. Rotations are positive
  counter-clockwise about each axis (right-hand rule): positive yaw turns left, positive pitch
  (about +y, pointing left) is nose **down**, positive roll (about +x) lifts the left side.
- Global frame G: fixed to the ground (or barrier), Z up. ``R`` (``G_R_B``) maps body
  components to global components, ``v_G = R · v_B``; ``R = R_z(ψ)·R_y(θ)·R_x(φ)``
  (roll-pitch-yaw, intrinsic Z-Y-X); angles are ordered (roll, pitch, yaw).
- An accelerometer measures the full inertial acceleration of its mounting point (minus
  gravity) expressed in body axes. Those components already contain the centripetal and
  tangential terms of seed Eq. 5.6/5.40 (``v̇_x - ψ̇·v_y`` etc.: the body-axis components of the
  inertial acceleration), so the global acceleration is simply ``a_G = R · a_B``; adding
  ``ω × v`` again would count it twice. Gravity is not removed here: in a planar test it only
  enters z; for a pitched/rolled body subtract ``R^T·(0, 0, -g)``-type terms upstream if needed.

Modules
-------
- :mod:`.rotations`: planar and roll-pitch-yaw matrices (SciPy ``Rotation`` for arrays, float
  kernels for ODE right-hand sides), matrix → angles, Euler-angle rates.
- :mod:`.attitude`: attitude from body rates (Euler angles by RK4; rotation matrices by exact
  rotation steps).
- :mod:`.planar`: planar CG kinematics in the global frame.
- :mod:`.lever_arm`: rigid-body acceleration of a point off the CG.

References
----------
- Seed report ch. 5.1.1, Eq. 5.1 (planar rotation ``R_B^G``), Eq. 5.3-5.6 (global velocity and
  acceleration); ch. 5.2.1, Eq. 5.34-5.41 (3-D roll-pitch-yaw ``R = R_z(ψ) R_y(θ) R_x(φ)``, rigid
  body acceleration Eq. 5.38). After R. N. Jazar, *Vehicle Dynamics: Theory and Application*.
  Note: the seed's expanded matrix Eq. 5.39 has typos (its (3,1) entry must be ``-sin θ``, its
  (2,2) entry ``cos ψ cos φ + sin ψ sin θ sin φ``); this package uses the product Eq. 5.35.
- Euler-angle rates from body rates (Z-Y-X): standard kinematic equations, e.g. Jazar ch. 9 or
  J. Diebel, "Representing attitude", Stanford 2006, Eq. 2.30 family.
"""

from crash_pipeline.core.frames.attitude import integrate_attitude, integrate_euler_angles
from crash_pipeline.core.frames.lever_arm import (
    angular_acceleration_from_two_accels,
    lever_arm_acceleration,
    lever_arm_correction,
    yaw_only,
)
from crash_pipeline.core.frames.planar import (
    OBLIQUE_ANGLE_DEG,
    PlanarKinematics,
    integrate_planar,
    loss_of_contact_index,
)
from crash_pipeline.core.frames.rotations import (
    GIMBAL_LOCK_COS,
    body_to_global_2d,
    body_to_global_3d,
    euler_rates_from_body_rates,
    euler_rates_scalar,
    rotate_2d_scalar,
    rotation_matrix_2d,
    rotation_matrix_rpy,
    rpy_from_rotation_matrix,
    rpy_matrix_scalar,
)

__all__ = [
    "GIMBAL_LOCK_COS",
    "OBLIQUE_ANGLE_DEG",
    "PlanarKinematics",
    "angular_acceleration_from_two_accels",
    "body_to_global_2d",
    "body_to_global_3d",
    "euler_rates_from_body_rates",
    "euler_rates_scalar",
    "integrate_attitude",
    "integrate_euler_angles",
    "integrate_planar",
    "lever_arm_acceleration",
    "lever_arm_correction",
    "loss_of_contact_index",
    "rotate_2d_scalar",
    "rotation_matrix_2d",
    "rotation_matrix_rpy",
    "rpy_from_rotation_matrix",
    "rpy_matrix_scalar",
    "yaw_only",
]
