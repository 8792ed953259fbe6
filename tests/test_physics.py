"""The batched-physics layer: stepping some simulations repeatedly with the ids checked once
(in one compiled call, :mod:`altruism_mj.batch_ids`), or by ``Batch.step`` where that check
cannot vouch for them."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from altruism_mj.physics import BatchedSim

BALLS = """<mujoco><option timestep="0.01"/><worldbody>
<geom type="plane" size="5 5 .1"/><body pos="0 0 1"><freejoint/><geom size=".1"/></body>
</worldbody></mujoco>"""


def _sims(n: int) -> tuple[BatchedSim, BatchedSim]:
    model = mujoco.MjModel.from_xml_string(BALLS)
    a, b = BatchedSim(model, n, substeps=1), BatchedSim(model, n, substeps=1)
    rng = np.random.default_rng(0)
    b.qvel[:] = a.qvel[:] = rng.normal(size=a.qvel.shape)
    return a, b


@pytest.mark.parametrize(
    "ids",
    [
        None,
        np.array([1, 3, 4]),
        np.array([0, 5], dtype=np.int32),
        np.array([2, 3], dtype=np.uint16),  # not vouched for: the public step every call
        np.arange(6),
    ],
    ids=["all", "int64", "int32", "uint16", "arange"],
)
def test_a_stepper_steps_as_batch_step_does(ids):
    """Ten single physics steps through the stepper (the first public, the rest the batch's
    C step) leave every simulation's state as ten ``Batch.step`` calls do, bit for bit, and
    the simulations outside ``ids`` untouched."""
    stepped, reference = _sims(6)
    step = stepped.stepper(ids)
    for _ in range(10):
        step(1)
        reference.batch.step(ids, nstep=1)
    assert stepped.state.tobytes() == reference.state.tobytes()
    if ids is not None and len(ids) < 6:
        untouched = np.setdiff1d(np.arange(6), ids)
        fresh, _ = _sims(6)
        assert (stepped.state[untouched] == fresh.state[untouched]).all()


@pytest.mark.parametrize("nstep", [1, 3])
def test_an_unchecked_step_steps_as_batch_step_does(nstep):
    """Compiled code's own int32 ids (some simulations, then all of them listed) step as
    ``Batch.step`` does, bit for bit, and leave the others untouched."""
    stepped, reference = _sims(6)
    for ids in (np.array([0, 2, 5], dtype=np.int32), np.arange(6, dtype=np.int32)):
        for _ in range(4):
            stepped.step_unchecked(ids, nstep)
            reference.batch.step(ids, nstep=nstep)
        assert stepped.state.tobytes() == reference.state.tobytes()
    fresh, _ = _sims(6)
    stepped, _ = _sims(6)
    stepped.step_unchecked(np.array([1, 4], dtype=np.int32), nstep)
    assert (stepped.state[[0, 2, 3, 5]] == fresh.state[[0, 2, 3, 5]]).all()
    assert not (stepped.state[[1, 4]] == fresh.state[[1, 4]]).all()


@pytest.mark.parametrize(
    ("ids", "message"),
    [
        (np.array([2, 1]), "sorted and unique"),
        (np.array([1, 1]), "sorted and unique"),
        (np.array([0, 3]), "in \\[0, 3\\), got 3"),
        (np.array([-1, 2]), "in \\[0, 3\\), got -1"),
    ],
)
def test_a_stepper_and_a_step_refuse_bad_ids_with_the_batchs_own_error(ids, message):
    """Ids the compiled check refuses go to ``Batch.step``, whose error names the problem;
    nothing is stepped."""
    sim, _ = _sims(3)
    before = sim.state.copy()
    with pytest.raises(ValueError, match=message):
        sim.stepper(ids)(1)
    with pytest.raises(ValueError, match=message):
        sim.step(ids)
    assert sim.state.tobytes() == before.tobytes()


@pytest.mark.parametrize("ids", [None, np.arange(6), np.array([0, 2, 5])])
def test_control_steps_step_as_batch_step_does(ids):
    """``BatchedSim.step``, whose steps of every simulation after the first go to the batch's
    C step, leaves the states of ten ``Batch.step(ids, nstep=substeps)`` calls, bit for bit."""
    model = mujoco.MjModel.from_xml_string(BALLS)
    stepped, reference = BatchedSim(model, 6, substeps=3), BatchedSim(model, 6, substeps=3)
    stepped.qvel[:] = reference.qvel[:] = np.random.default_rng(1).normal(size=(6, 6))
    for _ in range(10):
        stepped.step(ids)
        reference.batch.step(None if ids is None or len(ids) == 6 else ids, nstep=3)
    assert stepped.state.tobytes() == reference.state.tobytes()
    assert not (stepped.state == BatchedSim(model, 6, substeps=3).state).all()  # it moved


@pytest.mark.parametrize(
    "mask", [np.ones(3, dtype=bool), np.array([True, False, True])], ids=["every", "some"]
)
def test_a_boolean_mask_is_refused_not_read_as_ids(mask):
    """A mask where ids are due is refused with a one-line error that says what to pass:
    ``Batch.step`` takes one silently, and one of every simulation's length read as all of
    them. Nothing is stepped."""
    sim, _ = _sims(3)
    before = sim.state.copy()
    with pytest.raises(ValueError, match=r"boolean mask of 3: pass np\.flatnonzero"):
        sim.step(mask)
    with pytest.raises(ValueError, match=r"boolean mask of 3: pass np\.flatnonzero"):
        sim.stepper(mask)
    assert sim.state.tobytes() == before.tobytes()
