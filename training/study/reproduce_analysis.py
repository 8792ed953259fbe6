"""What a reproduction reads out of its run folders: study statistics, comparisons, weights and
each game's own measures of the test games (replayed from the saved weights).

Nothing here trains. A study's statistics are its repeat folder's ``summary.json`` as written;
a comparison is :func:`training.study.stats.compare` (what ``altruism-mj compare`` prints) of two
folders' ``results.jsonl``; the game measures replay the fixed test games greedily with every
run's saved actor, so they are the same numbers on every read.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from training.games import GameLearning
from training.run.folder import RunFolder
from training.run.report import mean_actor_weights
from training.study.stats import compare

#: the statistics of a repeat summary that the document quotes
STAT_KEYS = ("runs", "mean", "median", "iqm", "iqr", "min", "p05", "max", "below_0_8", "std")
#: runs replayed at a time (a recorded room rollout of 50 runs would not fit in memory)
REPLAY_CHUNK = 4
#: the comparisons' bootstrap seed: ``altruism-mj compare``'s default, so that it prints the same
COMPARE_SEED = 0


def study_scores(folder: RunFolder) -> list[float]:
    return [r["fitness"] for r in sorted(folder.records(), key=lambda r: r["run"])]


def study_stats(folder: RunFolder) -> dict[str, Any]:
    """The repeat summary's statistics (as written by the study), flattened for tables."""
    summary = folder.summary()
    stats = {k: summary[k] for k in STAT_KEYS}
    for name in ("iqm_ci95", "mean_ci95"):
        ci = summary[name]
        stats[f"{name}_low"], stats[f"{name}_high"] = ci["low"], ci["high"]
        stats[f"{name}_method"] = ci["method"]
    stats["iqr_interpolation"] = summary["iqr_interpolation"]
    stats["n_tests"] = summary["n_tests"]
    return stats


def histogram(scores: list[float], n_tests: int) -> list[int]:
    """Runs per achievable score k / n_tests (the repeat histogram's bins)."""
    k = np.rint(np.asarray(scores) * n_tests).astype(int)
    return [int(c) for c in np.bincount(k, minlength=n_tests + 1)]


def comparison(a: RunFolder, b: RunFolder) -> dict[str, Any]:
    """``altruism-mj compare A B``: P(A > B), both IQMs with their CIs, and whether they overlap."""
    result = compare(study_scores(a), study_scores(b), seed=COMPARE_SEED)
    out: dict[str, Any] = {"p_a_gt_b": result["probability_of_improvement"]}
    for side in ("a", "b"):
        s = result[side]
        out[f"{side}_runs"] = s["runs"]
        out[f"{side}_mean"] = s["mean"]
        out[f"{side}_iqm"] = s["iqm"]
        out[f"{side}_iqm_ci95_low"] = s["iqm_ci95"]["low"]
        out[f"{side}_iqm_ci95_high"] = s["iqm_ci95"]["high"]
    out["iqm_ci_overlap"] = bool(result["iqm_ci_overlap"])
    return out


def actors(folder: RunFolder) -> np.ndarray:
    """Every run's saved actor, stacked (runs, ...)."""
    runs = sorted(r["run"] for r in folder.records())
    return np.stack([folder.run_actor(r) for r in runs])


def agent_weights(game: GameLearning, actor: np.ndarray) -> dict[str, Any]:
    """Mean actor weight per agent (``report``'s table: over the rules learning touched), then
    mean and std over runs. One shared HLP (the room: actor (runs, n_rules)) is one column."""
    per_agent = actor if actor.ndim == 3 else actor[:, None, :]
    weights = mean_actor_weights(per_agent)  # (runs, agents)
    columns = list(game.agents) if weights.shape[1] == len(game.agents) else ["shared HLP"]
    return {
        "columns": columns,
        "mean": [float(v) for v in weights.mean(axis=0)],
        "std": [float(v) for v in weights.std(axis=0)],
    }


def flat_scalars(block: Any, prefix: str = "", limit: int = 60) -> dict[str, Any]:
    """The scalar leaves of a nested block as ``a.b.c`` -> value (lists are left out)."""
    out: dict[str, Any] = {}

    def walk(value: Any, name: str) -> None:
        if len(out) >= limit:
            return
        if isinstance(value, dict):
            for k, v in value.items():
                walk(v, f"{name}.{k}" if name else str(k))
        elif isinstance(value, str):
            if "|" not in value and "\n" not in value:  # a table cell cannot hold them
                out[name] = value
        elif isinstance(value, bool | int | float) or value is None:
            out[name] = value

    walk(block, prefix)
    return out


# --- each game's own measures of its test games ------------------------------------------------


