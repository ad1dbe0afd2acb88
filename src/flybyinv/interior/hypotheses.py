"""Interior hypotheses: a shape plus density components with named, optionally free parameters.

Every hypothesis is *piecewise uniform*: background density 1 inside the shape plus components
that add a density contrast on a region (B frame, m, about the reference point):

* :class:`Core` -- a ball (``kind="sphere"``, parameter ``radius`` m) or a copy of the shape
  scaled about ``centre`` (``kind="shape"``, parameter ``fraction``), contrast ``contrast``;
* :class:`HalfSpace` -- the part of the shape with ``normal . x >= split`` (a lobe), contrast;
* :class:`Ball` -- a spherical lump or void: ``x, y, z`` (m), ``radius`` (m), ``contrast``.

Only density *ratios* are observable (offset, ratios and ``T3/Ixx`` do not depend on the overall
scale), so a contrast ``d`` means density ``1 + d`` relative to the background; ``d = -1`` is an
empty void. A uniform macroporosity changes no moment at all: the rubble-pile hypothesis
(:func:`flybyinv.interior.registry.rubble_pile`) is a compacted core under a mantle of void fraction ``phi``
(``contrast = phi / (1 - phi)``) plus optional discrete voids.

Each component's region is intersected with the shape by the body stage's exact region moments
(:mod:`flybyinv.body.regions`, the computation :func:`flybyinv.body.build_body` uses for the
simulated body): a core or lump may cross the surface (only the part inside counts); a lump or
void whose *centre* leaves the shape is unphysical (status -2). A void takes density
``density`` where it is: ``density - 1`` on the void and ``-contrast`` of each spherical core on
its overlap with that core (a lens), as :class:`flybyinv.body.RubblePile`. On an analytic
:class:`~flybyinv.body.Ellipsoid` a ball crossing the surface has no exact moments: it is
evaluated on the ellipsoid's surface mesh and reported as a violation.

A :class:`Hypothesis` is bound to a shape (:meth:`Hypothesis.bind`), which checks the fixed
parameters, and then maps its free parameters ``x`` to mass moments
(:meth:`BoundHypothesis.raw_moments`, exact) and to the
measured quantities with their Jacobian (:meth:`BoundHypothesis.jacobian`): analytic in the
contrasts (the moments are linear in them), central differences in the geometric parameters with
step ``1e-4`` of the body's size (truncation ~1e-8 relative, checked against half the step in the
tests). The named hypotheses and their registry are in :mod:`flybyinv.interior.registry`.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

import numpy as np

from ..body import regions as R
from ..errors import InteriorError
from .context import ShapeContext
from .data import predict_blocks


@dataclass(frozen=True)
class Component:
    """Base class: a region of the shape with a density contrast."""

    label: str

    params: tuple = ()

    def defaults(self, ctx) -> dict:
        raise NotImplementedError

    def bounds(self, ctx) -> dict:
        raise NotImplementedError

    def region(self, ctx, p: dict) -> np.ndarray:
        """Raw moments (20,) of the region at parameters ``p`` (contrast excluded)."""
        raise NotImplementedError

    def check(self, ctx, p: dict) -> str:
        """Empty string if ``p`` is physical for ``ctx``, else the reason."""
        return ""


@dataclass(frozen=True)
class Ball(Component):
    """Spherical lump (contrast > 0) or void (contrast < 0, -1 = empty) of ``radius`` at
    ``(x, y, z)`` in B (m)."""

    params: tuple = ("x", "y", "z", "radius", "contrast")

    def defaults(self, ctx):
        return {"x": ctx.centroid[0], "y": ctx.centroid[1], "z": ctx.centroid[2],
                "radius": 0.15 * ctx.size, "contrast": 0.5}

    def bounds(self, ctx):
        lo, hi = ctx.bounds
        return {"x": (lo[0], hi[0]), "y": (lo[1], hi[1]), "z": (lo[2], hi[2]),
                "radius": (0.01 * ctx.size, 0.5 * ctx.size), "contrast": (-1.0, 20.0)}

    def ball(self, p) -> R.Ball:
        return R.Ball((p["x"], p["y"], p["z"]), p["radius"])

    def region(self, ctx, p):
        return ctx.moments(self.ball(p))

    def check(self, ctx, p):
        if not ctx.contains((p["x"], p["y"], p["z"])):
            return (f"{self.label}: the centre ({p['x']:.4g}, {p['y']:.4g}, {p['z']:.4g}) m of "
                    f"the ball of radius {p['radius']:.4g} m does not lie inside the shape")
        why = ctx.inexact(self.ball(p))
        return f"{self.label}: {why} (approximated)" if why else ""


@dataclass(frozen=True)
class Void(Ball):
    """A ball of fixed relative density ``density`` (default 0.05, as
    :class:`flybyinv.body.RubblePile`) inside the core: its contrast is ``density - 1 -`` the
    contrast of the hypothesis' :class:`Core` components (0 without one)."""

    params: tuple = ("x", "y", "z", "radius")
    density: float = 0.05

    def defaults(self, ctx):
        d = super().defaults(ctx)
        d.pop("contrast")
        d["radius"] = 0.1 * 2.0 * ctx.r_eq
        return d

    def bounds(self, ctx):
        b = super().bounds(ctx)
        b.pop("contrast")
        return b


