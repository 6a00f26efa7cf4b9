"""The method registry: the learning methods the harness can build by name, and where each fits.

The harness knows no method of its own beyond two references (``bbr``, the environment's
heuristic policy, and ``random``). Every other method registers itself:

* a package declares an entry point in the group ``robo_arena.methods`` (in its
  ``pyproject.toml``: ``[project.entry-points."robo_arena.methods"]``, ``mine =
  "my_package.registration:register"``) naming a function that takes no argument and calls
  :func:`register_method` once per method, the way Gymnasium loads plugin environments. The
  registry calls every such function the first time a method is looked up, in every process
  (so grid workers find the same methods); this repository's own methods come in that way,
  from :func:`baselines.registration.register`;
* code that runs before the grid (a script, a notebook) may call :func:`register_method`
  directly; worker processes of the ``process`` executor inherit what was registered before
  they started, those of ``dask`` only what entry points register.

A method declares the environments it trains on (``envs``: the task's ``env_module``, e.g.
``"robo_arena.race_v0"``; ``None`` for any) and, where it drives only some of an environment's
settings, rules on them (``drives``: :func:`robo_arena.bench.method_fit.drives`, e.g. the
sensors its network reads, checked against what the task fixes and lets a method choose);
:func:`check_method` refuses a method on a task it does not fit before any work starts, naming
why, the tasks it fits and the methods that fit the task, and ``robo-arena list`` shows them.
"""

from __future__ import annotations

import importlib
import re
import warnings
from collections.abc import Callable, Iterable, Iterator, MutableMapping
from dataclasses import dataclass
from importlib.metadata import entry_points
from typing import TYPE_CHECKING, Any

from robo_arena.bench.method_fit import DrivesRule
from robo_arena.bench.reference_methods import (
    ANY_ENVIRONMENT_WITH_A_HEURISTIC,
    BBR_DRIVES,
    BBRMethod,
    RandomMethod,
)
from robo_arena.bench.tasks import TASKS, Task, get_task
from robo_arena.errors import UserError

if TYPE_CHECKING:
    from robo_arena.bench.methods import Method

ENTRY_POINT_GROUP = "robo_arena.methods"
NAME_PATTERN = re.compile(r"[a-z0-9][a-z0-9._+-]*")
"""What a method name may be: lower-case letters, digits, ``.``, ``_``, ``-`` and ``+`` (an
ablation's one deviation: ``ga-seed003-paper+elite``; names become
parts of run records and report rows), starting with a letter or digit."""


@dataclass(frozen=True)
class MethodEntry:
    """One registered method.

    * ``factory``: builds the method (zero arguments), inside whichever process runs the run.
    * ``envs``: the environment modules (``Task.env_module``) it trains on; ``None``: any.
    * ``tasks_only``: the task ids it trains on, for a method that fits only some tasks of its
      environments (its choices of the environment's arguments are not tunable in the others);
      ``None``: every task of ``envs``.
    * ``drives``: rules on the environment settings it can drive (a task must offer a value of
      each: :class:`~robo_arena.bench.method_fit.DrivesRule`); empty: any.
    * ``description``: one line for ``robo-arena list``.
    * ``origin``: who registered it (the harness, an entry point, a direct call).
    """

    name: str
    factory: Callable[[], Method]
    envs: tuple[str, ...] | None = None
    tasks_only: tuple[str, ...] | None = None
    description: str = ""
    origin: str = "register_method"
    drives: tuple[DrivesRule, ...] = ()

    def misfit(self, task: Task) -> str | None:
        """Why the method does not train on ``task`` (its environment, its id if ``tasks_only``
        -- a variant such as ``race-clean-laps-v0[target=1]`` counts as its task -- and the
        settings its ``drives`` rules need), or None where it does."""
        if self.envs is not None and task.env_module not in self.envs:
            return f"environment {task.env_module}"
        if self.tasks_only is not None and task.id.split("[", 1)[0] not in self.tasks_only:
            return f"it trains only on {', '.join(self.tasks_only)}"
        reasons = [reason for rule in self.drives if (reason := rule.misfit(task))]
        return "; ".join(reasons) or None

    def fits(self, task: Task) -> bool:
        """Whether the method trains on ``task`` (:meth:`misfit` finds nothing)."""
        return self.misfit(task) is None

    def tasks(self, tasks: Iterable[Task] | None = None) -> list[str]:
        """Ids of the registered tasks (or of ``tasks``) the method fits."""
        return [task.id for task in (TASKS.values() if tasks is None else tasks) if self.fits(task)]


