"""Steps per CPU second of one batch training at the quick config (one MuJoCo thread)."""
import sys, time
from dataclasses import replace
import numpy as np
import altruism_mj  # noqa
from training.games import get_game
from training.bench.game import bench_game, read_experiment
from training.bench.workers import prepare
name, batch, episodes = sys.argv[1], int(sys.argv[2]), int(sys.argv[3])
g = bench_game(name); exp, _ = read_experiment(g, "quick")
exp = replace(exp, train=replace(exp.train, episodes=episodes, threads=1))
learning = get_game(name)
prepare(learning, exp)
genes = [{k: float(getattr(exp.hyper, k)) for k in learning.genes}] * batch
t0 = time.process_time()
tr = learning.train(exp, genes, np.random.SeedSequence(1).spawn(batch))
cpu = time.process_time() - t0
print(f"{name} batch {batch}: {tr.env_steps/cpu/1e3:.1f} k steps/CPU-s ({cpu:.1f} s, wall {tr.wall_seconds:.1f})")
