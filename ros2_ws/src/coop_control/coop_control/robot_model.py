"""Humanoid models from example-robot-data: one URDF, loaded into Pinocchio (free flyer) and MuJoCo.

A :class:`RobotSpec` row describes what is robot-specific (URDF, frame names, foot box, posture
seed, hand grasp target); :func:`load_robot` turns it into a :class:`RobotModel`: the Pinocchio
model with added ``sole`` frames at the bottom centre of each foot box, a standing posture with
bent knees whose soles lie on z = 0 and whose hands reach the grasp target (solved by a small IK
at load time), the nominal CoM height above the soles used by the MPC, and the MuJoCo-ready URDF
text (absolute mesh paths and the ``<mujoco>`` compiler tag, so MuJoCo masses match Pinocchio's).
"""

from __future__ import annotations

import dataclasses
import functools
import pathlib
import re

import numpy as np
import pinocchio as pin


def example_robot_data_share() -> pathlib.Path:
    """The ``share`` directory holding ``example-robot-data/robots`` (cmeel layout)."""
    import cmeel  # noqa: F401  (present with example-robot-data's cmeel wheel)

    for base in map(pathlib.Path, __import__('sys').path):
        cand = base / 'cmeel.prefix' / 'share'
        if (cand / 'example-robot-data' / 'robots').is_dir():
            return cand
    raise FileNotFoundError('example-robot-data not found (pip install example-robot-data)')


@dataclasses.dataclass(frozen=True)
class RobotSpec:
    """What is specific to one humanoid model."""

    name: str
    urdf_relpath: str                              # under share/
    ankle_frames: tuple[str, str]                  # (left, right) bodies carrying the foot boxes
    foot_box_size_m: tuple[float, float, float]    # length x, width y, height z
    foot_box_centre_m: tuple[float, float, float]  # box centre in the ankle frame
    hand_frames: tuple[str, str]                   # wrist F/T sensor frames (left, right)
    torso_frame: str
    posture_seed: dict[str, float]                 # joint -> rad; others 0
    hand_target_m: tuple[float, float, float]      # grasp: ahead, half lateral separation, height above soles
    arm_joint_prefixes: tuple[str, ...] = ('left_shoulder', 'left_elbow', 'left_wrist',
                                            'right_shoulder', 'right_elbow', 'right_wrist')
    armature_kgm2: float = 0.01                    # reflected rotor inertia added in both models


_G1_LEG = {'hip_pitch_joint': -0.4, 'knee_joint': 0.8, 'ankle_pitch_joint': -0.4}
_G1_ARM = {'shoulder_pitch_joint': 0.2, 'elbow_joint': 0.9}

ROBOT_SPECS: dict[str, RobotSpec] = {
    'g1': RobotSpec(
        name='g1',
        urdf_relpath='example-robot-data/robots/g1_description/urdf/g1_29dof_rev_1_0.urdf',
        ankle_frames=('left_ankle_roll_link', 'right_ankle_roll_link'),
        # the URDF's four contact spheres span x -0.05..0.12, y +-0.03, bottom at z -0.035
        foot_box_size_m=(0.18, 0.07, 0.02),
        foot_box_centre_m=(0.035, 0.0, -0.025),
        hand_frames=('left_rubber_hand', 'right_rubber_hand'),
        torso_frame='torso_link',
        posture_seed={
            **{f'{s}_{k}': v for s in ('left', 'right') for k, v in _G1_LEG.items()},
            **{f'{s}_{k}': v for s in ('left', 'right') for k, v in _G1_ARM.items()},
        },
        hand_target_m=(0.20, 0.10, 0.80),
    ),
}


