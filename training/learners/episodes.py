"""The flat trainer's episode bookkeeping as one compiled kernel.

Why: at the hallway's batch of 16 races about one control step in six ends a race somewhere,
and booking it in numpy (fancy-indexed writes of its outcome and length, the next episode,
which runs are done, which games restart) cost about 15 us a time, more than the learner's
whole control step. :func:`end_episodes` does the same in one pass over the games. The numpy
bookkeeping of the reference loop (``train_flat``'s ``end_games``) stays the reference: both
loops give the same training bit for bit (``tests/test_fused_step.py``).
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


def compile_all() -> None:
    """Compile (or load from the disk cache) the kernel for its signature."""
    b, i = np.zeros(1, dtype=np.bool_), np.zeros(1, dtype=np.int64)
    end_episodes(b, b, b, i, 1, i, b.reshape(1, 1), i.reshape(1, 1), b, i)
