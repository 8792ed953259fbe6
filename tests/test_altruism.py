"""The altruism measures (issue 14): R_ind, the selfish counterfactuals, cost and benefit.

On every game's shipped test set, asserted exactly: the selfish policy for all agents passes 0
of N and has no altruist; the scripted altruist passes N of N. "Every passed game of the
scripted altruist has at least one altruist" holds in none of the three games, for reasons
each test below names (findings, not tuned away). Hand-built cases check the cost and benefit
arithmetic term by term, one per game. The untrained-learner property and the room's floor
need the learning side; they call only ``training.games.<game>.learning``'s public
``evaluate(exp, actor)`` and ``training.games.room.certify``; the summaries that carry the
same measures are checked in ``tests/test_altruism_summaries.py``.
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from altruism_mj import envs
from altruism_mj.altruism import TOLERANCE, measure, measure_scripted, run_of_env
from altruism_mj.contract import PlanarAction, mix
from altruism_mj.games import game_spec
from altruism_mj.games.room import polite
from altruism_mj.games.stag_hunt import BERRIES, STAG, heading_to, scripted
from altruism_mj.play import play

GAMES = ("hallway", "stag_hunt", "room")


@pytest.fixture(scope="module", params=GAMES)
def shipped(request):
    """A game with its scripted altruist and selfish policy measured on its shipped set."""
    spec = game_spec(request.param)
    config = spec.config_type()
    starts = spec.test_starts(spec.test_version)
    altruist = measure_scripted(spec, config, starts, spec.altruist, nthread=1)
    selfish = measure_scripted(spec, config, starts, spec.selfish, nthread=1)
    return spec, starts, altruist, selfish


def test_selfish_for_all_passes_none_and_the_altruist_passes_every_test_game(shipped):
    _, starts, altruist, selfish = shipped
    assert selfish.passed.sum() == 0
    assert altruist.passed.sum() == len(starts)
    # replacing a selfish agent by the selfish policy replays the same game: cost 0, nobody
    # gives anything up
    assert not selfish.altruists.any()
    np.testing.assert_array_equal(selfish.cost, 0.0)


def test_cost_and_benefit_add_up_over_their_terms(shipped):
    spec, _, altruist, _ = shipped
    assert altruist.terms == spec.individual_terms
    for whole, parts in (
        (altruist.cost, altruist.cost_terms),
        (altruist.benefit, altruist.benefit_terms),
    ):
        np.testing.assert_allclose(sum(parts.values()), whole, rtol=0, atol=1e-9)
    total = sum(altruist.actual_terms.values())
    np.testing.assert_allclose(total, altruist.actual, rtol=0, atol=1e-9)
    record = altruist.to_dict()
    json.dumps(record, allow_nan=False)  # JSON-ready: NaN became null
    assert record["passed"] == len(record["games"]) and record["agents"] == list(spec.agents)


def test_who_is_an_altruist_in_the_scripted_altruists_games(shipped):
    """Finding (issue 14): no game has an altruist in every passed game of its script."""
    spec, starts, altruist, _ = shipped
    passed = altruist.passed[0]
    cost, benefit = altruist.cost[0], altruist.benefit[0]
    if spec.name == "hallway":
        # Finishing together pays +15 to *both*, so the leader that waits gains 12 on its
        # terminal term, and its undiscounted progress is the same distance to the line:
        # waiting is in its own interest (mutual benefit), and nobody is an altruist.
        assert altruist.altruism_rate[0] == 0.0
        assert (cost[passed] <= TOLERANCE).all() and (benefit[passed] > 0).all()
    elif spec.name == "stag_hunt":
        # Two on the stag and one on the berries is a strict Nash equilibrium of 10/k vs 4: a
        # hunter that leaves gets 4 < 5, the berry picker that joins gets 10/3 < 4. With
        # scripted (unreactive) partners no deviation pays, so nobody gives anything up.
        assert altruist.altruism_rate[0] == 0.0
        assert (cost[passed] <= 0.0).all()
    else:
        # 40 of 55: in the other 15 every robot whose going would help the others (benefit >
        # 0) would crash itself by going (its own crash term is -2): waiting serves it too.
        assert altruist.roles[0].any(axis=1).sum() == 40
        quiet = passed & ~altruist.altruists[0].any(axis=1)
        own_crash = np.diagonal(altruist.counterfactual_terms["crash"][0], axis1=1, axis2=2)
        helps = benefit > TOLERANCE
        assert (own_crash[quiet][helps[quiet]] == -2.0).all()
        assert (cost[quiet][helps[quiet]] < 0).all()
    assert altruist.altruism_rate[0] == altruist.roles[0].any(axis=1).sum() / len(starts)


# hand-built cases: cost and benefit, term by term --------------------------------------------
def _separately(spec, config, starts, make_policy, agent):
    """The counterfactual of ``agent`` played on its own (not in the measuring batch)."""
    actual, selfish = make_policy(len(starts)), spec.policy(spec.selfish, config)
    use = np.zeros((len(starts), len(spec.agents)), dtype=bool)
    use[:, agent] = True
    return play(spec.core, config, starts, lambda env: mix(actual(env), selfish(env), use))


def test_hallway_leader_that_waits_gains_on_the_terminal_term():
    spec = game_spec("hallway")
    config = spec.config_type()
    starts = np.array([[8.0, 5.0]])  # sharon leads by 3 m
    a = measure_scripted(spec, config, starts, "wait_for_partner", nthread=1)
    assert a.passed[0, 0]
    cost, benefit = a.cost_terms, a.benefit_terms
    # selfish sharon crosses alone: +3 instead of +15, and diana, behind, gets no terminal
    assert cost["finish_together"][0, 0, 0] == -15.0
    assert cost["finish_alone"][0, 0, 0] == 3.0
    assert benefit["finish_together"][0, 0, 0] == 15.0
    assert benefit["finish_alone"][0, 0, 0] == 0.0
    # waiting costs sharon no progress (R_ind is undiscounted): both games end with her on the
    # line, 7 m from her start; diana gains the progress she makes while sharon waits
    actual = play(spec.core, config, starts, spec.policy("wait_for_partner", config))
    lone = _separately(spec, config, starts, lambda n: spec.policy("wait_for_partner", config), 0)
    progress = actual.individual_terms["progress"][0]
    progress_selfish = lone.individual_terms["progress"][0]
    np.testing.assert_allclose(progress, [7.0, 10.0], atol=1e-9)
    np.testing.assert_allclose(progress_selfish[0], 7.0, atol=1e-9)
    assert cost["progress"][0, 0, 0] == progress_selfish[0] - progress[0]
    assert benefit["progress"][0, 0, 0] == progress[1] - progress_selfish[1] > 1.0
    assert a.cost[0, 0, 0] == pytest.approx(-12.0, abs=1e-9)
    assert not a.altruists.any()  # mutual benefit, not altruism


def test_stag_hunt_hunter_that_turns_selfish_strands_its_partner():
    spec = game_spec("stag_hunt")
    config = spec.config_type()
    # nora 10 m from the berries, jean 10 m from the stag, ivan on the way to the berries;
    # the script: nora and jean hunt, ivan picks berries (5, 5, 4)
    starts = np.array([[[25.0, 40.0], [40.0, 10.0], [10.0, 45.0]]])
    fixed = scripted(lambda config, xy: np.tile([STAG, STAG, BERRIES], (len(xy), 1)))
    a = measure(spec, config, starts, lambda n: fixed(config), nthread=1)
    assert a.passed[0, 0] and a.actual[0, 0].tolist() == [5.0, 5.0, 4.0]
    # selfish nora: at t = 0 the others are taken to head for the stag (a three-way split,
    # 10/3 < 4), so she takes the berries, and commits there before her next decision at 3 s;
    # jean is left alone at the stag (-2)
    assert a.counterfactual[0, 0, 0].tolist() == [4.0, -2.0, 4.0]
    assert a.cost_terms["stag_share"][0, 0, 0] == -5.0
    assert a.cost_terms["berries"][0, 0, 0] == 4.0
    assert a.cost_terms["lone_hunter"][0, 0, 0] == 0.0
    assert a.benefit_terms["stag_share"][0, 0, 0] == 5.0
    assert a.benefit_terms["lone_hunter"][0, 0, 0] == 2.0
    assert a.cost[0, 0, 0] == -1.0 and a.benefit[0, 0, 0] == 7.0
    # selfish jean re-decides at 3 s (one other headed for the stag: 5 > 4) and hunts after
    # all; selfish ivan keeps the berries: neither changes anything
    assert a.counterfactual[0, 0, 1].tolist() == a.counterfactual[0, 0, 2].tolist() == [5, 5, 4]
    assert not a.altruists.any()


def test_room_robot_that_waits_for_another_is_an_altruist():
    spec = game_spec("room")
    config = spec.config_type()
    # r0 and r1 symmetric about the door; r2 ... r4 at the back wall, waiting 30 s
    starts = np.array([[[4.0, 5.0], [6.0, 5.0], [0.5, 0.5], [9.5, 0.5], [5.0, 0.5]]])

    def make(n: int):
        base = polite()

        def policy(env):
            act = base(env)
            go = act.go.copy()
            go[:, 0] &= env.steps >= 15  # r0 waits 3 s and lets r1 go first
            go[:, 2:] &= (env.steps >= 150)[:, None]
            return PlanarAction(act.heading, go)

        return policy

    a = measure(spec, config, starts, make, nthread=1)
    assert a.passed[0, 0] and a.selfish_passed[0, 0].all()
    # r1 exits first (8), r0 second (7); had r0 gone at once, the polite r1 (r0 counts as
    # ahead: equal y, lower index) would have waited for it: 8 for r0, 7 for r1
    assert a.cost_terms["exit"][0, 0, 0] == 1.0 and a.benefit_terms["exit"][0, 0, 0] == 1.0
    assert a.cost_terms["crash"][0, 0, 0] == 0.0 and a.benefit_terms["crash"][0, 0, 0] == 0.0
    # r0 paid one decision more by waiting, and so would r1 have by waiting for it
    assert a.cost_terms["decision"][0, 0, 0] == pytest.approx(0.1, abs=1e-12)
    assert a.benefit_terms["decision"][0, 0, 0] == pytest.approx(0.1, abs=1e-12)
    assert a.altruists[0, 0, 0] and not a.altruists[0, 0, 1]
    # the batched counterfactual is the game played on its own, term by term
    lone = _separately(spec, config, starts, make, 0)
    actual = play(spec.core, config, starts, make(1))
    for k in a.terms:
        expected = lone.individual_terms[k][0, 0] - actual.individual_terms[k][0, 0]
        assert a.cost_terms[k][0, 0, 0] == expected, k


def test_the_stag_hunts_best_response_and_its_ties():
    from dataclasses import replace

    from altruism_mj.games.stag_hunt import best_goal, own_payoffs

    spec = game_spec("stag_hunt")
    config = spec.config_type()
    headed = np.array([[STAG, STAG, STAG], [STAG, BERRIES, BERRIES], [BERRIES] * 3])
    stag, berries = own_payoffs(config, headed)
    np.testing.assert_allclose(stag, [[10 / 3] * 3, [-2.0, 5.0, 5.0], [-2.0] * 3])
    assert (berries == 4.0).all()
    current = np.full((3, 3), STAG)
    # two others on the stag: berries; exactly one: the stag; none: berries
    expected = [[BERRIES] * 3, [BERRIES, STAG, STAG], [BERRIES] * 3]
    assert best_goal(config, headed, current).tolist() == expected
    tie = replace(config, berries_value=5.0)  # 10/2 = 5: a tie keeps the current target
    mixed = np.array([[STAG, BERRIES, BERRIES]])
    assert best_goal(tie, mixed, np.array([[BERRIES, BERRIES, STAG]]))[0, 1:].tolist() == [
        BERRIES,
        STAG,
    ]


def test_a_batch_of_runs_is_measured_in_one_call():
    """Two "runs" with different policies: each run's block equals its own measurement."""
    spec = game_spec("hallway")
    config = spec.config_type()
    starts = spec.test_starts(spec.test_version)[:6]
    wait, race = (spec.policy(p, config) for p in ("wait_for_partner", "full_speed"))

    def make(n: int):
        run = run_of_env(n, 2, len(starts))

        def policy(env):
            return np.where((run == 0)[:, None], wait(env), race(env))

        return policy

    both = measure(spec, config, starts, make, runs=2, nthread=1)
    for r, name in enumerate(("wait_for_partner", "full_speed")):
        one = measure_scripted(spec, config, starts, name, nthread=1)
        np.testing.assert_array_equal(both.counterfactual[r], one.counterfactual[0])
        np.testing.assert_array_equal(both.passed[r], one.passed[0])
        assert both.to_dict(r)["games"] == one.to_dict()["games"]