@dataclasses.dataclass
class RobotModel:
    """A loaded humanoid: Pinocchio model/data, names, standing posture and geometry (SI units)."""

    spec: RobotSpec
    model: pin.Model
    data: pin.Data
    urdf_path: pathlib.Path
    mujoco_urdf: str                   # URDF text ready for mujoco.MjSpec.from_string
    joint_names: tuple[str, ...]       # actuated joints in Pinocchio (= command) order
    sole_frames: tuple[str, str]       # (left, right) frames added at the sole centre
    hand_frames: tuple[str, str]
    torso_frame: str
    q_standing: np.ndarray             # (nq,) base on soles-at-z=0, knees bent, grasp posture
    com_height_m: float                # CoM above the soles in q_standing
    foot_separation_m: float           # lateral distance between sole centres in q_standing
    foot_box_size_m: tuple[float, float, float]
    effort_limit_nm: np.ndarray        # (nv-6,)
    mass_kg: float

    @property
    def name(self) -> str:
        return self.spec.name

    @property
    def nq(self) -> int:
        return self.model.nq

    @property
    def nv(self) -> int:
        return self.model.nv

    @property
    def sole_from_ankle_m(self) -> np.ndarray:
        """Sole centre position in the ankle frame."""
        c = np.array(self.spec.foot_box_centre_m)
        c[2] -= 0.5 * self.spec.foot_box_size_m[2]
        return c

    def frame_id(self, name: str) -> int:
        fid = self.model.getFrameId(name)
        if fid >= self.model.nframes:
            raise KeyError(f'{self.name}: no frame {name!r}')
        return fid

    def frame_placement(self, q: np.ndarray, name: str) -> pin.SE3:
        """World placement of a frame at configuration q (uses a private data)."""
        data = self.model.createData()
        pin.framesForwardKinematics(self.model, data, q)
        return data.oMf[self.frame_id(name)].copy()

    def link_mass_kg(self, link: str) -> float:
        """Mass of one URDF link, read from the URDF (Pinocchio merges fixed links into their parent joint's
        inertia); 0 for a link without one."""
        text = self.urdf_path.read_text()
        match = re.search(rf'<link name="{re.escape(link)}">.*?<mass value="([0-9.eE+-]+)"', text, re.S)
        return float(match.group(1)) if match else 0.0


def _mujoco_urdf_text(urdf_text: str, share: pathlib.Path) -> str:
    text = urdf_text.replace('package://', f'{share}/')
    tag = ('<mujoco><compiler strippath="false" balanceinertia="true" discardvisual="false" '
           'fusestatic="false"/></mujoco>')
    return re.sub(r'(<robot[^>]*>)', r'\1' + tag, text, count=1)


def _grasp_ik(model: pin.Model, q: np.ndarray, spec: RobotSpec, soles: tuple[int, int],
              targets_m: np.ndarray | None = None) -> np.ndarray:
    """Move only the arm joints so both hands reach the grasp targets (damped least squares). ``targets_m``
    (2, 3): left and right hand relative to the soles' midpoint; default the spec's side-by-side grasp."""
    if targets_m is None:
        a, half, h = spec.hand_target_m
        targets_m = np.array([[a, half, h], [a, -half, h]])
    data = model.createData()
    arm_v = [model.joints[j].idx_v for j in range(1, model.njoints)
             if model.names[j].startswith(spec.arm_joint_prefixes)]
    hands = [model.getFrameId(n) for n in spec.hand_frames]
    for _ in range(60):
        pin.framesForwardKinematics(model, data, q)
        mid = 0.5 * (data.oMf[soles[0]].translation + data.oMf[soles[1]].translation)
        err, jac = [], []
        for k, fid in enumerate(hands):
            err.append(mid + targets_m[k] - data.oMf[fid].translation)
            J = pin.computeFrameJacobian(model, data, q, fid, pin.LOCAL_WORLD_ALIGNED)[:3, arm_v]
            jac.append(J)
        e, J = np.concatenate(err), np.vstack(jac)
        if np.linalg.norm(e) < 1e-5:
            break
        dq = np.zeros(model.nv)
        dq[arm_v] = J.T @ np.linalg.solve(J @ J.T + 1e-4 * np.eye(J.shape[0]), e)
        q = pin.integrate(model, q, dq)
        q = np.clip(q, model.lowerPositionLimit, model.upperPositionLimit)
    return q


