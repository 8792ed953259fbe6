"""Entry points: other packages extend altruism-mj (games, robots) without editing it."""

from __future__ import annotations

from importlib.metadata import entry_points

_LOADED: set[str] = set()


def load_entry_points(group: str) -> None:
    """Call every ``group`` entry point once per process; each registers what it adds.

    The group is marked loaded before its entry points run, so one that uses the registry
    it extends (``envs.make`` in a plugin, say) does not load the group again.
    """
    if group in _LOADED:
        return
    _LOADED.add(group)
    for entry in entry_points(group=group):
        entry.load()()
