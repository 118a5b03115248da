"""Configurations by name or file: the TOML files shipped in ``taga_mj/config/configs``
(each holds overrides on top of a base, ``base = "paper"`` by default), a user's TOML
file, ``--set group.name=value`` overrides, and the configuration of a stored run.

:func:`load_config` applies a user TOML file and ``--set`` overrides on top of a named
configuration, each key validated by :func:`taga_mj.config.params.apply_overrides`.
"""

from __future__ import annotations

import sys
from importlib import resources
from pathlib import Path
from typing import Any, Callable, Iterable, Mapping

from ..errors import ConfigError
from .params import Config, apply_overrides, paper_config, validate

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - exercised on Python 3.10 only
    import tomli as tomllib


def config_of_run(metrics: Mapping[str, Any]) -> Config:
    """The exact configuration of a run, from its ``metrics.json`` (key ``config``,
    written by ``taga-mj walk``)."""
    if "config" not in metrics:
        raise ConfigError("metrics.json has no 'config'; rerun `taga-mj walk` to write one")
    if not isinstance(metrics["config"], dict):
        raise ConfigError(f"metrics.json: config is {metrics['config']!r}, not a table of "
                          "groups (damaged?)")
    return apply_overrides(paper_config(), metrics["config"], source="metrics.json config")


def parse_set(expr: str) -> tuple[str, Any]:
    """Parse one ``--set group.name=value`` expression; the value is read as TOML
    (numbers, strings, booleans), a bare word as a string."""
    if "=" not in expr:
        raise ConfigError(f"--set {expr!r}: expected group.name=value")
    key, raw = expr.split("=", 1)
    key, raw = key.strip(), raw.strip()
    try:
        value = tomllib.loads(f"v = {raw}")["v"]
    except tomllib.TOMLDecodeError:
        value = raw
    return key, value


def named_configs() -> tuple[str, ...]:
    """Names of the configurations shipped with the package."""
    files = resources.files("taga_mj.config") / "configs"
    shipped = {p.name[:-5] for p in files.iterdir() if p.name.endswith(".toml")} if files.is_dir() else set()
    return tuple(sorted(shipped | {"paper"}))


def read_toml(path_or_name: str, folder: str = "configs", what: str = "configuration",
              names: Callable[[], tuple[str, ...]] | None = None) -> tuple[dict[str, Any], str]:
    """(parsed TOML, source) of a file path, or of a file shipped in ``taga_mj/<folder>/``
    by name; ConfigError for a missing file, an unknown name (listing ``names()``) or
    text that is not TOML."""
    p = Path(path_or_name)
    if p.is_dir():
        raise ConfigError(f"{what} {p} is a folder: give a .toml file (or a shipped name)")
    if p.suffix == ".toml" or p.exists():
        if not p.is_file():
            raise ConfigError(f"{what} file {p} does not exist")
        text, src = p.read_text(), str(p)
    else:
        res = resources.files("taga_mj.config") / folder / f"{path_or_name}.toml"
        if not res.is_file():
            known = f"; shipped ones are {', '.join(names())}" if names else ""
            raise ConfigError(f"unknown {what} {path_or_name!r}{known}, or give a .toml file")
        text, src = res.read_text(), f"{folder}/{path_or_name}.toml"
    try:
        return tomllib.loads(text), src
    except tomllib.TOMLDecodeError as e:
        raise ConfigError(f"{src}: not valid TOML: {e}") from None


def _read_toml(path_or_name: str) -> tuple[dict[str, Any], str]:
    return read_toml(path_or_name, "configs", "configuration", named_configs)


def load_config(config: str | None = None, sets: Iterable[str] = (), *, default: str = "paper") -> Config:
    """Build a configuration.

    Args:
      config: a named configuration (``paper``, ...) or a path to a TOML file of
        overrides. A file may name its base with ``base = "..."``; without one it
        applies on top of ``default``.
      sets: ``group.name=value`` overrides applied last.
      default: the base when ``config`` is None or names no base.
    """
    if config is not None and not isinstance(config, str):
        raise ConfigError(f"config: {config!r} must be a configuration's name or a TOML file")
    cfg = _resolve(config if config is not None else default, default, depth=0)
    pairs = dict(parse_set(s) for s in sets)
    if pairs:
        cfg = apply_overrides(cfg, pairs, source="--set")
    return cfg


def _resolve(name: str, default: str, depth: int) -> Config:
    if depth > 8:
        raise ConfigError(f"configuration {name!r}: base chain too deep (a cycle?)")
    if name == "paper":
        return validate(paper_config())
    data, src = _read_toml(name)
    base = data.get("base", "paper" if name == default else default)
    if not isinstance(base, str):
        raise ConfigError(f"{src}: base must be a configuration name")
    cfg = _resolve(base, default, depth + 1)
    data.setdefault("name", Path(name).stem)
    return apply_overrides(cfg, data, source=src)