def _names(method: str, argument: str, names: Iterable[str] | None, allowed: str) -> tuple[str, ...] | None:
    """``names`` as a non-empty tuple of non-empty strings (a lone string is one name), or None."""
    if names is None:
        return None
    names = (names,) if isinstance(names, str) else tuple(names)
    if not names or not all(isinstance(item, str) and item for item in names):
        raise UserError(f"method {method!r}: {argument}={names!r} is not allowed; allowed: None (no "
                        f"restriction) or {allowed}")
    return names


class MethodRegistry:
    """Methods by name: the harness's references, then whatever the entry points of ``group``
    register (loaded once, on first use)."""

    def __init__(self, group: str = ENTRY_POINT_GROUP):
        self.group = group
        self._entries: dict[str, MethodEntry] = {}
        self._plugins_loaded = False
        self._loading: str | None = None  # the entry point whose function is running

    def register(self, name: str, factory: Callable[[], Method], *, envs: Iterable[str] | None = None,
                 tasks: Iterable[str] | None = None, description: str = "", replace: bool = False,
                 origin: str | None = None, drives: Iterable[DrivesRule] = ()) -> MethodEntry:
        """Register ``factory`` as method ``name``; a name that is taken is refused unless ``replace``.
        ``origin`` says who registers it (default: the entry point being loaded, or a direct call)."""
        if not isinstance(name, str) or not NAME_PATTERN.fullmatch(name):
            raise UserError(f"method name {name!r} is not allowed; allowed: lower-case letters, digits, "
                            "'.', '_', '-' and '+', starting with a letter or digit")
        if not callable(factory):
            raise UserError(f"method {name!r}: factory {factory!r} is not callable; allowed: a callable "
                            "that takes no argument and returns the method")
        envs = _names(name, "envs", envs, "environment module names such as 'robo_arena.race_v0'")
        tasks = _names(name, "tasks", tasks, "task ids such as 'race-clean-laps-v0'")
        drives = (drives,) if isinstance(drives, DrivesRule) else tuple(drives)
        if not all(isinstance(rule, DrivesRule) for rule in drives):
            raise UserError(f"method {name!r}: drives={drives!r} is not allowed; allowed: rules made by "
                            "robo_arena.bench.method_fit.drives(env_module, setting=(values...))")
        if name in self._entries and not replace:
            raise UserError(f"method {name!r} is already registered (by {self._entries[name].origin}); "
                            "pass replace=True to replace it")
        entry = MethodEntry(name, factory, envs, tasks, description, origin or self._loading or "register_method",
                            drives)
        self._entries[name] = entry
        return entry

    def unregister(self, name: str) -> None:
        self._entries.pop(name, None)

    def load_plugins(self, *, reload: bool = False) -> None:
        """Call the function of every entry point in ``group`` (once; again with ``reload``, which
        first forgets what entry points registered). A plugin that fails to load is skipped with a
        warning that names it, so one broken package does not hide every other method."""
        if self._plugins_loaded and not reload:
            return
        if reload:
            for name in [name for name, entry in self._entries.items() if entry.origin.startswith("entry point")]:
                del self._entries[name]
        self._plugins_loaded = True
        for point in sorted(entry_points(group=self.group), key=lambda point: point.name):
            self._loading = f"entry point {point.name} = {point.value}"
            try:
                point.load()()
            except Exception as error:  # noqa: BLE001  (any plugin failure: warn, keep the others)
                warnings.warn(f"{self.group} {self._loading} failed and was skipped: {error!r}", stacklevel=2)
            finally:
                self._loading = None

    def entries(self) -> dict[str, MethodEntry]:
        """Every registered method by name (sorted)."""
        self.load_plugins()
        return dict(sorted(self._entries.items()))

    def entry(self, name: str) -> MethodEntry:
        """The entry of method ``name``; UserError naming the known methods otherwise."""
        entries = self.entries()
        if name not in entries:
            known = ", ".join(entries) or "none"
            hint = "" if entries.keys() - {"bbr", "random"} else (
                f" (no package registers methods through the {self.group!r} entry points: is this "
                "repository installed, `pip install -e .`?)")
            raise UserError(f"unknown method {name!r}; known methods: {known}{hint}")
        return entries[name]

    def check(self, name: str, task: Task | str | None = None) -> MethodEntry:
        """UserError unless ``name`` is registered and (given ``task``, a Task or a task id) fits the
        task; the message names why not, the tasks the method fits and the methods that fit the
        task."""
        entry = self.entry(name)
        if task is None:
            return entry
        if isinstance(task, str):
            task = get_task(task)
        reason = entry.misfit(task)
        if reason is not None:
            fitting = [other for other, candidate in self.entries().items() if candidate.fits(task)]
            raise UserError(
                f"method {name!r} does not train on task {task.id} ({reason}); "
                f"{name} fits: {', '.join(entry.tasks()) or 'no registered task'}; methods for {task.id}: "
                f"{', '.join(fitting) or 'none'}")
        return entry

    def make(self, name: str) -> Method:
        return self.entry(name).factory()


