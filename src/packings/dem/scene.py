"""Scenes: a YAML description of particles, initial state, contact physics and protocol."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

import yaml

from packings.config import ConfigError, load_yaml, validate
from packings.dem import effects as fx

# Explicit velocity Verlet on a linear spring is stable for dt < 2/omega, i.e. dt/t_c < 2/pi for a
# single contact. A small particle pressed by ~10 contacts of stiffer effective mass lowers that
# by about sqrt(10); we refuse anything above this bound.
MAX_FRACTION_OF_TC = 0.2


def scene_schema() -> dict:
    text = resources.files("packings").joinpath("schemas/scene.schema.yaml").read_text()
    return yaml.safe_load(text)


def contact_duration(m12: float, kn: float, gamma_n: float) -> float:
    """Duration of a linear spring-dashpot contact of reduced mass m12."""
    eta = gamma_n / (2.0 * m12)
    omega2 = kn / m12 - eta * eta
    if omega2 <= 0.0:
        raise ConfigError(
            f"scene: contact.gamma_n = {gamma_n} overdamps the smallest pair (eta = {eta:.4g} >= "
            f"omega_0 = {math.sqrt(kn / m12):.4g}); allowed: gamma_n < 2 sqrt(kn m12)"
        )
    return math.pi / math.sqrt(omega2)


def restitution(m12: float, kn: float, gamma_n: float) -> float:
    eta = gamma_n / (2.0 * m12)
    return math.exp(-eta * contact_duration(m12, kn, gamma_n))


def sphere_mass(d, density):
    return density * math.pi * d**3 / 6.0


@dataclass
class Scene:
    """A validated scene with derived quantities (effect set, time step)."""

    raw: dict[str, Any]
    base_dir: Path
    effects: dict[str, str] = field(default_factory=dict)

    @property
    def contact(self) -> dict:
        return self.raw["contact"]

    @property
    def background(self) -> dict:
        return self.raw["background"]

    @property
    def density(self) -> float:
        return float(self.raw["material"]["density"])

    @property
    def protocol(self) -> list[dict]:
        return self.raw["protocol"]

    @property
    def output(self) -> dict:
        return self.raw["output"]

    def params(self) -> dict[str, float]:
        values = {**self.contact, **self.background}
        return {k: float(v) for k, v in values.items()}

    def time_step(self, d_min: float) -> tuple[float, float]:
        """(dt, t_c,min): t_c,min is the contact duration of two particles of diameter d_min."""
        m = sphere_mass(d_min, self.density)
        tc = contact_duration(m / 2.0, float(self.contact["kn"]), float(self.contact["gamma_n"]))
        return float(self.raw["time_step"]["fraction_of_tc"]) * tc, tc

    def resolve_path(self, name: str) -> Path:
        p = Path(name)
        return p if p.is_absolute() else self.base_dir / p


def _fill(raw: dict) -> dict:
    for key in ("material", "contact", "background", "time_step", "neighbor", "output"):
        raw.setdefault(key, {})
    return raw


def load_scene(source: str | Path | dict, base_dir: str | Path | None = None) -> Scene:
    """Read and validate a scene (a YAML path or a mapping); errors are one line."""
    if isinstance(source, dict):
        raw = dict(source)
        base = Path(base_dir or ".")
        where = "scene"
    else:
        path = Path(source)
        if not path.exists():
            raise FileNotFoundError(f"scene file not found: {path}")
        raw = load_yaml(path, f"scene {path}")
        base = Path(base_dir) if base_dir else path.parent
        where = f"scene {path}"
    if not isinstance(raw, dict):
        raise ConfigError(f"{where}: expected a mapping of keys")
    raw = validate(_fill(raw), scene_schema(), what=where)
    init = raw.get("initial") or {}
    kinds = [k for k in ("file", "phi", "restart") if k in init]
    if len(kinds) != 1:
        raise ConfigError(
            f"{where}: key 'initial' needs exactly one of file, phi, restart (got {kinds or 'none'})"
        )
    if "phi" in init and "particles" not in raw:
        raise ConfigError(f"{where}: 'initial: {{phi: ...}}' needs a 'particles' block with a count")
    if "phi" in init and "count" not in raw["particles"]:
        raise ConfigError(f"{where}: key 'particles.count' is required for a random start")
    if "file" in init and "box" not in raw:
        raise ConfigError(f"{where}: 'initial: {{file: ...}}' needs 'box: {{length: ...}}'")
    part = raw.get("particles", {})
    if part and part.get("diameter_min", 0.5) > part.get("diameter_max", 1.5):
        raise ConfigError(
            f"{where}: particles.diameter_min = {part['diameter_min']} exceeds "
            f"particles.diameter_max = {part['diameter_max']}"
        )
    frac = float(raw["time_step"]["fraction_of_tc"])
    if frac > MAX_FRACTION_OF_TC:
        raise ConfigError(
            f"{where}: key 'time_step.fraction_of_tc' = {frac} is above the stability limit "
            f"{MAX_FRACTION_OF_TC} of explicit velocity Verlet; allowed: <= {MAX_FRACTION_OF_TC}"
        )
    for k, stage in enumerate(raw["protocol"]):
        until = stage["until"]
        rate = stage["strain_rate"]
        if ("phi" in until or "pressure" in until or "strain" in until) and rate == 0.0:
            (key,) = until
            raise ConfigError(
                f"{where}: key 'protocol.{k}.strain_rate' = 0 cannot reach 'until: {key}'; "
                "allowed: a non-zero rate (or stop by duration/steps)"
            )
        if "pressure" in until and rate < 0.0:
            raise ConfigError(
                f"{where}: key 'protocol.{k}.strain_rate' = {rate} cannot reach 'until: "
                f"pressure = {until['pressure']}': a pressure stop ends at the first step with "
                "p >= its value, and only compression (strain_rate > 0) raises the pressure; "
                "stop an expansion on phi, strain, steps or duration")
    try:
        chosen = fx.choose_effects(raw["contact"], raw["background"], raw.get("effects"))
        fx.resolve(chosen)
    except ValueError as exc:
        raise ConfigError(f"{where}: {exc}") from None
    return Scene(raw=raw, base_dir=base, effects=chosen)