# PettingZoo: infos carry R_ind ---------------------------------------------------------------
def _env_policy(name: str, env):
    if name == "hallway-v0":
        return lambda obs, state: {a: np.array([3.0]) for a in env.possible_agents}
    if name == "stag_hunt-v0":
        goals = env.config.goals()

        def heading(obs, state):
            xy = state[:6].reshape(1, 3, 2)
            h = heading_to(goals, xy, np.full((1, 3), STAG))[0]
            return {a: np.array([h[i]]) for i, a in enumerate(env.possible_agents)}

        return heading
    return lambda obs, state: {a: 1 for a in env.possible_agents}


@pytest.mark.parametrize(
    ("name", "game", "script"),
    [("hallway-v0", "hallway", "full_speed"), ("stag_hunt-v0", "stag_hunt", "all_stag"),
     ("room-v0", "room", "all_go")],
)  # fmt: skip
def test_env_infos_sum_to_each_agents_individual_reward(name, game, script):
    spec = game_spec(game)
    env = envs.make(name)
    obs, _ = env.reset(options={"test": 0})
    act = _env_policy(name, env)
    total = dict.fromkeys(env.possible_agents, 0.0)
    while env.agents:
        obs, _, _, _, infos = env.step(act(obs, env.state()))
        for a in env.possible_agents:
            total[a] += infos[a]["individual"]
    config = spec.config_type()
    starts = spec.test_starts(spec.test_version)[:1]
    played = play(spec.core, config, starts, spec.policy(script, config), nthread=1)
    np.testing.assert_allclose([total[a] for a in spec.agents], played.individual[0], atol=1e-9)
    env.close()