REGISTRY = MethodRegistry()
REGISTRY.register("bbr", BBRMethod, envs=ANY_ENVIRONMENT_WITH_A_HEURISTIC, origin="robo_arena.bench", drives=BBR_DRIVES,
                  description="the environment's heuristic policy (hand-coded BBR): nothing to learn, a cost floor")
REGISTRY.register("random", RandomMethod, envs=("robo_arena.race_v0",), origin="robo_arena.bench",
                  description="uniformly random actions, 8 cars at once: the floor every method should beat")


def register_method(name: str, factory: Callable[[], Method], *, envs: Iterable[str] | None = None,
                    tasks: Iterable[str] | None = None, description: str = "", replace: bool = False,
                    drives: Iterable[DrivesRule] = ()) -> MethodEntry:
    """Register ``factory`` (no arguments -> a :class:`~robo_arena.bench.methods.Method`) as method
    ``name`` in the harness's registry. ``envs``: the environment modules it trains on (``None``:
    any); ``tasks``: the only task ids it trains on (``None``: every task of ``envs``);
    ``drives``: rules on the environment settings it can drive
    (:func:`robo_arena.bench.method_fit.drives`); ``description``: one line for ``robo-arena
    list``. A name that is taken is refused unless ``replace``. See the module docstring for how
    a package registers its methods."""
    return REGISTRY.register(name, factory, envs=envs, tasks=tasks, description=description, replace=replace,
                             drives=drives)


def method_entries() -> dict[str, MethodEntry]:
    """Every registered method by name."""
    return REGISTRY.entries()


_FINDING_SETS: dict[str, Any] = {}  # name -> a FindingSet, or "module:attribute" where it lives


def register_findings(name: str, finding_set) -> None:
    """Register ``finding_set`` for the results page: a
    :class:`~robo_arena.bench.findings.FindingSet`, or ``"module:attribute"`` naming one (imported
    only when the page is built, so registering costs nothing), under ``name``; a second
    registration of a name replaces the first. Sets are shown in the order of their first
    registration. A package calls it from the function its ``robo_arena.methods`` entry point names."""
    if not isinstance(finding_set, str):
        from robo_arena.bench.findings import FindingSet

        if not isinstance(finding_set, FindingSet):
            raise TypeError(f"register_findings({name!r}): a FindingSet or 'module:attribute', got {finding_set!r}")
    _FINDING_SETS[name] = finding_set


def registered_findings() -> list:
    """Every registered :class:`~robo_arena.bench.findings.FindingSet`, after the entry points
    have been loaded (which is where packages register theirs)."""
    REGISTRY.load_plugins()
    sets = []
    for name, entry in list(_FINDING_SETS.items()):
        if isinstance(entry, str):
            module, _, attribute = entry.partition(":")
            entry = _FINDING_SETS[name] = getattr(importlib.import_module(module), attribute)
        sets.append(entry)
    return sets


def check_method(name: str, task: Task | str | None = None) -> MethodEntry:
    """UserError unless method ``name`` is registered and fits ``task`` (if given)."""
    return REGISTRY.check(name, task)


def make_method(name: str) -> Method:
    """A new instance of method ``name``."""
    return REGISTRY.make(name)


class MethodTable(MutableMapping):
    """The registry as a plain ``{name: factory}`` mapping (:data:`robo_arena.bench.methods.METHODS`):
    ``METHODS[name]()`` builds a method, ``METHODS[name] = factory`` registers one for any
    environment, ``del METHODS[name]`` forgets it."""

    def __init__(self, registry: MethodRegistry):
        self.registry = registry

    def __getitem__(self, name: str) -> Callable[[], Any]:
        entries = self.registry.entries()
        if name not in entries:
            raise KeyError(name)
        return entries[name].factory

    def __setitem__(self, name: str, factory: Callable[[], Any]) -> None:
        self.registry.register(name, factory, replace=True)

    def __delitem__(self, name: str) -> None:
        if name not in self.registry.entries():
            raise KeyError(name)
        self.registry.unregister(name)

    def __iter__(self) -> Iterator[str]:
        return iter(self.registry.entries())

    def __len__(self) -> int:
        return len(self.registry.entries())
