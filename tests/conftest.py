"""Shared fixtures and helpers.  Every random draw is seeded, so a failure reproduces:
numpy draws through the ``rng`` fixture or a fixed seed, and Hypothesis through the
``fsjf`` settings profile below (derandomized: the same examples on every run)."""

from __future__ import annotations

import os
import shutil
import signal
import tempfile
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import settings

from fsjf.coupling.partition import Partition
from fsjf.coupling.terms import mass_matrix  # noqa: F401  (re-exported for tests)
from fsjf.robot.model import load_robot
from fsjf.robot.state import make_configuration
from fsjf.sim.simulate import simulate_torque

# Hypothesis: derandomized (examples from a hash of each test, the same on every run and
# machine) and no example database (nothing written, no replay of another run's failures).
# HYPOTHESIS_PROFILE=explore draws fresh random examples, for a local hunt.
settings.register_profile("fsjf", derandomize=True, database=None)
settings.register_profile("explore", derandomize=False, database=None)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "fsjf"))

PAPER_Q_DEG = np.array([-50.0, -170.0, 150.0, -60.0, 130.0, 170.0, 0.0])
#: The 100 kg, diag(100) kg m^2 base of Sections 5.1.2 and 5.2.1.
LIGHT_BASE = {"base_mass_kg": 100.0, "base_inertia_kg_m2": [100.0, 100.0, 100.0]}
#: Joints locked out of the model by the ``light_locked`` fixture [rad].
LOCKED = {4: 0.3, 7: -0.2}

# A torque-driven run: amplitudes [N m] for joints 2..7, tens of N m on the heavy joints,
# scaled to each joint's effective inertia so that the arm moves by tens of degrees, not
# whole turns; periods T_LONG and T_LONG / 2 [s].
T_LONG = 40.0
AMPLITUDE = np.array([5.0, -8.0, 30.0, -5.0, 3.0, 0.002])
OMEGA = 2.0 * np.pi / T_LONG * np.array([1.0, 2.0, 1.0, 2.0, 1.0, 1.0])


def pytest_configure(config):
    """The session's XDG cache home, a temporary directory, from the start: what runs before
    any test's own home is set (modules at collection, session- and module-scoped fixtures,
    which pytest sets up before a test's function-scoped ones) must not write to the real
    ``~/.cache`` either.  Its ``fsjf/urdf`` is the session's checked-URDF cache."""
    if signal.getsignal(signal.SIGINT) is signal.SIG_IGN:
        # a run started in the background by a non-interactive shell (`cmd &` in a script)
        # inherits SIGINT ignored, and Python then installs no KeyboardInterrupt handler: the
        # tests of Ctrl-C handling need the one an interactive run has (children inherit it)
        signal.signal(signal.SIGINT, signal.default_int_handler)
    home = Path(tempfile.mkdtemp(prefix="fsjf-test-cache-"))
    (home / "fsjf" / "urdf").mkdir(parents=True)
    config._fsjf_cache_home = (home, os.environ.get("XDG_CACHE_HOME"))
    os.environ["XDG_CACHE_HOME"] = str(home)


def pytest_unconfigure(config):
    home, before = getattr(config, "_fsjf_cache_home", (None, None))
    if home is None:
        return
    if before is None:
        os.environ.pop("XDG_CACHE_HOME", None)
    else:
        os.environ["XDG_CACHE_HOME"] = before
    shutil.rmtree(home, ignore_errors=True)


@pytest.fixture(scope="session")
def _session_urdf_cache(pytestconfig):
    """One checked-URDF cache for the session (:mod:`fsjf.robot.urdf_cache`): its entries are
    content-addressed and never stale, so sharing them only spares each fresh interpreter its
    yourdfpy import; tests of the cache itself set a cache home of their own."""
    return pytestconfig._fsjf_cache_home[0] / "fsjf" / "urdf"


@pytest.fixture(autouse=True)
def _private_cache_home(tmp_path_factory, monkeypatch, _session_urdf_cache):
    """Every test's XDG cache home is its own temporary directory, beside its ``tmp_path``
    (whose contents some tests check): nothing a test runs (e.g. ``fsjf atlas``'s cell cache,
    :mod:`fsjf.scenarios.studies.atlas_cache`) writes to the real ``~/.cache``.  Its
    ``fsjf/urdf`` is the session's URDF cache (a symlink)."""
    home = tmp_path_factory.mktemp("xdg-cache")
    (home / "fsjf").mkdir()
    (home / "fsjf" / "urdf").symlink_to(_session_urdf_cache, target_is_directory=True)
    monkeypatch.setenv("XDG_CACHE_HOME", str(home))


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(20261212)


@pytest.fixture(scope="session")
def ssrms():
    """SSRMS with the Table 2 base (1e6 kg)."""
    return load_robot()


