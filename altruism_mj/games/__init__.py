"""The games: one package each (batched core, test set, PettingZoo env, scripted policies)."""
