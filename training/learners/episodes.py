"""The trainers' bookkeeping as compiled kernels: episode ends, and who decides.

Why: at the hallway's batch of 16 races about one control step in six ends a race somewhere,
and booking it in numpy (fancy-indexed writes of its outcome and length, the next episode,
which runs are done, which games restart) cost about 15 us a time, more than the learner's
whole control step. :func:`end_episodes` does the same in one pass over the games. The numpy
bookkeeping of the reference loop (``train_flat``'s ``end_games``) stays the reference: both
loops give the same training bit for bit (``tests/test_fused_step.py``).

The hierarchical trainer's runs play several games side by side, each game taking its run's
next episode when it ends: :func:`end_games` books that, against the numpy bookkeeping it
replaces (``hierarchical_trainer.end_games``, ``tests/test_fused_hierarchical.py``), and
:func:`deciding_slots` finds the agents whose HLP decides at a control step, which the numpy
loop does in five calls.
"""

from __future__ import annotations

import numpy as np

from altruism_mj.kernels import kernel


@kernel
def end_episodes(
    terminated: np.ndarray,
    truncated: np.ndarray,
    game_success: np.ndarray,
    steps: np.ndarray,
    episodes: int,
    episode: np.ndarray,
    success: np.ndarray,
    episode_steps: np.ndarray,
    active: np.ndarray,
    restart: np.ndarray,
) -> tuple[int, int, bool]:
    """Book the games that ended (``terminated`` or ``truncated``, one game per run): their
    ``game_success`` and ``steps`` into ``success`` and ``episode_steps`` (runs, episodes) at
    their ``episode``, which advances; a run past its last of ``episodes`` becomes inactive,
    the others are written to ``restart``, in order.

    Returns (games ended, games restarting, whether some run finished its last episode).
    """
    ended, restarting, runs_done = 0, 0, False
    for g in range(terminated.shape[0]):
        if terminated[g] or truncated[g]:
            k = episode[g]
            success[g, k] = game_success[g]
            episode_steps[g, k] = steps[g]
            episode[g] = k + 1
            ended += 1
            if k + 1 < episodes:
                restart[restarting] = g
                restarting += 1
            else:
                active[g] = False
                runs_done = True
    return ended, restarting, runs_done


@kernel
def end_games(
    terminated: np.ndarray,
    truncated: np.ndarray,
    game_success: np.ndarray,
    steps: np.ndarray,
    episodes: int,
    run_of_env: np.ndarray,
    episode_of_env: np.ndarray,
    next_start: np.ndarray,
    success: np.ndarray,
    episode_steps: np.ndarray,
    live: np.ndarray,
    restart: np.ndarray,
    restart_run: np.ndarray,
    restart_episode: np.ndarray,
) -> tuple[int, int, bool]:
    """Book the games that ended (``terminated`` or ``truncated``, (n_envs,)): their
    ``game_success`` and ``steps`` into ``success`` and ``episode_steps`` (runs, episodes) at
    their run (``run_of_env``) and ``episode_of_env``. Each takes its run's next episode
    (``next_start``, which advances), the games of a run in game order; a game past the run's
    last of ``episodes`` is no longer ``live``, the others are written to ``restart`` with
    their run and new episode, in game order (``episode_of_env`` updated).

    Returns (games ended, games restarting, whether some game stopped for good).
    """
    ended, restarting, stopped = 0, 0, False
    for g in range(terminated.shape[0]):
        if terminated[g] or truncated[g]:
            r, k = run_of_env[g], episode_of_env[g]
            success[r, k] = game_success[g]
            episode_steps[r, k] = steps[g]
            ended += 1
            index = next_start[r]
            next_start[r] = index + 1
            if index < episodes:
                restart[restarting] = g
                restart_run[restarting] = r
                restart_episode[restarting] = index
                episode_of_env[g] = index
                restarting += 1
            else:
                live[g] = False
                stopped = True
    return ended, restarting, stopped


@kernel
def deciding_slots(
    steps: np.ndarray,
    decision_steps: int,
    live: np.ndarray,
    free: np.ndarray,
    deciding: np.ndarray,
) -> int:
    """``deciding`` (n_envs * agents,): the agents ``free`` (n_envs, agents) to decide in the
    ``live`` games at a decision (``steps`` a multiple of ``decision_steps``); returns how
    many decide. The numpy loop's ``(live & due)[:, None] & free``, raveled."""
    n_envs, agents = free.shape
    count = 0
    for e in range(n_envs):
        due = live[e] and steps[e] % decision_steps == 0
        for a in range(agents):
            decides = due and free[e, a]
            deciding[e * agents + a] = decides
            count += 1 if decides else 0
    return count


def compile_all() -> None:
    """Compile (or load from the disk cache) the kernels for their signatures."""
    b, i = np.zeros(1, dtype=np.bool_), np.zeros(1, dtype=np.int64)
    end_episodes(b, b, b, i, 1, i, b.reshape(1, 1), i.reshape(1, 1), b, i)
    end_games(b, b, b, i, 1, i, i, i, b.reshape(1, 1), i.reshape(1, 1), b, i, i, i)
    deciding_slots(i, 1, b, b.reshape(1, 1), b)
