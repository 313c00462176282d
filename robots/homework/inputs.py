"""What the grader chooses for one grading, unknown to the submission:
configurations for the model, four targets for each part, a cube, a sphere,
a VFI gain and configurations for the row checks, and the parameters the
figure runs are given. Each is sent to a run only as the argument of the
call that needs it.
"""
import os
from dataclasses import dataclass

import numpy as np

from . import geometry as hw
from . import manifest

tolerances = manifest.load_tolerances()


@dataclass
class Inputs:
    """What the grader chooses, unknown to the submission."""

    seed: int
    model_configurations: np.ndarray   #: (50, 6) [rad]
    plane_targets: np.ndarray          #: (4, 3) part 1's other targets [m]
    sphere_targets: np.ndarray         #: (4, 3) part 2's other targets [m]
    row_configurations: np.ndarray     #: (5, 6) where the rows are compared [rad]
    row_cube: tuple                    #: (centre (3,), half side) [m]
    row_sphere: tuple                  #: (centre (3,), radius) [m]
    row_vfi_gain: float                #: [1/s]
    figure_parameters: tuple           #: (gain, damping, VFI gain) of the figure runs

    def summary(self):
        return {"seed": self.seed, "plane_targets": self.plane_targets.tolist(),
                "sphere_targets": self.sphere_targets.tolist(),
                "row_cube": [self.row_cube[0].tolist(), self.row_cube[1]],
                "row_sphere": [self.row_sphere[0].tolist(), self.row_sphere[1]],
                "row_vfi_gain": self.row_vfi_gain,
                "figure_parameters": list(self.figure_parameters)}


def draw_inputs(seed=None):
    """Fresh inputs (from ``seed``, if given, to reproduce a grading).

    The targets come from the boxes the homework states
    (``homework_tolerances``); the figure runs' parameters from the ranges
    with which the reference passes every criterion (the instructors'
    table), so that the grader's own run with them is a sound motion to
    compare the figures with; the rest only needs to be generic.
    """
    if seed is None:
        seed = int.from_bytes(os.urandom(4), "little")
    rng = np.random.default_rng(seed)
    half = tolerances.PLANE_TARGET_HALF_SIDE
    plane_targets = hw.CUBE_CENTRE + rng.uniform(-half, half, size=(4, 3))
    low = [tolerances.SPHERE_TARGET_X[0], 0.0, tolerances.SPHERE_TARGET_Z[0]]
    high = [tolerances.SPHERE_TARGET_X[1], 0.0, tolerances.SPHERE_TARGET_Z[1]]
    sphere_targets = np.vstack([hw.SPHERE_TARGETS[0], rng.uniform(low, high, size=(3, 3))])
    return Inputs(
        seed=seed,
        model_configurations=rng.uniform(-np.pi, np.pi, size=(50, 6)),
        plane_targets=plane_targets,
        sphere_targets=sphere_targets,
        row_configurations=hw.INITIAL_Q + rng.uniform(-0.4, 0.4, size=(5, 6)),
        row_cube=(hw.CUBE_CENTRE + rng.uniform(-0.05, 0.05, 3),
                  float(rng.uniform(0.02, 0.04))),
        row_sphere=(hw.SPHERE_CENTRE + rng.uniform(-0.02, 0.02, 3),
                    float(rng.uniform(0.003, 0.008))),
        row_vfi_gain=float(rng.uniform(2.0, 10.0)),
        figure_parameters=tuple(round(float(rng.uniform(*bounds)), 4) for bounds in (
            tolerances.GAIN_RANGE, tolerances.DAMPING_RANGE, tolerances.VFI_GAIN_RANGE)),
    )


def row_shapes(inputs):
    """The grader's own cube and sphere for the row checks, as call arguments."""
    faces = hw.cube_faces(*inputs.row_cube)
    return {"plane": {"planes": [(name, n.tolist(), offset) for name, n, offset in faces],
                      "vfi_gain": inputs.row_vfi_gain},
            "sphere": {"centre": inputs.row_sphere[0].tolist(),
                       "radius": inputs.row_sphere[1], "vfi_gain": inputs.row_vfi_gain}}


def parameters_text(parameters):
    """The command line that gives a script ``parameters`` exactly."""
    gain, damping, vfi_gain = parameters
    return f"--gain {gain!r} --damping {damping!r} --vfi-gain {vfi_gain!r}"
