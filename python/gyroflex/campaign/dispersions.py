"""Dispersions: how run i's parameter values are drawn.

Three kinds, each a `[[dispersion]]` table of the spec:

* a parameter (`parameter = "bus.mass"`, or a vector `"bus.com"` meaning
  `bus.com[1..3]`, one draw per component), with `distribution`
  - `normal`: `mean` (default: the FMU's start value), `sigma` or
    `relative_sigma` (times |mean|);
  - `uniform`: `low`/`high`, or `half_width` or `relative` (times |mean|)
    around the mean;
  - `truncated_normal`: as `normal`, cut at `limit` sigmas (default 3) by
    redrawing;
  every number may be a list with one entry per component;
* `kind = "inertia"`, `body = "bus"`: the body's tensor (`inertia[1..3]`,
  `inertia_products[1..3]`, tensor elements) dispersed so it stays
  physical: each principal moment scaled by `1 + d` (`relative`: d uniform
  in ±relative; or `relative_sigma`: truncated normal at 3 sigma), the
  principal axes turned by a random rotation of angle N(0, `rotation_deg`),
  and a draw that breaks the triangle inequality J1 + J2 >= J3 redrawn;
* `kind = "misalignment"`, `device = "cmg1"` (or `devices = [...]`): the
  device's `gimbal_axis[1..3]` and `spin_axis[1..3]` turned together by one
  random rotation (axis uniform on the sphere, angle N(0, `sigma_deg`)), so
  they stay unit and orthogonal.

Reproducibility: run i, dispersion d draws from
`numpy.random.Generator(PCG64(SeedSequence(seed, spawn_key=(i, d))))`, so
its values depend only on (seed, i, d): not on the number of workers, the
order runs are done in, nor on the other dispersions.
"""

import dataclasses

import numpy as np

DISTRIBUTIONS = ("normal", "uniform", "truncated_normal")
MAX_REDRAWS = 1000


def rng_for(seed, run_id, index):
    """The generator of dispersion `index` in run `run_id`."""
    return np.random.Generator(np.random.PCG64(np.random.SeedSequence(seed, spawn_key=(run_id, index))))


def expand(name, known):
    """`name` itself if `known` has it, else its components `name[1..]`."""
    if name in known:
        return [name]
    parts = []
    while f"{name}[{len(parts) + 1}]" in known:
        parts.append(f"{name}[{len(parts) + 1}]")
    if not parts:
        raise KeyError(name)
    return parts


def rotation(axis_angle):
    """The rotation matrix of a rotation vector (Rodrigues' formula)."""
    angle = float(np.linalg.norm(axis_angle))
    if angle == 0.0:
        return np.eye(3)
    k = np.asarray(axis_angle, dtype=float) / angle
    kx = np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])
    return np.eye(3) + np.sin(angle) * kx + (1.0 - np.cos(angle)) * (kx @ kx)


def random_rotation(rng, sigma_rad):
    """A rotation about an axis uniform on the sphere by an angle N(0, sigma)."""
    axis = rng.standard_normal(3)
    axis /= np.linalg.norm(axis)
    return rotation(axis * rng.normal(0.0, sigma_rad))


def _truncated_normal(rng, limit):
    for _ in range(MAX_REDRAWS):
        z = rng.standard_normal()
        if abs(z) <= limit:
            return z
    raise RuntimeError(f"truncated normal: no draw within {limit} sigma in {MAX_REDRAWS} tries")


def _per_component(value, n, where):
    if value is None:
        return [None] * n
    if isinstance(value, list):
        if len(value) != n:
            raise ValueError(f"{where}: expected {n} values, found {len(value)}")
        return [float(v) for v in value]
    return [float(value)] * n


@dataclasses.dataclass(frozen=True)
class ParameterDispersion:
    parameter: str
    distribution: str
    settings: dict

    def names(self, known):
        return expand(self.parameter, known)

    def sample(self, rng, nominal):
        names = self.names(nominal)
        n = len(names)
        s = {k: _per_component(v, n, k) for k, v in self.settings.items()}
        out = {}
        for j, name in enumerate(names):
            mean = s["mean"][j] if s.get("mean", [None] * n)[j] is not None else nominal[name]
            out[name] = self._draw(rng, mean, {k: v[j] for k, v in s.items()})
        return out

    def _draw(self, rng, mean, c):
        if self.distribution == "uniform":
            if c.get("low") is not None:
                return float(rng.uniform(c["low"], c["high"]))
            half = c["half_width"] if c.get("half_width") is not None else c["relative"] * abs(mean)
            return float(mean + rng.uniform(-half, half))
        sigma = c["sigma"] if c.get("sigma") is not None else c["relative_sigma"] * abs(mean)
        if self.distribution == "normal":
            return float(mean + sigma * rng.standard_normal())
        limit = c.get("limit") if c.get("limit") is not None else 3.0
        return float(mean + sigma * _truncated_normal(rng, limit))


