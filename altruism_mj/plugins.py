"""Entry points: other packages extend altruism-mj (games, robots) without editing it."""

from __future__ import annotations

import os
from collections.abc import Callable
from importlib import import_module
from importlib.metadata import entry_points
from typing import Any, Generic, TypeVar

from altruism_mj.errors import ConfigError

#: Modules to import before the registries are read, comma-separated: a package that is not
#: installed (an example folder, a script's own game) registers itself when imported.
PLUGINS_VARIABLE = "ALTRUISM_MJ_PLUGINS"
_LOADED: set[str] = set()


def plugin_modules() -> list[str]:
    """The modules named in ``$ALTRUISM_MJ_PLUGINS``, in order."""
    return [n.strip() for n in os.environ.get(PLUGINS_VARIABLE, "").split(",") if n.strip()]


def import_plugins(names: list[str] | None = None, source: str = PLUGINS_VARIABLE) -> None:
    """Import plugin modules (default: ``$ALTRUISM_MJ_PLUGINS``); each registers what it adds.

    A run folder records the plugins it was made with and imports them again when it is
    opened, so ``report``, ``evaluate`` and ``--resume`` work without the variable.
    """
    for name in plugin_modules() if names is None else names:
        try:
            import_module(name)
        except ImportError as err:
            raise ConfigError(f"{source}: cannot import plugin '{name}' ({err})") from None


def load_entry_points(group: str, accept: Callable[[Any], bool] | None = None) -> None:
    """Load every ``group`` entry point once per process; each registers what it adds.

    An entry point's object is either something ``accept`` takes (a game's spec, say; ``accept``
    registers it and returns True) or a callable taking no arguments that registers what it
    adds. The group is marked loaded before its entry points run, so one that uses the
    registry it extends (``envs.make`` in a plugin, say) does not load the group again.
    """
    if group in _LOADED:
        return
    _LOADED.add(group)
    import_plugins()
    for entry in entry_points(group=group):
        try:
            obj = entry.load()
        except Exception as err:  # a broken plugin is named in one line, not a traceback
            raise ConfigError(
                f"entry point '{entry.name} = {entry.value}' ({group}) cannot be loaded: "
                f"{type(err).__name__}: {err}"
            ) from err
        if accept is None or not accept(obj):
            obj()


T = TypeVar("T")


class Registry(Generic[T]):
    """Named objects of one type, filled from an entry-point group on first read.

    An entry point's object may be one of them (registered as it is) or a callable that
    registers what it adds; :meth:`register` adds one by hand. Both registries of games, the
    benchmark's specs and the learning side's entries, are one of these.
    """

    def __init__(self, group: str, kind: type[T], what: str = "game"):
        self.group, self.kind, self.what = group, kind, what
        self.entries: dict[str, T] = {}

    def register(self, item: T) -> T:
        """Add (or replace) ``item`` under its ``name``; returns it."""
        self.entries[item.name] = item  # type: ignore[attr-defined]
        return item

    def _accept(self, obj: object) -> bool:
        if isinstance(obj, self.kind):
            self.register(obj)
            return True
        return False

    def load(self) -> None:
        load_entry_points(self.group, self._accept)

    def get(self, name: str) -> T:
        """The entry ``name``; a one-line error lists the ones there are."""
        self.load()
        try:
            return self.entries[name]
        except KeyError:
            hint = (
                ""
                if self.entries
                else f" (no {self.what} is registered: is altruism-mj installed?)"
            )
            raise ConfigError(
                f"unknown {self.what} '{name}' (available: {', '.join(sorted(self.entries))}){hint}"
            ) from None

    def names(self) -> list[str]:
        self.load()
        return sorted(self.entries)
