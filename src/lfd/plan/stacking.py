"""Stacking-order planner for a tower of toy blocks (pure: no MuJoCo; practical section 4.2).

Every block is placed centred on the tower axis with its grasp axes aligned, so a block's footprint
and its support's top are concentric. The *contact in-radius* of an interface is the distance from
the tower axis to the nearest edge of the contact patch: ``min(in-radius of the support's flat top,
in-radius of the block's bottom)`` (a rectangle's in-radius is half its shorter side, a disc's its
radius). The centre of mass of the part above an interface stays over the patch as long as the
combined placement error is smaller than that in-radius; the planner asks for
``margin + 2 * placement_error`` (the block and its support can each be off by ``placement_error``).

Strategies (``plan_stack``):

- ``height``: among all orders (up to 7 blocks every subset order is enumerated; beyond that a greedy order), keep the
  feasible ones (no block on a top that is not flat, every interface meets the required in-radius,
  every placement reachable below ``max_support_z``), and choose lexicographically by (1) the tower
  height, (2) the smallest contact in-radius, (3) flat tops non-increasing in area from the bottom
  ("largest flat top at the bottom"), (4) the lower centre of mass. A block left out is left out
  because no feasible order takes it (the reason says which test failed).
- ``given``: the order given, checked (violations are reported, not fixed).
- ``random``: a seeded random permutation, checked the same way.

Units: m. Results are :class:`StackPlan` (frozen dataclasses), every position with its reason.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from itertools import permutations

import numpy as np

from lfd.errors import InvalidInputError
from lfd.validation import check_choice

STRATEGIES = ("height", "given", "random")


@dataclass(frozen=True)
class BlockGeometry:
    """What the planner needs of a block (from the scene catalogue, after recognition).

    Attributes:
        name: block name.
        height: height resting upright [m].
        top_inradius: in-radius of the flat top [m]; 0 if the top is not flat (e.g. a roof prism).
        bottom_inradius: in-radius of the flat bottom [m].
        top_area: area of the flat top [m^2] (0 if not flat).
    """

    name: str
    height: float
    top_inradius: float
    bottom_inradius: float
    top_area: float

    @property
    def flat_top(self) -> bool:
        return self.top_inradius > 0.0


@dataclass(frozen=True)
class StackStep:
    """One position of the tower (0 = on the table).

    Attributes:
        name: the block; support_z: height of its support's top [m] (0 = table); height: its height [m];
        contact_inradius: in-radius of the contact patch with the block below [m] (inf on the table);
        ok: this position passes every check; reason: why it is here (or what fails).
    """

    name: str
    support_z: float
    height: float
    contact_inradius: float
    ok: bool
    reason: str


@dataclass(frozen=True)
class StackPlan:
    """A stacking order with a reason for each position and for each block left out."""

    strategy: str
    steps: tuple[StackStep, ...]
    left_out: dict[str, str] = field(default_factory=dict)
    required_inradius: float = 0.0

    @property
    def order(self) -> tuple[str, ...]:
        return tuple(s.name for s in self.steps)

    @property
    def height(self) -> float:
        """Planned tower height [m] (top of the last block)."""
        return 0.0 if not self.steps else self.steps[-1].support_z + self.steps[-1].height

    @property
    def feasible(self) -> bool:
        return all(s.ok for s in self.steps)

    def describe(self) -> list[str]:
        """Human-readable lines: one per position, then the blocks left out."""
        out = [f"{i + 1}. {s.name} on z = {s.support_z * 1000:.0f} mm: {s.reason}" for i, s in enumerate(self.steps)]
        out += [f"   left out {n}: {r}" for n, r in self.left_out.items()]
        return out

    def to_dict(self) -> dict[str, object]:
        return {"strategy": self.strategy, "order": list(self.order), "height_m": self.height,
                "feasible": self.feasible, "required_inradius_m": self.required_inradius,
                "steps": [{"name": s.name, "support_z_m": s.support_z, "height_m": s.height,
                           "contact_inradius_m": None if np.isinf(s.contact_inradius) else s.contact_inradius,
                           "ok": s.ok, "reason": s.reason} for s in self.steps],
                "left_out": dict(self.left_out)}


def _steps(order: tuple[BlockGeometry, ...], need: float, max_support_z: float,
           base: tuple[BlockGeometry, ...] = ()) -> list[StackStep]:
    steps: list[StackStep] = []
    z = float(sum(b.height for b in base))
    below: BlockGeometry | None = base[-1] if base else None
    for k, b in enumerate(order):
        if below is None:
            r_c, ok = float("inf"), True
            reason = (f"bottom: largest flat top ({b.top_area * 1e4:.1f} cm^2)" if b.flat_top
                      else "bottom (no flat top: nothing can go on it)")
        else:
            r_c = min(below.top_inradius, b.bottom_inradius)
            if not below.flat_top:
                ok, reason = False, f"on {below.name}, which has no flat top: it slides off"
            elif r_c < need - 1e-12:
                ok, reason = False, (f"on {below.name}: contact in-radius {r_c * 1000:.1f} mm < "
                                     f"{need * 1000:.1f} mm required (COM may leave the support)")
            else:
                ok = True
                reason = (f"on {below.name}: contact in-radius {r_c * 1000:.1f} mm >= {need * 1000:.1f} mm")
                if not b.flat_top:
                    reason += "; no flat top, so last" if k == len(order) - 1 else "; no flat top"
                elif k + 1 < len(order):
                    reason += f"; flat top {b.top_area * 1e4:.1f} cm^2"
        if z > max_support_z + 1e-12:
            ok, reason = False, f"support {z * 1000:.0f} mm above the reachable {max_support_z * 1000:.0f} mm"
        steps.append(StackStep(b.name, z, b.height, r_c, ok, reason))
        z += b.height
        below = b
    return steps


def _make(strategy: str, order: tuple[BlockGeometry, ...], need: float, max_support_z: float,
          left_out: dict[str, str] | None = None, base: tuple[BlockGeometry, ...] = ()) -> StackPlan:
    return StackPlan(strategy, tuple(_steps(order, need, max_support_z, base)), left_out or {}, need)


def _score(order: tuple[BlockGeometry, ...], steps: list[StackStep]) -> tuple[float, float, int, float]:
    height = steps[-1].support_z + order[-1].height
    r_min = min((s.contact_inradius for s in steps[1:]), default=float("inf"))
    inversions = sum(1 for i in range(len(order)) for j in range(i + 1, len(order))
                     if order[j].top_area > order[i].top_area + 1e-12)
    com = sum((s.support_z + b.height / 2) * b.height for s, b in zip(steps, order, strict=True)) / height
    return (round(height, 9), round(min(r_min, 1.0), 9), -inversions, -com)


def plan_stack(blocks: list[BlockGeometry] | tuple[BlockGeometry, ...], strategy: str = "height", *,
               margin: float = 0.005, placement_error: float = 0.003, max_support_z: float = np.inf,
               rng: np.random.Generator | None = None, max_enumerate: int = 7,
               base: list[BlockGeometry] | tuple[BlockGeometry, ...] = ()) -> StackPlan:
    """Plan the stacking order of ``blocks`` (see the module docstring).

    Args:
        blocks: the recognised blocks (order matters for ``given``).
        strategy: one of :data:`STRATEGIES`.
        margin: COM margin inside the contact patch [m]; placement_error: expected placement error [m].
        max_support_z: highest support top a block can be placed on [m] (reach).
        rng: seeded generator for ``random``.
        base: blocks already standing in the tower, bottom first (a re-plan continues on them).
    """
    check_choice(strategy, STRATEGIES, "strategy", plural="strategies")
    if margin < 0 or placement_error < 0:
        raise InvalidInputError(f"margin and placement_error: expected >= 0 [m], got {margin}, {placement_error}")
    names = [b.name for b in blocks]
    if len(set(names)) != len(names):
        raise InvalidInputError(f"duplicate blocks in {names}")
    need = margin + 2.0 * placement_error
    blocks = tuple(blocks)
    base = tuple(base)
    if not blocks:
        return StackPlan(strategy, ())
    if strategy == "given":
        return _make(strategy, blocks, need, max_support_z, base=base)
    if strategy == "random":
        rng = rng or np.random.default_rng(0)
        perm = rng.permutation(len(blocks))
        return _make(strategy, tuple(blocks[int(i)] for i in perm), need, max_support_z, base=base)
    best: tuple[tuple[float, float, int, float], tuple[BlockGeometry, ...]] | None = None
    if len(blocks) <= max_enumerate:
        for k in range(len(blocks), 0, -1):
            for sub in permutations(blocks, k):
                steps = _steps(sub, need, max_support_z, base)
                if not all(s.ok for s in steps):
                    continue
                sc = _score(sub, steps)
                if best is None or sc > best[0]:
                    best = (sc, sub)
    else:  # greedy: flat tops by area, then the rest
        sub = tuple(sorted(blocks, key=lambda b: (not b.flat_top, -b.top_area)))
        best = (_score(sub, _steps(sub, need, max_support_z, base)), sub)
    assert best is not None
    chosen = best[1]
    left = {}
    for b in blocks:
        if b not in chosen:
            flat = [c for c in chosen if c.flat_top]
            fails = [_steps((c, b), need, max_support_z)[-1] for c in flat]
            fails = [f for f in fails if not f.ok]
            if flat and len(fails) == len(flat):
                left[b.name] = "on every support: " + fails[0].reason
            else:
                left[b.name] = "no feasible order takes it with the others (a taller tower leaves it out)"
    return _make(strategy, chosen, need, max_support_z, left, base)


__all__ = ["STRATEGIES", "BlockGeometry", "StackPlan", "StackStep", "plan_stack"]