@dataclass(frozen=True)
class Core(Component):
    """A dense (or light) core: a ball of ``radius`` (m) at ``centre`` (``kind="sphere"``) or the
    shape scaled by ``fraction`` about ``centre`` (``kind="shape"``); default centre the
    reference point (B origin, the shape's geometric centre by the project's convention)."""

    kind: str = "sphere"
    centre: tuple | None = None
    contrast_range: tuple = (-1.0, 20.0)

    def __post_init__(self):
        if self.kind not in ("sphere", "shape"):
            raise InteriorError(f"{self.label}: `kind` must be 'sphere' or 'shape', got "
                                f"{self.kind!r}")
        names = ("radius", "contrast") if self.kind == "sphere" else ("fraction", "contrast")
        object.__setattr__(self, "params", names)

    def _centre(self, ctx):
        return np.zeros(3) if self.centre is None else np.asarray(self.centre, float)

    def defaults(self, ctx):
        size = {"radius": 0.4 * ctx.r_eq} if self.kind == "sphere" else {"fraction": 0.4}
        return {**size, "contrast": 0.3}

    def bounds(self, ctx):
        size = ({"radius": (0.02 * ctx.r_eq, 1.5 * ctx.r_eq)} if self.kind == "sphere"
                else {"fraction": (0.02, 0.98)})
        return {**size, "contrast": tuple(self.contrast_range)}

    def core_region(self, ctx, p):
        """The core as a region of :mod:`flybyinv.body.regions` (it may cross the surface)."""
        c = self._centre(ctx)
        if self.kind == "sphere":
            return R.Ball(c, p["radius"])
        return R.ScaledShape(c, p["fraction"])

    def region(self, ctx, p):
        return ctx.moments(self.core_region(ctx, p))

    def check(self, ctx, p):
        c = self._centre(ctx)
        if not ctx.contains(c):
            return f"{self.label}: the core's centre {c.tolist()} m is not inside the shape"
        if self.kind == "sphere":
            why = ctx.inexact(self.core_region(ctx, p))
            return f"{self.label}: {why} (approximated)" if why else ""
        if not np.all(ctx.shape.contains(c + p["fraction"] * (ctx.vertices - c))):
            return (f"{self.label}: the shape scaled by {p['fraction']:.3g} about the centre "
                    "is not inside the shape (not star-shaped about it)")
        return ""


@dataclass(frozen=True)
class HalfSpace(Component):
    """The part of the shape beyond the plane ``normal . x = split`` (m): a denser lobe."""

    normal: tuple = (1.0, 0.0, 0.0)
    params: tuple = ("split", "contrast")

    def __post_init__(self):
        n = np.asarray(self.normal, float).reshape(3)
        if not (np.all(np.isfinite(n)) and np.linalg.norm(n) > 0):
            raise InteriorError(f"{self.label}: `normal` must be a finite non-zero 3-vector")
        object.__setattr__(self, "normal", tuple((n / np.linalg.norm(n)).tolist()))

    def _range(self, ctx):
        proj = ctx.vertices @ np.asarray(self.normal)
        return float(proj.min()), float(proj.max())

    def defaults(self, ctx):
        return {"split": float(np.asarray(self.normal) @ ctx.centroid), "contrast": 0.3}

    def bounds(self, ctx):
        lo, hi = self._range(ctx)
        pad = 0.05 * (hi - lo)
        return {"split": (lo + pad, hi - pad), "contrast": (-1.0, 20.0)}

    def region(self, ctx, p):
        return ctx.moments(R.HalfSpace(self.normal, p["split"]))


