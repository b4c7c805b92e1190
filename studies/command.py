"""A study's subcommand generated from its config dataclass.

A study declares its command once, ``COMMAND = Command(SomeConfig, ...)``, and each field of
``SomeConfig`` that the command line may set carries its option in its metadata,
``field(default=..., metadata=cli(Option("--points", "crank-grid points, ...")))``. From that
the command gets:

* its options, in field order (or ``Command.order``), each with its help, metavar, choices and
  how its text becomes the field's value (``Option.parse``: ``--seeds K`` -> the seeds
  ``range(K)``; ``Option.fields``: ``--bounds-mm LO HI`` -> ``lower_mm``, ``upper_mm``);
  options of one ``Option.group`` exclude each other (``--paretic`` or ``--strength-fraction``);
  an option of an ``Option.section`` is listed under that title in ``--help`` (patients' "one
  patient", "redesign", ...; ``Command.sections`` places the generated options);
  a field marked :func:`nested` holds a config whose own fields carry options (accommodation's
  ``uncertainty``: ``--uncertainty-draws`` sets its ``draws``), checked by that config;
* ``--config FILE`` (when ``Command.config_help`` is given): the config from the TOML file
  (:func:`studies.config.load_config`, errors naming the dotted key), then the options given;
* the engine's executor options (``--jobs``, ``--scheduler``) when the config has ``jobs`` and
  ``scheduler`` fields, ``--out``, ``--no-progress`` and ``--json`` as the study asks;
* its run: ``Command.execute``, or for a study on the engine without one: every case run
  (resuming), the study's ``aggregate(records, config)`` then its
  ``write_outputs(summary, config, out_dir)``, one headline line.

Every value is checked once, by the config itself (its ``__post_init__``, which names the
field, for the Python API); a refused value is reported naming the option the user typed
(:func:`naming_options`): one line, exit code 2 (studies/cli.py). Exit code 1: a case
raised, or the study's own execute reports a failure.
"""
from __future__ import annotations

import argparse
import dataclasses
import importlib
import re
import time
from dataclasses import dataclass
from typing import Any, Callable

from .validate import FieldError, UsageError, finite_float

OUT_HELP = ("output directory, created after every other input is checked; records in DIR/records/ "
            "(default: %(default)s)")
EXECUTOR = "--jobs"  # the key, in Command.order, of the engine's executor options (--jobs | --scheduler)
_DEFAULT = re.compile(r"\{default(?::([^}]*))?\}")
_VALUE = object()  # Option.const of an option that takes a value


@dataclass(frozen=True)
class Option:
    """One command-line option of a config field. ``help`` may hold ``{default}`` (or
    ``{default:g}``), the field's default. ``parse(value, current)`` makes the field's value
    from the option's (``current``: the config's values so far, a dict), or a dict of the fields
    it sets (an option that reads a file); it raises ValueError ("expected ...") for a value it
    cannot read. ``fields`` names the fields an option of several values sets, one value
    each; ``const`` makes a flag that sets the field to it. Options of the same ``group`` are
    mutually exclusive (one argparse group, added where its first option is). ``section``: the
    title of the argument group the option is listed under in ``--help`` (None: the
    command's own options)."""

    flag: str
    help: str
    metavar: Any = None
    nargs: Any = None
    type: Callable | None = None
    choices: tuple | None = None
    parse: Callable[[Any, dict], Any] | None = None
    fields: tuple[str, ...] = ()
    const: Any = _VALUE
    group: str | None = None
    section: str | None = None

    @property
    def key(self) -> str:
        return self.flag

    @property
    def dest(self) -> str:
        return self.flag.lstrip("-").replace("-", "_")

    def add(self, parser, default) -> None:
        text = _DEFAULT.sub(lambda m: format(default, m.group(1) or ""), self.help)
        if self.const is not _VALUE:
            parser.add_argument(self.flag, action="store_true", help=text)
            return
        kwargs = {k: v for k, v in (("metavar", self.metavar), ("nargs", self.nargs), ("choices", self.choices))
                  if v is not None}
        parser.add_argument(self.flag, type=self.type, default=None, help=text, **kwargs)

    def changes(self, args, name: str, current: dict) -> dict:
        """{field: value} this option sets, from ``args``; {} when it was not given."""
        value = getattr(args, self.dest)
        if value is None or value is False:
            return {}
        if self.const is not _VALUE:
            return {name: self.const}
        if self.parse is not None:
            try:
                value = self.parse(value, current)
            except UsageError:
                raise
            except ValueError as exc:
                text = " ".join(str(exc).split())
                raise UsageError(f"{self.flag} = {shown(getattr(args, self.dest))}: {text}" if text.startswith(
                    "expected") else f"{self.flag}: {text}") from None
            if isinstance(value, dict):
                return value
        elif isinstance(value, list):
            value = tuple(value)
        return dict(zip(self.fields, value)) if self.fields else {name: value}


