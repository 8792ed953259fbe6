"""The naive baselines of ``altruism-mj bench``: the trainer a user would write first, per game.

``training.bench.naive.<game>`` is found by the game's name and offers
``train_naive(exp, seconds, seed) -> {"physics_steps", "seconds", ...}``: one environment at a
time, dense over all K^n rules, the same scene, rules and learning maths as the package
(``tests/test_bench.py`` checks them step by step). A game without such a module has no naive
column. Each runs alone as ``python -m training.bench.naive.<game> --seconds 10``.
"""
