"""jaxpallet: minimum-energy joint trajectories for the MD1200-YJ palletizing robot.

Importing jaxpallet turns on JAX's float64 mode (``jax_enable_x64``): energies,
references and tests are float64 throughout.

Public API (the model functions broadcast over leading axes and are jit-compiled)::

    robot = jaxpallet.load_robot("md1200yj")
    q = jaxpallet.inverse_kinematics(robot, pose)          # (..., 4) -> (..., 4)
    pose = jaxpallet.forward_kinematics(robot, q)
    tau = jaxpallet.inverse_dynamics(robot, q, qd, qdd)    # (..., 3) -> (..., 3), N·m
    V = jaxpallet.potential_energy(robot, q)               # (..., 3) -> (...), J
    E = jaxpallet.energy(robot, t, q, qd, qdd)             # (N,), (..., N, 3) -> Energy of (..., 3)

Users import names from here, never from a module path: the subpackages (``model``,
``motion``, ``search``, ``fit``, ``plan``, ``report``, ``jobs``) may move.
"""

import jax

jax.config.update("jax_enable_x64", True)

from jaxpallet._cache import compilation_cache_dir, default_cache_dir, set_compilation_cache  # noqa: E402

set_compilation_cache(default_cache_dir())

from jaxpallet._compiles import report_at_exit  # noqa: E402

report_at_exit()  # JAXPALLET_COMPILE_REPORT=<file>: this process's compiles, appended at exit

from jaxpallet._version import __version__  # noqa: E402
from jaxpallet.cell.atlas import Atlas, AtlasSpec, build_atlas, load_atlas  # noqa: E402
from jaxpallet.cell.online import Planner, PlanTiming  # noqa: E402
from jaxpallet.cell.pallet import PalletPlan, plan_pallet  # noqa: E402
from jaxpallet.errors import ConfigError, DataFileError, JaxpalletError, UnreachablePoseError  # noqa: E402
from jaxpallet.model.api import inverse_dynamics, mass_matrix, potential_energy  # noqa: E402
from jaxpallet.model.drive import ACCOUNTINGS, EnergySpec  # noqa: E402
from jaxpallet.model.energy import Power, energy, power  # noqa: E402
from jaxpallet.model.geometry import Box, Cell, CellSpec, JointRanges, box_distance, box_separation  # noqa: E402
from jaxpallet.model.kinematics import forward_kinematics, inverse_kinematics  # noqa: E402
from jaxpallet.model.limits import LimitsSpec  # noqa: E402
from jaxpallet.model.load import load_robot, robot_from_config  # noqa: E402
from jaxpallet.model.pallet import CycleSpec, PalletSpec, placements, transfers  # noqa: E402
from jaxpallet.model.robot import JOINT_NAMES, Robot  # noqa: E402
from jaxpallet.model.task import Task, joint_boundary, load_task, task_from_config  # noqa: E402
from jaxpallet.motion.grid import TimeGrid  # noqa: E402
from jaxpallet.motion.polynomial import poly345, poly345_coefficients, poly4567, poly4567_coefficients  # noqa: E402
from jaxpallet.motion.sampled import Motion  # noqa: E402
from jaxpallet.plan.api import FourierCoefficients, MotionSeries, Result, load_result, optimize  # noqa: E402
from jaxpallet.plan.assess import feasibility  # noqa: E402
from jaxpallet.plan.best_known import read_table as best_known  # noqa: E402
from jaxpallet.plan.runs import RunPlan, limits_spec, load_search, run_plan, search_spec  # noqa: E402
from jaxpallet.records import (  # noqa: E402
    ENERGY_FIELDS,
    DriveEnergy,
    Energy,
    Fallback,
    Feasibility,
    Gap,
    JerkSummary,
    LimitCheck,
    Reduction,
    RunRecord,
    SearchInfo,
    StopReason,
    SweepRecord,
    Timing,
    Verdict,
    WorstLimit,
)
from jaxpallet.search.evolution import SearchSpec, run_search  # noqa: E402
from jaxpallet.search.layout import PopulationLayout, make_layout  # noqa: E402
from jaxpallet.search.method import Searched, run_method  # noqa: E402
from jaxpallet.search.objective import fitness, population_fitness, total_energy, trajectory_energy  # noqa: E402
from jaxpallet.search.problem import Problem, Smoothing, make_problem  # noqa: E402
from jaxpallet.search.refine import RefineSpec, load_refine, run_refine  # noqa: E402
from jaxpallet.search.starts import polynomial_start  # noqa: E402
from jaxpallet.studies.sweep import SweepSpec  # noqa: E402
from jaxpallet.studies.time_energy import TimeEnergySpec, time_energy  # noqa: E402

__all__ = [
    "ACCOUNTINGS",
    "ENERGY_FIELDS",
    "JOINT_NAMES",
    "Atlas",
    "AtlasSpec",
    "Box",
    "Cell",
    "CellSpec",
    "ConfigError",
    "CycleSpec",
    "DataFileError",
    "DriveEnergy",
    "Energy",
    "EnergySpec",
    "Fallback",
    "Feasibility",
    "FourierCoefficients",
    "Gap",
    "JaxpalletError",
    "JerkSummary",
    "JointRanges",
    "LimitCheck",
    "LimitsSpec",
    "Motion",
    "MotionSeries",
    "PalletPlan",
    "PalletSpec",
    "PlanTiming",
    "Planner",
    "PopulationLayout",
    "Power",
    "Problem",
    "Reduction",
    "RefineSpec",
    "Result",
    "Robot",
    "RunPlan",
    "RunRecord",
    "SearchInfo",
    "SearchSpec",
    "Searched",
    "Smoothing",
    "StopReason",
    "SweepRecord",
    "SweepSpec",
    "Task",
    "TimeEnergySpec",
    "TimeGrid",
    "Timing",
    "UnreachablePoseError",
    "Verdict",
    "WorstLimit",
    "__version__",
    "best_known",
    "box_distance",
    "box_separation",
    "build_atlas",
    "compilation_cache_dir",
    "energy",
    "feasibility",
    "fitness",
    "forward_kinematics",
    "inverse_dynamics",
    "inverse_kinematics",
    "joint_boundary",
    "limits_spec",
    "load_atlas",
    "load_refine",
    "load_result",
    "load_robot",
    "load_search",
    "load_task",
    "make_layout",
    "make_problem",
    "mass_matrix",
    "optimize",
    "placements",
    "plan_pallet",
    "poly345",
    "poly345_coefficients",
    "poly4567",
    "poly4567_coefficients",
    "polynomial_start",
    "population_fitness",
    "potential_energy",
    "power",
    "robot_from_config",
    "run_method",
    "run_plan",
    "run_refine",
    "run_search",
    "search_spec",
    "set_compilation_cache",
    "task_from_config",
    "time_energy",
    "total_energy",
    "trajectory_energy",
    "transfers",
]
