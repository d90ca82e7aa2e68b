"""A law closed around a batch of linear plants (``(N, n, n)`` arrays), continuous or sampled.

Used by the sweep's batched eigenvalues, the frequency responses of the plots and the
simulator's step-size rule.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from typing import TYPE_CHECKING

import numpy as np

from maglev_design.errors import UsageError
from maglev_design.sim.statespace import zoh

if TYPE_CHECKING:
    from maglev_design.sim.law import Law


@dataclass(frozen=True)
class LinearLoop:
    """A law closed around ``N`` linear plants: ``z' = A z + Br r + Brd dr/dt``, ``y = C z``."""

    A: np.ndarray  # (N, nz, nz)
    Br: np.ndarray  # (N, nz, 1)
    Brd: np.ndarray  # (N, nz, 1): impulse input of a continuous derivative on r (zero otherwise)
    C: np.ndarray  # (N, 1, nz)
    dt: float | None
    # the loop broken at the law output v: z' = Aol z + Bol v_in, v_out = Col z
    Aol: np.ndarray
    Bol: np.ndarray
    Col: np.ndarray
    #: the fed-back (measured) signal ``y_m = Cm z``: the plant output through the feedback blocks
    Cm: np.ndarray | None = None

    @cached_property
    def _eigenvalues(self) -> tuple[np.ndarray, np.ndarray]:
        """Closed- and open-loop poles, ``(N, nz)`` each, computed once per loop (the margins'
        polish evaluates the loop gain one frequency at a time)."""
        return np.linalg.eigvals(self.A), np.linalg.eigvals(self.Aol)

    def poles(self) -> np.ndarray:
        """Closed-loop poles, ``(N, nz)`` (batched ``numpy.linalg.eigvals``)."""
        return self._eigenvalues[0].copy()

    def loop_gain(self, w: np.ndarray) -> np.ndarray:
        """``L(jw)`` (or ``L(e^{jwT})``), ``(N, len(w))``, of the loop broken at the law output.

        The closed loop is ``1 + L = 0`` (negative-feedback convention, whatever the design's sign).
        SISO: ``det(xI - Aol - Bol Col) = det(xI - Aol)·(1 - Col (xI - Aol)^-1 Bol)``, so
        ``L = prod(x - p_cl)/prod(x - p_ol) - 1`` from two batched eigvals (robust to repeated
        poles), taken as a product of the ratios ``(x - p_cl_i)/(x - p_ol_i)``: bounded factors,
        no overflow, a few flops per pole instead of two complex logarithms and an exponential.
        The sum-of-logs form it replaces was ~8x slower and, where ``|L|`` is small, lost one to
        two more digits to the ``- 1`` (against a 40-digit reference); both checks, and one
        against python-control's state-space response, are in ``tests/test_margins.py``.
        """
        x = np.exp(1j * w * self.dt) if self.dt else 1j * w
        p_cl, p_ol = self._eigenvalues
        ratio = np.ones((p_cl.shape[0], x.shape[0]), complex)
        top, bottom = np.empty_like(ratio), np.empty_like(ratio)
        with np.errstate(all="ignore"):  # in place: no fresh (N, F) temporaries per pole
            for i in range(p_cl.shape[1]):
                np.subtract(x, p_cl[:, i : i + 1], out=top)
                np.subtract(x, p_ol[:, i : i + 1], out=bottom)
                np.divide(top, bottom, out=top)
                ratio *= top
        ratio -= 1.0
        return ratio


def _blk(A, batch):
    return np.broadcast_to(A, (*batch, *A.shape[-2:])) if A.ndim == 2 else A


_NO_BLOCK = (np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0)), np.ones((1, 1)))


@dataclass(frozen=True)
class _PlantPath:
    """Plant plus forward/feedback blocks, ``zc = [x, xf, xb]`` driven by the law output ``v``."""

    A: np.ndarray  # (N, nzc, nzc)
    B: np.ndarray  # (N, nzc, 1)
    Mx: np.ndarray  # x from zc
    Mym: np.ndarray  # measured output from zc
    Mymd: np.ndarray  # its rate from zc (C B = 0)