@dataclass(frozen=True)
class Arguments:
    """Options added by a function of their own (the design options ``analyze`` shares) and
    made into the field's value by another, ``make(args)``, which names the option on error."""

    key: str
    add_arguments: Callable
    make: Callable | None = None

    def add(self, parser, default) -> None:
        self.add_arguments(parser)

    def changes(self, args, name: str, current: dict) -> dict:
        return {} if self.make is None else {name: self.make(args)}


def cli(*options) -> dict:
    """A field's metadata: the command-line options that set it."""
    return {"cli": options}


def nested() -> dict:
    """A field's metadata: it holds a config dataclass whose own fields carry options (their
    values checked by that config, a refusal naming the option)."""
    return {"cli_nested": True}


def _default(f: dataclasses.Field):
    return f.default if f.default is not dataclasses.MISSING else f.default_factory()


def field_options(config: type, path: tuple = ()) -> list:
    """(option, field, path) of every option of ``config``'s fields, in field order, a nested
    config's in its place; ``path``: the field names from the command's config to the
    config that has the field (``()``: its own)."""
    found = []
    for f in dataclasses.fields(config):
        if f.metadata.get("cli_nested"):
            found += field_options(type(_default(f)), (*path, f.name))
        found += [(o, f, path) for o in f.metadata.get("cli", ())]
    return found


def shown(value) -> str:
    """An option's value as the user typed it, for a message."""
    if isinstance(value, (list, tuple)):
        return " ".join(v if isinstance(v, str) else format(v, "g") for v in value)
    return repr(value) if isinstance(value, (str, float)) else str(value)


def length_or_free(text, current=None):
    """``--ground-mm``: a length in mm, or ``free`` (None)."""
    text = str(text).strip().lower()
    if text == "free":
        return None
    try:
        return finite_float(text)
    except argparse.ArgumentTypeError:
        raise ValueError("expected a finite length in mm or 'free'") from None


def naming_options(error: ValueError, owner: str, given: list) -> str:
    """A config's ``error`` (its message names a field) as the user should read it: naming
    the option that set the field, with the value typed (a :class:`FieldError`'s own words
    for the option, when it has them). ``given``: (option, its fields, the value typed, the
    fields' values) of each option given."""
    for option, fields, *_ in given:
        if isinstance(error, FieldError) and error.field in fields and error.option_message:
            return error.for_option(option.key)
    message = " ".join(str(error).split())
    if message.startswith("--"):
        return message  # it names an option already (the executor's)
    found = []
    for option, fields, typed, values in given:
        for name in fields:
            for token in (f"{owner}.{name}", name):
                if message.startswith(f"{token} = {values.get(name)!r}"):
                    rest = message[len(f"{token} = {values[name]!r}"):]
                    # an option of several fields says which of its values was refused
                    found.append((-1, f"{option.key}: {name} = {values[name]!r}{rest}" if len(fields) > 1
                                  else f"{option.key} = {typed}{rest}"))
                elif message.startswith(token) and message[len(token):len(token) + 1] in (" ", ":", "["):
                    found.append((0, option.key + message[len(token):]))
            hit = re.search(rf"\b{re.escape(name)}\b", message)
            if hit:
                found.append((1 + hit.start(), f"{option.key}: {message}"))
    return min(found, key=lambda f: f[0])[1] if found else message


def as_typed(error: ValueError, config: type, values: dict) -> str:
    """``error``, raised by ``config(**values)``, as the command line reports it when the same
    values are given as the fields' options (:func:`naming_options`): what a caller that
    builds the config from a mapping (the web app) shows as the command line's words."""
    given = []
    for option, f, path in field_options(config):
        if path or not isinstance(option, Option) or option.fields or f.name not in values:
            continue
        value = values[f.name]
        if option.type is finite_float and not isinstance(value, bool):
            value = (tuple(float(v) for v in value) if isinstance(value, (list, tuple))
                     else float(value) if isinstance(value, int) else value)
        given.append((option, (f.name,), shown(value), {f.name: value}))
    return naming_options(error, config.__name__, given)