@dataclass(frozen=True)
class Hypothesis:
    """A named density hypothesis: components and the values of the parameters held fixed.

    Parameters are named ``"<label>.<param>"`` (e.g. ``"lump.x"``, ``"core.contrast"``); those
    in ``fixed`` are held at the given value, the rest are fitted.
    """

    name: str
    components: tuple = ()
    fixed: dict = field(default_factory=dict)
    description: str = ""

    def __post_init__(self):
        object.__setattr__(self, "components", tuple(self.components))
        labels = [c.label for c in self.components]
        if len(set(labels)) != len(labels):
            raise InteriorError(f"hypothesis {self.name!r}: component labels must be unique, "
                                f"got {labels}")
        known = {f"{c.label}.{p}" for c in self.components for p in c.params}
        unknown = sorted(set(self.fixed) - known)
        if unknown:
            raise InteriorError(f"hypothesis {self.name!r}: unknown fixed parameter(s) "
                                f"{unknown}; known: {sorted(known)}")
        object.__setattr__(self, "fixed", {k: float(v) for k, v in self.fixed.items()})

    @property
    def all_names(self) -> tuple:
        return tuple(f"{c.label}.{p}" for c in self.components for p in c.params)

    @property
    def free_names(self) -> tuple:
        return tuple(n for n in self.all_names if n not in self.fixed)

    def with_fixed(self, **values) -> Hypothesis:
        """A copy with more parameters fixed (keyword ``label__param=value``)."""
        extra = {k.replace("__", "."): v for k, v in values.items()}
        return dataclasses.replace(self, fixed={**self.fixed, **extra})

    def bind(self, shape_or_ctx) -> BoundHypothesis:
        ctx = shape_or_ctx if isinstance(shape_or_ctx, ShapeContext) else ShapeContext(shape_or_ctx)
        return BoundHypothesis(self, ctx)