@dataclasses.dataclass(frozen=True)
class InertiaDispersion:
    body: str
    relative: float
    relative_sigma: float
    rotation_deg: float

    def names(self, known):
        return [f"{self.body}.inertia[{k}]" for k in (1, 2, 3)] + [
            f"{self.body}.inertia_products[{k}]" for k in (1, 2, 3)
        ]

    def tensor(self, nominal):
        ixx, iyy, izz, ixy, ixz, iyz = (nominal[n] for n in self.names(nominal))
        return np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]])

    def sample(self, rng, nominal):
        moments, axes = np.linalg.eigh(self.tensor(nominal))
        for _ in range(MAX_REDRAWS):
            if self.relative_sigma:
                scale = 1.0 + self.relative_sigma * np.array([_truncated_normal(rng, 3.0) for _ in range(3)])
            else:
                scale = 1.0 + rng.uniform(-self.relative, self.relative, 3)
            turn = random_rotation(rng, np.radians(self.rotation_deg)) @ axes
            new = moments * scale
            if is_physical(new):
                j = turn @ np.diag(new) @ turn.T
                j = 0.5 * (j + j.T)
                values = [j[0, 0], j[1, 1], j[2, 2], j[0, 1], j[0, 2], j[1, 2]]
                return dict(zip(self.names(nominal), map(float, values)))
        raise RuntimeError(f"inertia of {self.body}: no physical draw in {MAX_REDRAWS} tries")


def is_physical(moments):
    """Principal moments of a rigid body: positive, each at most the sum of the others."""
    m = np.sort(np.asarray(moments, dtype=float))
    return bool(m[0] > 0.0 and m[0] + m[1] >= m[2])


@dataclasses.dataclass(frozen=True)
class MisalignmentDispersion:
    devices: tuple
    sigma_deg: float

    def names(self, known):
        return [f"{d}.{axis}[{k}]" for d in self.devices for axis in ("gimbal_axis", "spin_axis") for k in (1, 2, 3)]

    def sample(self, rng, nominal):
        out = {}
        for d in self.devices:
            turn = random_rotation(rng, np.radians(self.sigma_deg))
            for axis in ("gimbal_axis", "spin_axis"):
                names = [f"{d}.{axis}[{k}]" for k in (1, 2, 3)]
                v = turn @ np.array([nominal[n] for n in names])
                out.update(zip(names, map(float, v)))
        return out


def _parameter_dispersion(table, where):
    allowed = {
        "kind",
        "parameter",
        "distribution",
        "mean",
        "sigma",
        "relative_sigma",
        "low",
        "high",
        "half_width",
        "relative",
        "limit",
    }
    extra = sorted(set(table) - allowed)
    if extra:
        raise ValueError(f"{where}: unknown field {extra[0]!r}")
    if "parameter" not in table:
        raise ValueError(f"{where}.parameter: required")
    dist = table.get("distribution")
    if dist not in DISTRIBUTIONS:
        raise ValueError(f"{where}.distribution: expected one of {', '.join(DISTRIBUTIONS)}, found {dist!r}")
    given = {k for k in table if k not in {"kind", "parameter", "distribution", "mean", "limit"}}
    needs = [{"low", "high"}, {"half_width"}, {"relative"}] if dist == "uniform" else [{"sigma"}, {"relative_sigma"}]
    if given not in needs:
        options = " or ".join("+".join(sorted(n)) for n in needs)
        raise ValueError(f"{where}: a {dist} dispersion takes {options}, found {sorted(given)}")
    settings = {
        k: table[k]
        for k in ("mean", "sigma", "relative_sigma", "low", "high", "half_width", "relative", "limit")
        if k in table
    }
    return ParameterDispersion(table["parameter"], dist, settings)


def parse_dispersion(table, where):
    """One `[[dispersion]]` table as a dispersion object (ValueError names the field)."""
    from .spec import SpecError

    try:
        kind = table.get("kind", "parameter")
        if kind == "parameter":
            return _parameter_dispersion(table, where)
        if kind == "inertia":
            extra = sorted(set(table) - {"kind", "body", "relative", "relative_sigma", "rotation_deg"})
            if extra or "body" not in table or ("relative" in table) == ("relative_sigma" in table):
                raise ValueError(f"{where}: an inertia dispersion takes body, relative or relative_sigma, rotation_deg")
            return InertiaDispersion(
                table["body"],
                float(table.get("relative", 0.0)),
                float(table.get("relative_sigma", 0.0)),
                float(table.get("rotation_deg", 0.0)),
            )
        if kind == "misalignment":
            devices = table.get("devices", [table["device"]] if "device" in table else [])
            extra = sorted(set(table) - {"kind", "device", "devices", "sigma_deg"})
            if extra or not devices or "sigma_deg" not in table:
                raise ValueError(f"{where}: a misalignment dispersion takes device (or devices) and sigma_deg")
            return MisalignmentDispersion(tuple(devices), float(table["sigma_deg"]))
        raise ValueError(f"{where}.kind: expected parameter, inertia or misalignment, found {kind!r}")
    except ValueError as e:
        raise SpecError(str(e)) from e


def sample_run(dispersions, seed, run_id, nominal):
    """Run `run_id`'s dispersed values: {FMU name: value}, in dispersion order."""
    values = {}
    for index, d in enumerate(dispersions):
        values.update(d.sample(rng_for(seed, run_id, index), nominal))
    return values