def grasp_posture(robot: RobotModel, targets_m: np.ndarray) -> np.ndarray:
    """The standing posture with the arms moved so the hands reach ``targets_m`` (2, 3), relative to the soles'
    midpoint (x ahead, y left, z up), e.g. both hands one above the other on a single vertical handle."""
    soles = (robot.frame_id(robot.sole_frames[0]), robot.frame_id(robot.sole_frames[1]))
    return _grasp_ik(robot.model, robot.q_standing.copy(), robot.spec, soles, np.asarray(targets_m, dtype=float))


def one_handle_grasp_targets(robot: RobotModel, vertical_gap_m: float = 0.08, reach_m: float = 0.22) -> np.ndarray:
    """Both hands on one vertical handle straight ahead (the paper's bar): same x and y, left hand above.
    The G1's arms reach this exactly (a 12 cm gap or 25 cm ahead leaves the lower hand 2 cm short)."""
    h = robot.spec.hand_target_m[2]
    return np.array([[reach_m, 0.0, h + 0.5 * vertical_gap_m], [reach_m, 0.0, h - 0.5 * vertical_gap_m]])


@functools.cache
def load_robot(name: str = 'g1') -> RobotModel:
    """Load a humanoid from :data:`ROBOT_SPECS` (cached; the returned object shares one ``data``)."""
    if name not in ROBOT_SPECS:
        raise KeyError(f'unknown robot {name!r} (known: {", ".join(ROBOT_SPECS)})')
    spec = ROBOT_SPECS[name]
    share = example_robot_data_share()
    urdf_path = share / spec.urdf_relpath
    urdf_text = urdf_path.read_text()
    model = pin.buildModelFromXML(urdf_text, pin.JointModelFreeFlyer())
    model.armature[6:] = spec.armature_kgm2
    # sole frames at the bottom centre of each foot box
    box = np.array(spec.foot_box_size_m)
    sole_offset = np.array(spec.foot_box_centre_m) - np.array([0.0, 0.0, 0.5 * box[2]])
    sole_names = []
    for side, ankle in zip(('left', 'right'), spec.ankle_frames, strict=True):
        parent = model.frames[model.getFrameId(ankle)]
        placement = parent.placement * pin.SE3(np.eye(3), sole_offset)
        fname = f'{side}_sole'
        model.addFrame(pin.Frame(fname, parent.parentJoint, model.getFrameId(ankle), placement, pin.OP_FRAME))
        sole_names.append(fname)
    joint_names = tuple(model.names[j] for j in range(2, model.njoints))
    # standing posture: seed joints, base lifted so the soles touch z = 0
    q = pin.neutral(model)
    for jn, val in spec.posture_seed.items():
        q[model.joints[model.getJointId(jn)].idx_q] = val
    soles = (model.getFrameId(sole_names[0]), model.getFrameId(sole_names[1]))
    data = model.createData()
    pin.framesForwardKinematics(model, data, q)
    q[0:3] -= 0.5 * (data.oMf[soles[0]].translation + data.oMf[soles[1]].translation)   # soles midpoint at 0
    q = _grasp_ik(model, q, spec, soles)
    pin.framesForwardKinematics(model, data, q)
    com = pin.centerOfMass(model, data, q)
    sole_l, sole_r = data.oMf[soles[0]].translation, data.oMf[soles[1]].translation
    return RobotModel(
        spec=spec, model=model, data=model.createData(), urdf_path=urdf_path,
        mujoco_urdf=_mujoco_urdf_text(urdf_text, share), joint_names=joint_names,
        sole_frames=tuple(sole_names), hand_frames=spec.hand_frames, torso_frame=spec.torso_frame,
        q_standing=q, com_height_m=float(com[2] - 0.5 * (sole_l[2] + sole_r[2])),
        foot_separation_m=float(abs(sole_l[1] - sole_r[1])), foot_box_size_m=spec.foot_box_size_m,
        effort_limit_nm=np.array(model.effortLimit[6:]), mass_kg=float(pin.computeTotalMass(model)),
    )