def _plant_path(A, B, C, fwd, fbk) -> _PlantPath:
    N, n = A.shape[0], A.shape[-1]
    batch = (N,)
    eye = np.eye
    Af, Bf, Cf, Df = (_blk(np.asarray(M, float), batch) for M in (fwd or _NO_BLOCK))
    Ab, Bb, Cb, Db = (_blk(np.asarray(M, float), batch) for M in (fbk or _NO_BLOCK))
    nf, nb = Af.shape[-1], Ab.shape[-1]
    nzc = n + nf + nb
    Azc = np.zeros((N, nzc, nzc))
    Azc[:, :n, :n] = A
    Azc[:, :n, n : n + nf] = B @ Cf
    Azc[:, n : n + nf, n : n + nf] = Af
    Azc[:, n + nf :, :n] = Bb @ C
    Azc[:, n + nf :, n + nf :] = Ab
    Bzc = np.concatenate([B @ Df, Bf, np.zeros((N, nb, 1))], axis=1)
    Mx = np.broadcast_to(np.hstack([eye(n), np.zeros((n, nf + nb))]), (N, n, nzc))
    Mxb = np.broadcast_to(np.hstack([np.zeros((nb, n + nf)), eye(nb)]), (N, nb, nzc))
    Mym = Db @ C @ Mx + Cb @ Mxb  # (N, 1, nzc)
    Mymd = Db @ C @ A @ Mx + Cb @ (Ab @ Mxb + Bb @ C @ Mx)  # dy_m/dt (C B = 0)
    return _PlantPath(Azc, Bzc, Mx, Mym, Mymd)


def _law_blocks(law: Law, batch):
    nc = law.A.shape[0]
    return tuple(
        _blk(np.asarray(M, float).reshape(s), batch)
        for M, s in (
            (law.A, (nc, nc)),
            (law.B, (nc, law.n_inputs)),
            (law.C, (1, nc)),
            (law.D, (1, law.n_inputs)),
        )
    )


def linear_loop(
    law: Law,
    A: np.ndarray,
    B: np.ndarray,
    C: np.ndarray,
    fwd=None,
    fbk=None,
    plant_dt: float | None = None,
) -> LinearLoop:
    """Close ``law`` around ``N`` linear plants (``A (N,n,n)``, ``B (N,n,1)``, ``C (N,1,n)``, ``D = 0``).

    ``fwd``/``fbk`` are the forward/feedback blocks as ``(A, B, C, D)`` (each possibly batched).
    ``plant_dt``: the plants are given in discrete time (``A, B`` are Phi, Gamma at that sample
    time), so the sampled law closes around them as they are, without a ZOH step.
    """
    if plant_dt is not None and (
        law.dt is None or not np.isclose(law.dt, plant_dt) or fwd or fbk or law.delay
    ):
        raise UsageError(
            f"a plant given in discrete time (T = {plant_dt:g} s) takes a law sampled at that T, "
            "without loop blocks or a computation delay"
        )
    N, n = A.shape[0], A.shape[-1]
    path = _plant_path(A, B, C, fwd, fbk)
    Ac, Bc, Cc, Dc = _law_blocks(law, (N,))
    col = lambda M, j: M[..., j : j + 1]  # noqa: E731
    Dy, Dx = col(Dc, 1), Dc[..., 2 : 2 + n]
    Dyd = col(Dc, law.col_ydot)
    By, Bx = col(Bc, 1), Bc[..., 2 : 2 + n]
    Vz = Dy @ path.Mym + Dx @ path.Mx + (Dyd @ path.Mymd if law.dt is None else 0.0)
    Xz = By @ path.Mym + Bx @ path.Mx  # law state input from zc (N, nc, nzc)
    Cy = C @ path.Mx
    if law.dt is None:
        return _continuous_loop(law, path, (Ac, Bc, Cc, Dc), Vz, Xz, Cy)
    return _sampled_loop(law, path, (Ac, Bc, Cc, Dc), Vz, Xz, Cy, held=plant_dt is not None)