@pytest.fixture(scope="session")
def ssrms_light():
    """SSRMS with the 100 kg, diag(100) kg m^2 base of Sections 5.1.2 and 5.2.1."""
    return load_robot(**LIGHT_BASE)


@pytest.fixture(scope="session")
def light_q0(ssrms_light):
    """(nq,) the light-base SSRMS at the paper's joint angles (``PAPER_Q_DEG``), base at the origin."""
    return make_configuration(ssrms_light, np.radians(PAPER_Q_DEG))


@pytest.fixture(scope="session")
def light_case(ssrms_light, light_q0):
    """``(robot, partition, q0, v0)``: the light-base SSRMS, joint 1 passive, at rest at the
    paper's joint angles."""
    return ssrms_light, Partition.for_robot(ssrms_light, [1]), light_q0, np.zeros(ssrms_light.nv)


@pytest.fixture(scope="module")
def light_locked():
    """Light base, joints 4 and 7 locked out of the model."""
    return load_robot(**LIGHT_BASE, locked=LOCKED)


def ssrms_urdf_with_limits(directory, joint: int, toml_lines: str):
    """Path of an SSRMS URDF, written by ``fsjf urdf`` into ``directory``, whose table row
    ``joint`` has the extra TOML ``toml_lines`` (e.g. ``position_limit_deg = [-10.0, 10.0]``)."""
    from fsjf.robots import ssrms_table_path

    from fsjf.cli import main

    table = directory / "limited.toml"
    marker = f"number = {joint}\n"
    table.write_text(ssrms_table_path().read_text().replace(marker, marker + toml_lines.rstrip("\n") + "\n"))
    urdf = directory / "limited.urdf"
    if main(["urdf", "--table", str(table), "--out", str(urdf)]) != 0:
        raise RuntimeError(f"fsjf urdf failed on {table}")
    return urdf


def raw_scenario(name: str) -> dict:
    """The TOML table of the shipped scenario ``name``, to edit before ``scenario_from_dict``."""
    try:
        import tomllib
    except ModuleNotFoundError:  # pragma: no cover  (Python 3.10)
        import tomli as tomllib
    from fsjf.scenarios.spec import scenario_dir

    return tomllib.loads(scenario_dir().joinpath(f"{name}.toml").read_text())


def scenario_setup(scenario):
    """``(robot, partition, q0)`` of ``scenario``: its robot, failure set and start (nq,)."""
    from fsjf.scenarios.runner import initial_configuration, scenario_robot

    robot = scenario_robot(scenario)
    return robot, Partition.for_robot(robot, scenario.passive), initial_configuration(robot, scenario)


def random_state(robot, rng, position_scale=1.0, velocity_scale=1.0):
    """A random (q, v): base anywhere within +-position_scale m and any attitude."""
    n = robot.nv - 6
    q = make_configuration(
        robot,
        rng.uniform(-np.pi, np.pi, n),
        rng.uniform(-position_scale, position_scale, 3),
        rng.uniform(-np.pi, np.pi, 3) * np.array([1.0, 0.5, 1.0]),
    )
    v = rng.normal(scale=velocity_scale, size=robot.nv)
    return q, v


def rnea_mass_matrix(robot, q) -> np.ndarray:
    """(nv, nv) M(q) by a route independent of CRBA: with zero gravity (every fsjf model),
    ``rnea(q, 0, e_k)`` is column k of M.  Nothing symmetrizes it."""
    zero = np.zeros(robot.nv)
    return np.column_stack([pin.rnea(robot.model, robot.data, q, zero, e) for e in np.eye(robot.nv)])


def rel_error(actual, desired, scale=None) -> float:
    """Normalized error ||actual - desired|| / scale (default ||desired||)."""
    actual, desired = np.asarray(actual), np.asarray(desired)
    scale = np.linalg.norm(desired) if scale is None else scale
    return float(np.linalg.norm(actual - desired) / scale)


def sinusoid_torque(t, q, v):
    """(6,) torques [N m] on joints 2..7 at time ``t`` [s]: ``AMPLITUDE sin(OMEGA t)``."""
    return AMPLITUDE * np.sin(OMEGA * t)


@pytest.fixture(scope="module")
def closed_loop_run(light_case):
    """A stand-in for a second-order :class:`~fsjf.scenarios.runner.ScenarioRun` (no plan):
    2 s from rest at the paper's configuration, joint 1 free-swinging, sinusoidal torques
    on joints 2..7, 5 samples."""
    robot, part, q0, _ = light_case
    physics = simulate_torque(
        robot, part, q0, np.zeros(robot.nv), (0.0, 2.0), sinusoid_torque, t_eval=np.linspace(0.0, 2.0, 5)
    )
    return SimpleNamespace(
        robot=robot, partition=part, physics=physics, plan=None, reference=None, replay=None
    )