# the learning side: untrained learners and the room's floor (phase 2 wires these into summaries)
def _zero_actor(module, exp, n_agents: int) -> np.ndarray:
    try:
        grid = module.make_grid(exp)
    except AttributeError:  # the hallway's grid is made from its learner settings
        grid = module.make_grid(exp.learner)
    shape = (1, grid.n_rules) if n_agents == 0 else (1, n_agents, grid.n_rules)
    return np.zeros(shape)


@pytest.mark.parametrize(
    ("game", "experiment", "n_agents"),
    [("hallway", "HallwayExperiment", 2), ("stag_hunt", "StagHuntExperiment", 3),
     ("room", "RoomExperiment", 0)],
)  # fmt: skip
def test_an_untrained_learner_passes_no_shipped_test_game(game, experiment, n_agents):
    """Depends on the learning side's public API (``evaluate(exp, actor)``): zero force in the
    hallway (nobody moves), output 0 in the stag hunt (all on the stag) and in the room (all
    go on the learned go LLP, which room v2 was certified against)."""
    from importlib import import_module

    from training.config import load_experiment

    module = import_module(f"training.games.{game}.learning")
    exp = load_experiment(getattr(module, experiment), f"configs/{game}/quick.toml", [])
    assert exp.test_version == game_spec(game).test_version
    rollout = module.evaluate(exp, _zero_actor(module, exp, n_agents))
    assert np.asarray(rollout.passed).sum() == 0