def _continuous_loop(law: Law, path: _PlantPath, lawm, Vz, Xz, Cy) -> LinearLoop:
    """Loop broken at ``v``: ``z = [zc, xc]``; closed by ``v = Col z``."""
    Ac, Bc, Cc, Dc = lawm
    N, nzc = path.A.shape[0], path.A.shape[-1]
    nc = law.A.shape[0]
    Aol = np.zeros((N, nzc + nc, nzc + nc))
    Bol = np.concatenate([path.B, np.zeros((N, nc, 1))], axis=1)
    Col = np.concatenate([Vz, Cc], axis=2)
    Aol[:, :nzc, :nzc] = path.A
    Aol[:, nzc:, :nzc] = Xz
    Aol[:, nzc:, nzc:] = Ac
    Acl = Aol + Bol @ Col
    Br = np.concatenate([path.B @ Dc[..., 0:1], Bc[..., 0:1]], axis=1)
    rd = law.col_rdot
    Brd = np.concatenate([path.B @ Dc[..., rd : rd + 1], Bc[..., rd : rd + 1]], axis=1)
    Ccl = np.concatenate([Cy, np.zeros((N, 1, nc))], axis=2)
    Cm = np.concatenate([path.Mym, np.zeros((N, 1, nc))], axis=2)
    return LinearLoop(Acl, Br, Brd, Ccl, None, Aol, Bol, Col, Cm)


def _sampled_loop(law: Law, path: _PlantPath, lawm, Vz, Xz, Cy, held: bool = False) -> LinearLoop:
    """ZOH of the plant path over ``T`` (``held``: it is Phi, Gamma already); a computation delay
    ``tau`` adds the held old output."""
    Ac, _, Cc, Dc = lawm
    N, nzc = path.A.shape[0], path.A.shape[-1]
    nc = law.A.shape[0]
    T, tau = law.dt, law.delay
    if not 0 <= tau <= T:
        raise UsageError(f"the computation delay must be between 0 and the sample time T = {T:g} s")
    Phi, Gam = (path.A, path.B) if held else zoh(path.A, path.B, T)
    if tau > 0:
        Phi2, Gnew = zoh(path.A, path.B, T - tau)
        _, G1 = zoh(path.A, path.B, tau)
        Gold = Phi2 @ G1
    else:
        Gnew, Gold = Gam, None
    nd = 1 if Gold is not None else 0
    nz = nzc + nc + nd
    Aol = np.zeros((N, nz, nz))
    Aol[:, :nzc, :nzc] = Phi
    Aol[:, nzc : nzc + nc, :nzc] = Xz
    Aol[:, nzc : nzc + nc, nzc : nzc + nc] = Ac
    Bol = np.zeros((N, nz, 1))
    Bol[:, :nzc] = Gnew
    if nd:
        Aol[:, :nzc, nz - 1 :] = Gold
        Bol[:, nz - 1 :] = 1.0
    Col = np.concatenate([Vz, Cc, np.zeros((N, 1, nd))], axis=2)
    Acl = Aol + Bol @ Col
    Dr, Br_ = Dc[..., 0:1], lawm[1][..., 0:1]
    Br = np.concatenate([Gnew @ Dr, Br_, Dr if nd else np.zeros((N, 0, 1))], axis=1)
    Ccl = np.concatenate([Cy, np.zeros((N, 1, nc + nd))], axis=2)
    Cm = np.concatenate([path.Mym, np.zeros((N, 1, nc + nd))], axis=2)
    return LinearLoop(Acl, Br, np.zeros_like(Br), Ccl, T, Aol, Bol, Col, Cm)
