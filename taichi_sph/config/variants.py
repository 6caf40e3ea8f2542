"""The registry of named variants: for each key whose value picks a formulation, the names it
may take, each with what it does, its reference and the module holding its term. One line a
variant (``register``). The schema's allowed values and the config's errors come from here
(``OneOf``), and the solver imports the term a name points to (``term_module``), so adding a
variant is one file for its term and one line here (tests/physics/test_variants.py adds one).

Pure Python: the term modules are named, not imported, until a run compiles them.
"""
from __future__ import annotations

import importlib
from dataclasses import dataclass


@dataclass(frozen=True)
class Variant:
    key: str                 # the dotted config key it is a value of
    name: str                # its value (author–year, as SPlisHSPlasH names its methods)
    does: str                # one line: what it computes
    reference: str           # where it is published ("" for none)
    term: str | None = None  # the module of its term (None: the term is off)


_REGISTRY: dict[str, dict[str, Variant]] = {}


def register(variant: Variant) -> Variant:
    """Add ``variant`` to its key's names (a name registered twice is an error)."""
    names = _REGISTRY.setdefault(variant.key, {})
    if variant.name in names:
        raise ValueError(f"{variant.key} = {variant.name!r} is registered already")
    names[variant.name] = variant
    return variant


def names(key: str) -> tuple[str, ...]:
    """The names ``key`` may take, in the order they were registered."""
    return tuple(_REGISTRY[key])


def variant(key: str, name: str) -> Variant:
    return _REGISTRY[key][name]


def variants(key: str) -> tuple[Variant, ...]:
    return tuple(_REGISTRY[key].values())


def term_module(key: str, name: str):
    """The module holding the term of ``key = name`` (imported now: it may import taichi),
    or None for a variant that turns the term off."""
    v = variant(key, name)
    return importlib.import_module(v.term) if v.term else None


def describe(key: str, what: str) -> str:
    """A key's documentation from its variants: ``what`` it sets, then each name and what it
    does."""
    return what + ": " + "; ".join(f"{v.name} ({v.does}{', ' + v.reference if v.reference else ''})"
                                   for v in variants(key))


class OneOf:
    """A schema type: one of the names registered for ``key``, looked up when a config is
    read (so that a variant registered after the schema was imported is accepted)."""

    def __init__(self, key: str):
        self.key = key

    def __class_getitem__(cls, key: str) -> "OneOf":
        return cls(key)

    @property
    def choices(self) -> tuple[str, ...]:
        return names(self.key)

    def __repr__(self) -> str:
        return f"OneOf[{self.key!r}]"


# ---------------------------------------------------------------- the registry
DENSITY_DIFFUSION = "numerics.density_diffusion"
register(Variant(DENSITY_DIFFUSION, "none", "no density diffusion", ""))
register(Variant(DENSITY_DIFFUSION, "molteni2009",
                 "δ-SPH density diffusion (E12–E13): the density's Laplacian, δ h c_f0 Σ ψ_ij·∇W V_j",
                 "Molteni & Colagrossi 2009, Comput. Phys. Commun. 180, 861–872",
                 "taichi_sph.physics.density_diffusion.molteni2009"))
register(Variant(DENSITY_DIFFUSION, "fourtakas2019",
                 "δ-SPH density diffusion of the dynamic density ρ - ρ_H (E12–E13 less the "
                 "hydrostatic part), which leaves a still tank still",
                 "Fourtakas et al. 2019, Comput. Fluids 190, 346–361",
                 "taichi_sph.physics.density_diffusion.fourtakas2019"))


LAMINAR_VISCOSITY = "numerics.laminar_viscosity"
register(Variant(LAMINAR_VISCOSITY, "none", "no laminar viscosity", ""))
register(Variant(LAMINAR_VISCOSITY, "newtonian_stress",
                 "τ = 2μė from an SPH velocity gradient, as E10–E11 write it (one more pass)",
                 "the paper's E10–E11", "taichi_sph.physics.laminar_viscosity.newtonian_stress"))
register(Variant(LAMINAR_VISCOSITY, "morris1997",
                 "Morris et al.'s pairwise form of ∇·(2μė), in the one neighbour pass",
                 "Morris, Fox & Zhu 1997, J. Comput. Phys. 136, 214–226",
                 "taichi_sph.physics.laminar_viscosity.morris1997"))

STRESS_DIFFUSION = "numerics.stress_diffusion"
register(Variant(STRESS_DIFFUSION, "none", "no stress diffusion", ""))
register(Variant(STRESS_DIFFUSION, "feng2021",
                 "the soil's stress diffused towards its neighbours', less the geostatic "
                 "difference (E24–E27)", "Feng et al. 2021",
                 "taichi_sph.physics.stress_diffusion.feng2021"))

PARTICLE_SHIFTING = "numerics.particle_shifting"
register(Variant(PARTICLE_SHIFTING, "none", "no shifting (the paper's δ-SPH)", ""))
register(Variant(PARTICLE_SHIFTING, "sun2017",
                 "the δ+-SPH particle shifting, down the concentration gradient",
                 "Sun et al. 2017, Comput. Phys. Commun. 211, 1–23",
                 "taichi_sph.physics.particle_shifting.sun2017"))

# The keys below choose how the walls are built and sampled (solver/walls.py, scene/), not a
# term of a pair: registered for their names, what they do and their references.

WATER_WALL = "numerics.water_wall"
register(Variant(WATER_WALL, "mirror_ghosts",
                 "ghosts taking the water's values around their mirror points, the velocity "
                 "mirrored", "Marrone et al. 2011, Comput. Methods Appl. Mech. Eng. 200"))
register(Variant(WATER_WALL, "adami2012",
                 "dummy particles, their pressure extrapolated from the water around them",
                 "Adami, Hu & Adams 2012, J. Comput. Phys. 231, 7057–7075"))

GHOST_SAMPLING = "numerics.ghost_sampling"
register(Variant(GHOST_SAMPLING, "ghost_position", "around the ghost itself, as E30 writes it",
                 "the paper's E30–E31"))
register(Variant(GHOST_SAMPLING, "mirror_point", "around the ghost's image across the wall",
                 "Marrone et al. 2011"))

WALL_TENSION = "numerics.wall_tension"
register(Variant(WALL_TENSION, "push_only", "a wall pushes and never pulls", "",
                 "taichi_sph.physics.wall_tension.push_only"))
register(Variant(WALL_TENSION, "hold_off_face",
                 "a wall holds water in tension off its face, as the atmosphere holds real "
                 "water to a wall", "", "taichi_sph.physics.wall_tension.hold_off_face"))