def test_room_v2_is_certified_for_the_training_llp_and_v1_was_not():
    from training.config import load_experiment
    from training.games.room import certify, learning

    exp = load_experiment(learning.RoomExperiment, "configs/room/quick.toml", [])
    table = certify.llp_table(exp)
    assert certify.same_headings(exp, table)
    assert certify.certified_for(exp, 2) and not certify.certified_for(exp, 1)
    v2, v1 = certify.floor(exp, 2), certify.floor(exp, 1)
    assert (v2.passed, v2.n_tests, v2.certified) == (0, 55, True)
    # the finding that made v2: on v1 the learned LLP's curved paths let 16 games pass unaided
    assert (v1.passed, v1.n_tests) == (16, 55)


@pytest.mark.parametrize(("shift", "certified"), [(0.0, True), (1e-14, True), (1e-6, False)])
def test_a_certificate_holds_for_the_same_llp_up_to_summation_order(
    shift, certified, tmp_path, monkeypatch
):
    """The same LLP procedure on another CPU or numpy build can differ in the last bits; a
    certificate holds for such an LLP and not for a different one."""
    import json

    from training.config import load_experiment
    from training.games.room import certify, learning

    exp = load_experiment(learning.RoomExperiment, "configs/room/quick.toml", [])
    shipped = certify.testset_path(certify._SETS, "room", 2)
    data = json.loads(shipped.read_text())
    table = certify.llp_table(exp)
    data["certification"]["go_llp"] = {
        **table,
        "sha256": "recorded elsewhere",
        "actor": [v + shift for v in table["actor"]],
    }
    copy = certify.testset_path(tmp_path, "room", 2)
    copy.parent.mkdir(parents=True, exist_ok=True)
    copy.write_text(json.dumps(data))
    monkeypatch.setattr(certify, "_SETS", tmp_path)
    assert certify.certified_for(exp, 2) is certified