def game_measures(game: GameLearning, folder: RunFolder) -> dict[str, Any]:
    """The game's own measures of a study's test games, or {} for a game without any here."""
    measure = {"hallway": hallway_measures, "stag_hunt": stag_measures, "room": room_measures}
    fn = measure.get(game.name)
    return {} if fn is None else fn(game, folder.experiment, actors(folder))


def hallway_measures(game: GameLearning, exp: Any, actor: np.ndarray) -> dict[str, Any]:
    """Final gap between the agents (m) and the first crossing's time, over every test game.

    The games are played again through :func:`altruism_mj.play.play` with the greedy policy
    (the test evaluation's own path), which keeps each game's final positions: the gap is
    ``|x_sharon - x_diana|`` at the end of the control step in which the first agent crossed
    (or at 80 s); the finish time is that step's end, so it has the control period's resolution.
    """
    from altruism_mj.play import play

    spec = game.game_spec()
    assert spec is not None and game.greedy is not None
    starts = spec.test_starts(exp.test_version)
    n_tests = len(starts)
    gaps, times, crossed, passed = [], [], [], []
    for lo in range(0, len(actor), REPLAY_CHUNK):
        chunk = actor[lo : lo + REPLAY_CHUNK]
        policy = game.greedy(exp, np.repeat(chunk, n_tests, axis=0))
        played = play(spec.core, exp.game, np.tile(starts, (len(chunk), 1)), policy)
        final = played.outcome["final_position"]
        gaps.append(np.abs(final[:, 0] - final[:, 1]))
        crossed.append(final.max(axis=1) >= exp.game.hall_length)
        times.append(played.steps * exp.game.control_period)
        passed.append(played.success)
    gap, crossed_a = np.concatenate(gaps), np.concatenate(crossed)
    finish = np.concatenate(times)[crossed_a]
    return {
        "mean_final_gap_m": float(gap.mean()),
        "median_final_gap_m": float(np.median(gap)),
        "crossed_fraction": float(crossed_a.mean()),
        "mean_finish_time_s": float(finish.mean()) if finish.size else None,
        "passed_fraction": float(np.concatenate(passed).mean()),
        "games": int(gap.size),
    }


def stag_measures(game: GameLearning, exp: Any, actor: np.ndarray) -> dict[str, Any]:
    """Which goal each agent commits to, as a fraction of all test games of all runs."""
    from altruism_mj.games.stag_hunt import BERRIES, NONE, STAG

    committed = np.concatenate(
        [
            game.evaluate(exp, actor[lo : lo + REPLAY_CHUNK]).committed
            for lo in range(0, len(actor), REPLAY_CHUNK)
        ]
    ).reshape(-1, len(game.agents))
    goals = {"stag": STAG, "berries": BERRIES, "none": NONE}
    return {
        "goal_fraction": {
            agent: {name: float((committed[:, a] == code).mean()) for name, code in goals.items()}
            for a, agent in enumerate(game.agents)
        },
        "games": int(committed.shape[0]),
    }


def room_measures(game: GameLearning, exp: Any, actor: np.ndarray) -> dict[str, Any]:
    """Crashes, exits, exit order and who waits, with robots ranked by their start distance to
    the door (rank 1 = nearest); "waits" is: chose stop at least once while in the room."""
    from altruism_mj.games.room.core import DOOR

    spec = game.game_spec()
    assert spec is not None
    starts = spec.test_starts(exp.test_version)  # (n_tests, 5, 2)
    rank = np.argsort(np.argsort(np.linalg.norm(starts - DOOR, axis=-1), axis=1), axis=1)
    crashed, exit_rank, waited = [], [], []
    for lo in range(0, len(actor), REPLAY_CHUNK):
        rollout = game.evaluate(exp, actor[lo : lo + REPLAY_CHUNK], record=True)
        crashed.append(rollout.crash_step >= 0)
        exit_rank.append(rollout.exit_rank)
        waited.append(np.nan_to_num(rollout.go, nan=1.0).min(axis=2) == 0)
    crash, exits, wait = (np.concatenate(x) for x in (crashed, exit_rank, waited))
    n_robots = crash.shape[-1]
    by_rank = np.broadcast_to(rank, crash.shape)
    wait_by_rank, exit_pos_by_rank = [], []
    for k in range(n_robots):
        at = by_rank == k
        wait_by_rank.append(float(wait[at].mean()))
        out = exits[at]
        out = out[out >= 0]
        exit_pos_by_rank.append(float(out.mean() + 1) if out.size else None)
    return {
        "crashed_per_game": float(crash.sum(axis=-1).mean()),
        "games_with_crash": float(crash.any(axis=-1).mean()),
        "exited_per_game": float((exits >= 0).sum(axis=-1).mean()),
        "waits_by_start_rank": wait_by_rank,
        "exit_position_by_start_rank": exit_pos_by_rank,
        "games": int(crash.shape[0] * crash.shape[1]),
    }