@dataclass(frozen=True)
class Command:
    """A study's subcommand (module docstring). ``study``: the engine module run by the
    default execute; ``help``: the line in ``ankle-design --help`` (a command of another
    package; the built-in ones have theirs in studies/cli.py's table). ``check(config, args)``:
    the study's own checks past its config's, after them and before the output directory is
    made; ``prepare`` then returns ``(config, what check returned)`` (build: the checked build,
    every refusal of the device before ``--out`` is touched), the directory at ``args.out``.
    ``sections``: {key of a generated option (``--out``, ``--jobs``, ``--no-progress``,
    ``--json``, ``--config``): the title of the argument group it is listed under}, as
    :attr:`Option.section` is for a field's option."""

    config: type
    execute: Callable | None = None
    study: str | None = None
    help: str | None = None
    config_help: str | None = None
    out: str | None = None
    out_help: str = OUT_HELP
    json_help: str | None = None
    progress: bool = True
    order: tuple[str, ...] = ()
    out_required: bool = False
    check: Callable | None = None
    sections: dict = dataclasses.field(default_factory=dict)

    def _options(self) -> list:
        """(option, field, path) of every config field's options (:func:`field_options`)."""
        return field_options(self.config)

    @property
    def on_engine(self) -> bool:
        return {"jobs", "scheduler"} <= {f.name for f in dataclasses.fields(self.config)}

    def add_arguments(self, parser) -> None:
        from . import engine

        adders = {}
        sections = {}

        def section(title):
            if title is None:
                return parser
            if title not in sections:
                sections[title] = parser.add_argument_group(title)
            return sections[title]

        def place(key):
            return section(self.sections.get(key))

        if self.config_help:
            adders["--config"] = lambda: place("--config").add_argument("--config", metavar="FILE", default=None,
                                                                        help=self.config_help)
        groups = {}

        def target(option):
            where = section(getattr(option, "section", None))
            if getattr(option, "group", None) is None:
                return where
            key = (getattr(option, "section", None), option.group)
            if key not in groups:
                groups[key] = where.add_mutually_exclusive_group()
            return groups[key]

        for option, f, _ in self._options():
            adders[option.key] = lambda o=option, d=_default(f): o.add(target(o), d)
        adders["--out"] = lambda: place("--out").add_argument("--out", metavar="DIR", default=self.out,
                                                              required=self.out_required, help=self.out_help)
        if self.on_engine:
            adders[EXECUTOR] = lambda: engine.add_executor_arguments(place(EXECUTOR))
        if self.progress:
            adders["--no-progress"] = lambda: place("--no-progress").add_argument(
                "--no-progress", action="store_true", help="no progress bar on stderr")
        if self.json_help:
            adders["--json"] = lambda: place("--json").add_argument("--json", action="store_true",
                                                                    help=self.json_help)
        for key in [*self.order, *(k for k in adders if k not in self.order)]:
            adders[key]()

    def config_from_args(self, args):
        """The config of the --config file (its defaults without one), then the options given,
        checked once by the config; a refused value names the option (UsageError)."""
        from .config import load_config

        base = load_config(self.config, getattr(args, "config", None))
        options = self._options()
        configs = {(): base}  # path -> the (nested) config of the file or the defaults
        for path in sorted({p for _, _, p in options}, key=len):
            for depth in range(1, len(path) + 1):
                configs.setdefault(path[:depth], getattr(configs[path[:depth - 1]], path[depth - 1]))
        current = {path: {f.name: getattr(c, f.name) for f in dataclasses.fields(c)} for path, c in configs.items()}
        given = {path: [] for path in configs}
        for option, f, path in options:
            changes = option.changes(args, f.name, current[path])
            current[path].update(changes)
            if changes and isinstance(option, Option):  # Arguments name their options themselves
                given[path].append((option, tuple(changes), shown(getattr(args, option.dest)), changes))
        for name in ("jobs", "scheduler"):
            if self.on_engine and getattr(args, name, None) is not None:
                current[()][name] = getattr(args, name)
        for path in sorted(configs, key=len, reverse=True):  # the nested configs first, then their holders
            config = configs[path]
            changed = {k: v for k, v in current[path].items() if v is not getattr(config, k)}
            try:
                made = dataclasses.replace(config, **changed) if changed else config
            except ValueError as exc:
                raise UsageError(naming_options(exc, type(config).__name__, given[path])) from None
            if path:
                current[path[:-1]][path[-1]] = made
            else:
                return made

    def prepare(self, args):
        """Every check of the input, then the scheduler reached, then the output directory
        (last, so that bad input writes nothing): ``(config, out)``, out None without --out."""
        from . import engine
        from .validate import prepare_out_dir

        config = self.config_from_args(args)
        if self.on_engine:
            engine.check_scheduler(args)
        checked = self.check(config, args) if self.check is not None else None
        out = getattr(args, "out", None)
        out = prepare_out_dir(out, "--out") if out is not None else None
        return (config, checked) if self.check is not None else (config, out)

    def run(self, args, prepared) -> int:
        return (self.execute or self.run_on_engine)(args, prepared)

    def run_on_engine(self, args, prepared) -> int:
        """The default run of a study on the engine: its cases (resuming), its outputs, a
        headline; exit code 1 when a case raised (its traceback in its record)."""
        from . import engine

        config, out = prepared
        t0 = time.perf_counter()
        outcome = engine.run(self.study, config, out, config.executor, progress=not args.no_progress)
        study = importlib.import_module(self.study)
        study.write_outputs(study.aggregate(outcome.records, config), config, out)
        print(outcome.headline(args.command, config.executor, time.perf_counter() - t0, out))
        return engine.report_errors(args.command, list(outcome.failed), out)