class BoundHypothesis:
    """A :class:`Hypothesis` on one shape: free parameters -> moments and measured quantities."""

    def __init__(self, hyp: Hypothesis, ctx: ShapeContext):
        self.hypothesis, self.ctx = hyp, ctx
        defaults, bounds = {}, {}
        for c in hyp.components:
            defaults.update({f"{c.label}.{k}": float(v) for k, v in c.defaults(ctx).items()})
            bounds.update({f"{c.label}.{k}": tuple(map(float, v))
                           for k, v in c.bounds(ctx).items()})
        self.defaults = {**defaults, **hyp.fixed}
        self.names = hyp.free_names
        self.x0 = np.array([self.defaults[n] for n in self.names])
        self.lower = np.array([bounds[n][0] for n in self.names])
        self.upper = np.array([bounds[n][1] for n in self.names])
        self.x0 = np.clip(self.x0, self.lower, self.upper)
        bad = self.violations(self.x0, fixed_only=True)
        if bad:
            raise InteriorError(f"hypothesis {hyp.name!r}: " + "; ".join(bad))

    TRIAL_CONTRASTS = (-0.95, -0.5, 0.5, 2.0)
    """Contrasts tried by :meth:`data_starts` for a ball whose contrast is free (a void to a
    dense lump): the offset fixes the direction of the ball, the contrast its distance."""

    def data_starts(self, data) -> list:
        """Starts informed by the measured offset: each free-position ball placed where it
        would by itself move the centre of mass from the uniform body's to the measured one
        (balls share the shift equally), for each of :data:`TRIAL_CONTRASTS` when the contrast
        is free (its own value when fixed); [] without an offset measurement or free ball."""
        if "offset" not in data.blocks:
            return []
        shift = np.asarray(data.y[:3]) - self.ctx.centroid
        balls = [c for c in self.hypothesis.components
                 if type(c) is Ball and any(f"{c.label}.{ax}" in self.names for ax in "xyz")]
        if not balls:
            return []
        free = any(f"{c.label}.contrast" in self.names for c in balls)
        out = []
        for trial in (self.TRIAL_CONTRASTS if free else (None,)):
            x = self.x0.copy()
            v = self.values(x)
            for c in balls:
                a = v[f"{c.label}.radius"]
                d = v[f"{c.label}.contrast"] if trial is None else trial
                f = d * 4.0 / 3.0 * math.pi * a ** 3 / self.ctx.volume
                if f == 0.0:                      # a ball of no contrast moves nothing
                    continue
                p = self.ctx.centroid + shift / len(balls) * (1.0 + f) / f
                for k, ax in enumerate("xyz"):    # only the free coordinates (a fixed one stays)
                    if f"{c.label}.{ax}" in self.names:
                        x[self.names.index(f"{c.label}.{ax}")] = p[k]
                if f"{c.label}.contrast" in self.names:
                    x[self.names.index(f"{c.label}.contrast")] = d
            out.append(np.clip(x, self.lower, self.upper))
        return out

    def values(self, x) -> dict:
        """All parameter values (fixed and free ``x``) by name."""
        v = dict(self.defaults)
        v.update(zip(self.names, np.asarray(x, float).tolist(), strict=True))
        return v

    def _component_params(self, c, v):
        return {p: v[f"{c.label}.{p}"] for p in c.params}

    def violations(self, x, fixed_only=False) -> list:
        """Reasons why parameters ``x`` are unphysical (lumps outside the shape ...)."""
        v = self.values(x)
        out = []
        for c in self.hypothesis.components:
            own = [f"{c.label}.{p}" for p in c.params]
            geometric = [n for n in own if not n.endswith(".contrast")]
            if fixed_only and any(n in self.names for n in geometric):
                continue
            msg = c.check(self.ctx, self._component_params(c, v))
            if msg:
                out.append(msg)
        return out

    def pieces(self, x) -> list:
        """The hypothesis at ``x`` as ``[(weight, region), ...]`` of :mod:`flybyinv.body.regions`
        on top of the background (density 1 on the whole shape): each component's contrast on
        its region; a void ``density - 1`` on itself and ``-contrast`` of each core on its
        overlap with that core (as :meth:`flybyinv.body.RubblePile.pieces`)."""
        v = self.values(x)
        comps = self.hypothesis.components
        cores = [(c, self._component_params(c, v)) for c in comps if isinstance(c, Core)]
        out = []
        for c in comps:
            p = self._component_params(c, v)
            if not isinstance(c, Void):
                region = c.core_region(self.ctx, p) if isinstance(c, Core) else (
                    c.ball(p) if isinstance(c, Ball) else R.HalfSpace(c.normal, p["split"]))
                out.append((p["contrast"], region))
                continue
            out.append((c.density - 1.0, c.ball(p)))
            for core, cp in cores:
                region = core.core_region(self.ctx, cp)
                overlap = R.Overlap(c.ball(p), region) if isinstance(region, R.Ball) else c.ball(p)
                out.append((-cp["contrast"], overlap))   # a shape core: the void taken inside
        return out

    def raw_moments(self, x) -> np.ndarray:
        """Mass moments (20,) at free parameters ``x`` (background density 1)."""
        raw = self.ctx.raw.copy()
        for weight, region in self.pieces(x):
            if weight != 0.0:
                raw += weight * self.ctx.moments(region)
        return raw

    def predict(self, x, blocks) -> np.ndarray:
        return predict_blocks(self.raw_moments(x), blocks)

    def jacobian(self, x, blocks, rel_step: float = 1e-4) -> np.ndarray:
        """d predict / d x (k, p): central differences, step ``rel_step`` x body size for lengths
        and ``rel_step`` x max(1, |x|) for contrasts and fractions."""
        x = np.asarray(x, float)
        J = np.empty((sum({"offset": 3, "ratios": 5, "moments3": 7}[b] for b in blocks), x.size))
        for j, name in enumerate(self.names):
            dimensionless = name.endswith((".contrast", ".fraction"))
            h = rel_step * (max(1.0, abs(x[j])) if dimensionless else self.ctx.size)
            xp, xm = x.copy(), x.copy()
            xp[j] += h
            xm[j] -= h
            J[:, j] = (self.predict(xp, blocks) - self.predict(xm, blocks)) / (2.0 * h)
        return J
