"""The forms of the kinematic equation as right-hand sides on flat real state arrays.

| form | state | equation | constraint |
| --- | --- | --- | --- |
| ``"dual_tensor"`` | **R**, 18 reals | Ṙ = ω̃**R** (Eq. 70) / **R**ω̃_B (Eq. 74) | **R****R**ᵀ = I, det = 1 |
| ``"dual_quaternion"`` | q̂, 8 reals | q̂̇ = ½**ω**q̂ (Eq. 75) / ½q̂**ω**_B (Eq. 76) | |q̂| = 1 |
| minimal (``"euler"``, Cayley-n, caym) | **v**, 6 reals | **v̇** = T⁻¹**ω** / T^{−T}**ω**_B (Eq. 83, 85, 90, 91) | none |

State layouts (last axis): dual tensor [Re **R** row-major (9), Du **R** (9)]; dual quaternion
[r (w, x, y, z), s (w, x, y, z)]; coordinates [Re **v** (3), Du **v** (3)].

The non-minimal forms are projected back onto their constraint after every accepted step
(the *projection method*, Hairer–Lubich–Wanner, *Geometric Numerical Integration* §IV.4):
q̂ ↦ q̂/|q̂| (|r| = 1, ⟨r, s⟩ = 0) and **R** ↦ (I + ερ̃)Q with Q the orthogonal polar factor of
Re **R** and ρ = vect(Du(**R**)Qᵀ) (Theorem 1); the projection changes the state by the size
of the local error only.
"""

from __future__ import annotations

import numpy as np

from ..algebra import DualTensor, DualVector
from ..quaternion import DualQuaternion, dual_quaternion_from_dual_tensor
from ..quaternion.tensor_maps import dual_tensor_from_dual_quaternion
from .charts import Chart

__all__ = ["Form", "DualTensorForm", "DualQuaternionForm", "MinimalForm", "StageFailure"]


class StageFailure(Exception):
    """A stage of a step left the chart's safe region (internal: the step is rejected)."""


class Form:
    """Base class: ``size`` reals per batch element; ``minimal`` forms carry a chart."""

    name = ""
    size = 0
    minimal = False

    def derivative(self, y: np.ndarray, twist: DualVector, frame: str) -> np.ndarray:
        raise NotImplementedError

    def project(self, y: np.ndarray) -> np.ndarray:
        return y

    def defect(self, y: np.ndarray) -> np.ndarray:
        """Constraint defect per batch element (0 for minimal forms)."""
        return np.zeros(y.shape[:-1])


class DualTensorForm(Form):
    """**R** = (I + εp̃)Q as 18 reals: Ṙ = ω̃**R** (spatial, Eq. 70) or **R**ω̃_B (body, Eq. 74)."""

    name = "dual_tensor"
    size = 18

    @staticmethod
    def pack(R: DualTensor) -> np.ndarray:
        b = R.batch_shape
        return np.concatenate([R.real.reshape(b + (9,)), R.dual.reshape(b + (9,))], -1)

    @staticmethod
    def unpack(y: np.ndarray) -> DualTensor:
        b = y.shape[:-1]
        return DualTensor._new(y[..., :9].reshape(b + (3, 3)), y[..., 9:].reshape(b + (3, 3)))

    def initial(self, q0: DualQuaternion) -> np.ndarray:
        return self.pack(dual_tensor_from_dual_quaternion(q0))

    def derivative(self, y, twist, frame):
        R = self.unpack(y)
        W = ~twist
        return self.pack(W @ R if frame == "spatial" else R @ W)

    def project(self, y):
        R = self.unpack(y)
        U, _, Vt = np.linalg.svd(R.real)
        d = np.sign(np.linalg.det(U @ Vt))
        U = U * np.concatenate([np.ones(d.shape + (2,)), d[..., None]], -1)[..., None, :]
        Q = U @ Vt
        M = R.dual @ np.swapaxes(Q, -1, -2)
        rho = 0.5 * np.stack(
            [M[..., 2, 1] - M[..., 1, 2], M[..., 0, 2] - M[..., 2, 0], M[..., 1, 0] - M[..., 0, 1]],
            -1,
        )
        P = (~DualVector._new(rho, np.zeros_like(rho))).real
        return self.pack(DualTensor._new(Q, P @ Q))

    def defect(self, y):
        R = self.unpack(y)
        scale = np.maximum(1.0, np.max(np.abs(R.dual), axis=(-2, -1)))
        return R.orthogonality_defect() / scale

    def state(self, ys: np.ndarray) -> DualTensor:
        return self.unpack(ys)

    def poses(self, ys: np.ndarray) -> DualQuaternion:
        return dual_quaternion_from_dual_tensor(self.unpack(ys), check=False)


class DualQuaternionForm(Form):
    """q̂ as 8 reals: q̂̇ = ½**ω**q̂ (spatial, Eq. 75) or ½q̂**ω**_B (body, Eq. 76)."""

    name = "dual_quaternion"
    size = 8

    @staticmethod
    def unpack(y: np.ndarray) -> DualQuaternion:
        return DualQuaternion._new(y[..., :4], y[..., 4:])

    def initial(self, q0: DualQuaternion) -> np.ndarray:
        return np.concatenate([q0.real, q0.dual], -1)

    def derivative(self, y, twist, frame):
        q = self.unpack(y)
        w = DualQuaternion.from_vector(twist)
        d = w * q if frame == "spatial" else q * w
        return 0.5 * np.concatenate([d.real, d.dual], -1)

    def project(self, y):
        q = self.unpack(y).normalize()
        return np.concatenate([q.real, q.dual], -1)

    def defect(self, y):
        return self.unpack(y).unit_defect()

    def state(self, ys: np.ndarray) -> DualQuaternion:
        return self.unpack(ys)

    def poses(self, ys: np.ndarray) -> DualQuaternion:
        return self.unpack(ys)


class MinimalForm(Form):
    """Six coordinates of a chart: **v̇** = T⁻¹**ω** or T^{−T}**ω**_B (Eq. 83, 85, 90, 91).

    ``derivative`` raises :class:`StageFailure` where a stage state has come within
    ``reject_margin`` of the chart's singular set (or the tangent operator is singular there),
    so the integrator never evaluates the equation through a singularity.
    """

    size = 6
    minimal = True

    def __init__(self, chart: Chart, reject_margin: float):
        self.chart = chart
        self.name = chart.name
        self.reject_margin = float(reject_margin)

    @staticmethod
    def unpack(y: np.ndarray) -> DualVector:
        return DualVector._new(y[..., :3], y[..., 3:])

    @staticmethod
    def pack(v: DualVector) -> np.ndarray:
        return np.concatenate([v.real, v.dual], -1)

    def derivative(self, y, twist, frame):
        v = self.unpack(y)
        try:
            vd, margin = self.chart.rate_and_margin(v, twist, frame)
        except (ValueError, ZeroDivisionError, FloatingPointError) as exc:
            raise StageFailure(str(exc)) from None
        if not np.all(margin >= self.reject_margin):  # also catches NaN coordinates
            raise StageFailure(f"margin {float(np.min(margin)):.3g} < {self.reject_margin:.3g}")
        out = self.pack(vd)
        if not np.isfinite(out).all():
            raise StageFailure("non-finite coordinate rate")
        return out

    def state(self, ys: np.ndarray) -> DualVector:
        return self.unpack(ys)
