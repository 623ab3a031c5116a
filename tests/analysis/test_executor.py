"""The executors: every twin-confirmed sweep gives the serial result on a process pool and on Dask."""

from __future__ import annotations

import numpy as np
import pytest

import hexaband as hb
from hexaband.analysis.accel import AccelSettings, verified_acceleration_range
from hexaband.analysis.accuracy import accuracy_map
from hexaband.analysis.calibration.montecarlo import MonteCarloSettings, monte_carlo
from hexaband.analysis.executor import ProcessExecutor, SerialExecutor, make_executor
from hexaband.analysis.workspace.twin import confirm_on_twin
from hexaband.errors import InputError

OFFSETS = np.array([[0.03, 0.0, 0.0, 0.0, 0.0, 0.0], [0.0, -0.04, 0.02, 0.05, 0.0, -0.05]])
ACCELERATIONS = np.array([[0.5, 0, 0, 0, 0, 0], [0, 0, -0.5, 0, 0, 0]])
MC = MonteCarloSettings(n_poses=8, groups=("zero_offset",))


@pytest.fixture(scope="module")
def robot():
    return hb.load_robot()


@pytest.fixture(scope="module")
def pool():
    with ProcessExecutor(2) as executor:
        yield executor


def _sweeps(robot, executor):
    """The three sweeps (and the accuracy map), small."""
    return {
        "accuracy": accuracy_map(robot, robot.home_pose + OFFSETS, settle=0.2, executor=executor),
        "accel": verified_acceleration_range(robot, axes=("x", "z"), settings=AccelSettings(), seed=3, maxiter=2,
                                             popsize=3, executor=executor),
        "montecarlo": monte_carlo(robot, 2, seed=5, settings=MC, executor=executor),
        "workspace": confirm_on_twin(robot, robot.home_pose + OFFSETS[:1], ACCELERATIONS, executor=executor),
    }


def _same(a, b) -> None:
    np.testing.assert_array_equal(a["accuracy"].levels["full"].true_poses, b["accuracy"].levels["full"].true_poses)
    np.testing.assert_array_equal(a["accuracy"].hysteresis.true_poses, b["accuracy"].hysteresis.true_poses)
    assert a["accel"].axes == b["accel"].axes
    assert a["montecarlo"].runs == b["montecarlo"].runs
    for name in ("twin_force_min", "twin_force_max", "twin_ok", "model_margin"):
        np.testing.assert_array_equal(getattr(a["workspace"], name), getattr(b["workspace"], name))


@pytest.fixture(scope="module")
def serial(robot):
    return _sweeps(robot, None)


def test_process_pool_equals_serial(robot, serial, pool):
    _same(serial, _sweeps(robot, pool))
    assert all(r.twin_rounds >= 1 for r in serial["accel"].axes)
    assert serial["workspace"].tested.all()


def test_dask_local_cluster_equals_serial(robot, serial):
    # The executor is the same for every sweep: one twin sweep on Dask proves the wiring.
    distributed = pytest.importorskip("distributed")
    from hexaband.analysis.executor import DaskExecutor

    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster, distributed.Client(cluster) as client:
        executor = DaskExecutor(client)
        assert executor.workers == 2 and executor.describe()["kind"] == "dask"
        result = accuracy_map(robot, robot.home_pose + OFFSETS, settle=0.2, executor=executor)
        np.testing.assert_array_equal(result.levels["full"].true_poses, serial["accuracy"].levels["full"].true_poses)
        np.testing.assert_array_equal(result.hysteresis.true_poses, serial["accuracy"].hysteresis.true_poses)


def test_make_executor_choices():
    assert isinstance(make_executor(1), SerialExecutor)
    with make_executor(2) as ex:
        assert isinstance(ex, ProcessExecutor) and ex.workers == 2 and not ex.in_process
        assert ex.map(abs, [-3]) == [3]          # one item runs here, no pool
    with pytest.raises(InputError, match="workers"):
        make_executor(0)
    with pytest.raises(InputError, match="scheduler"):
        pytest.importorskip("distributed")
        make_executor(scheduler="not-an-address")
