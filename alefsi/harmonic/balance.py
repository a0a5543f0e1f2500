"""Time-spectral harmonic balance (HB) for the periodic state of the ALE-FSI model (issue 19).

The periodic state of the SAME discrete model as the perturbation FEM (alefsi.perturbation: one
mixed P1 space M = (v, p, uhat), its residual R(w, wdot; p_in) with d/dt as an argument, its
Dirichlet and kinematic rows), at every order in beta, without time stepping or transient:

  phases       T_j = 2 pi j / N, j = 0..N-1, N = 2K + 1 (K harmonics); unknowns W_j = w(T_j).
  D            the Fourier spectral differentiation matrix of the N phases (odd N):
               D_jl = (1/2) (-1)^(j-l) / sin(pi (j-l)/N), D_jj = 0; exact for trig polynomials of
               degree <= K.  Wdot = D W (acting on the phase index).
  block residual
               F_j(W) = keep R(W_j, Wdot_j; p0 cos T_j) + K_A W_j + K_B Wdot_j + I_bc W_j - g_j:
               rows of R, except Dirichlet rows (w = g_j, g_j = p0 cos T_j on "dirichlet-p" inlet
               rows, else 0) and the kinematic rows of the solid vertices (v_j = (D uhat)_j).
  Jacobian     J = blockdiag(A'_j) + blockdiag(B'_j) (D x I),  A'_j = keep A_j + K_A + I_bc,
               B'_j = keep B_j + K_B,  A_j = dR/dw, B_j = dR/dwdot at phase j.
  block-circulant preconditioner
               the phase-averaged Jacobian  Jbar = I x Abar' + D x Bbar'  is block-circulant; in
               the Fourier basis of the phases it is block-diagonal, so
                   Jbar^{-1} R = IDFT_k[ (Abar' + i k Bbar')^{-1} DFT_k(R) ],  k = 0..K
               (negative k by conjugation: real phases in, real phases out), K + 1 sparse LU
               factorisations (k = 0 real, k >= 1 complex) kept for the whole solve.  At rest
               (precond="rest") k = 1 is the perturbation solver's first-order operator and k = 0
               its mean operator.
  oversampling (oversample = s > 1)
               the rows of R are evaluated at M = s N quadrature phases t_m (the trig interpolant
               of W and D W there) and projected back onto the harmonics 0..K (an M-point DFT), the
               Dirichlet and kinematic rows stay at the N phases: a Galerkin HB.  M >= 3K + 1 removes
               the aliasing of quadratic terms; an EVEN M also makes the cycle mean of the outlet
               backflow term Min(a.n, 0) v exact for a first-harmonic state (its non-smooth part is
               odd in T + pi, so its odd harmonics alias onto the mean only for odd M), which
               collocation on N = 2K + 1 (odd) phases is not (measured on the fast mesh, beta = 1e-4:
               <P>/beta off by 4e-3 of max|<P1>| at K = 1, 1e-5 to 3e-4 up to K = 7; 1e-5 at every K
               with s = 2).  The Jacobian is then Pq blockdiag_m(A'_m, B'_m) Iq, and the phase average
               of its blocks is again block-circulant: the same preconditioner.
  Newton       steps of two kinds: chord dW = -Jbar^{-1} F (the block-circulant operator as the
               Jacobian: no per-phase Jacobians, linear convergence at a rate O(beta) from the rest
               operators) and Krylov: J dW = -F by GMRES (scipy, restart `restart`) on J Jbar^{-1}
               (right preconditioning: the true residual is the one minimised), forcing term eta_k
               (inexact Newton, Eisenstat-Walker), per-phase Jacobians of every iterate ("newton") or
               of the first Krylov iterate ("frozen"); "auto" takes chord steps while each cuts |F|
               by chord_ratio, then Krylov steps, re-assembling the Jacobians after a step that
               did not cut |F| by chord_ratio.  The final residual is below tol x |b|
               (|b| the l2 norm of the inlet load vector at p0, the time domain's residual scale;
               RMS over the phases); backtracking on |F|.
  continuation in the load amplitude (p0, i.e. beta at fixed gamma, Wo) when Newton fails from
               the perturbation guess: harmonic k of the last solution scaled by s^max(k,1)
               (the mean by s^2) as the predictor, steps halved on failure.
  large amplitude (issue 26; LARGE_BETA and below): stalled Newton given up, eta_max forcing,
               GMRES restart 120, a preconditioner refreshed from the state, steps sized from the
               Krylov steps, a secant-corrected predictor, inverted states refused; progress lines,
               a time budget (BudgetExceeded), the last converged state on the error (state).

The algorithm (HarmonicBalance) depends only on the monolithic problem alefsi.fem.monolithic.
MonolithicProblem (the residual on the channel problem: forms, rows, assembly, sampling).
Pressure control, serial (one case per process; many cases: `sweep --engine mpi`).
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from alefsi.config.presets import preset
from alefsi.errors import NewtonError
from alefsi.output.results import reduce_series

__all__ = ["phases", "spectral_derivative_matrix", "fourier_coefficients", "trig_interpolate",
           "change_harmonics",
           "BlockCirculantPreconditioner", "HarmonicBalance", "HarmonicBalanceError", "BudgetExceeded",
           "PeriodicState",
           "default_K", "solve_periodic", "reduce_periodic"]

LU_OPTIONS = {"SymmetricMode": True, "DiagPivotThresh": 0.1}
# the large-amplitude path (issue 26): above LARGE_BETA, or in a continuation step, Newton gives up
# after STALL_STEPS steps in a row that each cut |F| by less than 1 - STALL (continuation then takes
# over), and a Krylov step that needed more than refresh_its GMRES iterations refactorises the
# block-circulant preconditioner from the phase average of this iterate's Jacobians; continuation
# steps are sized from the Krylov steps they took (TARGET_NEWTON) and predicted by the rescaled last
# state with the secant correction of the last two; a perturbation guess off by more than FAR times
# the load is not tried (continuation from the start); GMRES's forcing term is eta_max at every
# Krylov step with frozen Jacobians, restarted after LARGE_RESTART iterations.  At beta <= LARGE_BETA a solve that converges from the perturbation guess is
# unchanged.
LARGE_BETA = 0.05
STALL, STALL_STEPS = 0.7, 3
TARGET_NEWTON = 4
LARGE_RESTART = 120       # GMRES's restart on it (fast mesh, beta 0.25: 69 and 81 iterations
#                           where GMRES(40) took 132 and 108)
FAR = 1.0                 # a perturbation guess off by more than FAR loads: straight to continuation
JACOBIANS = ("auto", "chord", "frozen", "newton")


# =========================================================================== the time-spectral pieces
def phases(K: int) -> np.ndarray:
    """T_j = 2 pi j / N, j = 0..N-1, N = 2K + 1."""
    N = 2 * K + 1
    return 2.0 * math.pi * np.arange(N) / N


def spectral_derivative_matrix(N: int) -> np.ndarray:
    """The Fourier differentiation matrix of N (odd) equally spaced phases on [0, 2 pi):
    D_jl = (1/2) (-1)^(j-l) / sin(pi (j-l) / N) (j != l), D_jj = 0."""
    if N < 1 or N % 2 == 0:
        raise ValueError(f"the number of phases must be odd (got {N})")
    j = np.arange(N)
    d = j[:, None] - j[None, :]
    D = np.zeros((N, N))
    off = d != 0
    D[off] = 0.5 * (-1.0) ** d[off] / np.sin(math.pi * d[off] / N)
    return D


def fourier_coefficients(X: np.ndarray) -> np.ndarray:
    """c_k, k = 0..K, of N = 2K+1 phase samples X_j (axis 0): X_j = c_0 + 2 Re sum_k c_k e^{ikT_j}.
    The mean is c_0; the complex amplitude of harmonic k (X ~ Re[A_k e^{ikT}]) is A_k = 2 c_k."""
    return np.fft.rfft(np.asarray(X), axis=0) / X.shape[0]


def change_harmonics(X: np.ndarray, K: int) -> np.ndarray:
    """The phases of X (2K'+1 samples, axis 0) on 2K+1 phases: its harmonics 0..K' padded with
    zeros to K, or cut at K (the same trig polynomial when K >= K')."""
    N0, N = X.shape[0], 2 * K + 1
    if N0 == N:
        return X.copy()
    c = fourier_coefficients(X)
    out = np.zeros((K + 1,) + X.shape[1:], dtype=complex)
    m = min(c.shape[0], K + 1)
    out[:m] = c[:m]
    return np.fft.irfft(out * N, n=N, axis=0)


def trig_interpolate(X: np.ndarray, times: np.ndarray) -> np.ndarray:
    """The trigonometric polynomial through the N phase samples X_j (axis 0), at `times`."""
    c = fourier_coefficients(X)
    k = np.arange(c.shape[0])
    E = np.exp(1j * np.outer(times, k))                 # (nt, K+1)
    E[:, 1:] *= 2.0
    return np.real(np.tensordot(E, c, axes=(1, 0)))


# =========================================================================== the preconditioner
class BlockCirculantPreconditioner:
    """The exact inverse of the block-circulant operator I x A + D x B on N = 2K+1 phases:
    the DFT over the phases decouples it into the K + 1 sparse solves (A + i k B) x_k = r_k.

    `fixed` are identity rows of A and zero rows of B (the Dirichlet rows): they are eliminated
    (x_b = r_b, then L_ff x_f = r_f - L_fb r_b), and the free block is factorised by scipy's
    SuperLU in a reverse Cuthill-McKee order (measured on the fast mesh: 4-5x faster than
    SuperLU's COLAMD on the whole matrix, same accuracy)."""

    def __init__(self, A: sp.spmatrix, B: sp.spmatrix, K: int, fixed=()):
        from scipy.sparse.csgraph import reverse_cuthill_mckee
        self.K, self.N, n = K, 2 * K + 1, A.shape[0]
        self.fixed = np.asarray(fixed, dtype=np.int64)
        self.free = np.setdiff1d(np.arange(n), self.fixed)
        A, B = A.tocsr(), B.tocsr()
        Af, Bf = A[self.free], B[self.free]
        Aff, Bff = Af[:, self.free], Bf[:, self.free]
        self.Afb, self.Bfb = Af[:, self.fixed].tocsr(), Bf[:, self.fixed].tocsr()
        pattern = (abs(Aff) + abs(Bff)).tocsr()
        self.perm = reverse_cuthill_mckee((pattern + pattern.T).tocsr(), symmetric_mode=True)
        Aff, Bff = Aff[self.perm][:, self.perm], Bff[self.perm][:, self.perm]
        self.factor_times, self.lu = [], []
        for k in range(K + 1):
            t0 = time.perf_counter()
            L = (Aff if k == 0 else Aff + (1j * k) * Bff).tocsc()
            self.lu.append(spla.splu(L, permc_spec="NATURAL", options=LU_OPTIONS))
            self.factor_times.append(time.perf_counter() - t0)
        self.solves = 0
        self.solve_time = 0.0

    def mode_solve(self, k: int, r: np.ndarray) -> np.ndarray:
        """(A + i k B)^{-1} r with the kept factors (real for k = 0)."""
        r = np.real(r) if k == 0 else np.asarray(r, dtype=complex)
        x = np.zeros_like(r)
        rb = r[self.fixed]
        x[self.fixed] = rb
        rf = r[self.free] - self.Afb @ rb
        if k:
            rf = rf - (1j * k) * (self.Bfb @ rb)
        y = np.empty_like(rf)
        y[self.perm] = self.lu[k].solve(np.ascontiguousarray(rf[self.perm]))
        x[self.free] = y
        return x

    def solve(self, R: np.ndarray) -> np.ndarray:
        """Jbar^{-1} R for real phase values R (N, n) -> (N, n)."""
        t0 = time.perf_counter()
        Rh = np.fft.rfft(R, axis=0)
        Xh = np.empty_like(Rh)
        for k in range(self.K + 1):
            Xh[k] = self.mode_solve(k, Rh[k])
        self.solves += 1
        self.solve_time += time.perf_counter() - t0
        return np.fft.irfft(Xh, n=self.N, axis=0)


# =========================================================================== the adapter
# =========================================================================== the algorithm
class HarmonicBalanceError(NewtonError):
    """Newton-Krylov (or its continuation) failed.  str(): the reason alone, a few lines at most
    (the beta asked for and reached); `history` the residuals of the last attempt, `details` every
    attempt's residual and GMRES history (what run.log keeps), `record` the same as data, `state`
    the last converged PeriodicState of the continuation (None if none converged)."""

    def __init__(self, reason, history=(), record=None, *, state=None, details: str = ""):
        super().__init__(reason)
        self.history = list(history)
        self.record = record or {}
        self.state, self.details = state, details

    def retell(self, reason: str) -> None:
        """Replace the message (the reason) keeping the rest."""
        self.reason = str(reason)
        self.args = (self.reason,)


class BudgetExceeded(HarmonicBalanceError):
    """The solve ran longer than its time budget (HarmonicBalance.max_time): no continuation step
    catches it."""


@dataclass
class PeriodicState:
    """The converged phases and the record of how they were found."""
    K: int
    T: np.ndarray                # (N,) phases
    W: np.ndarray                # (N, n) states at the phases (scaled units)
    p_amp: float                 # inlet pressure amplitude p0 (scaled units)
    record: dict = field(default_factory=dict)

    @property
    def harmonics(self) -> np.ndarray:
        """c_k (K+1, n): W(T) = c_0 + 2 Re sum_k c_k e^{ikT}."""
        return fourier_coefficients(self.W)


class HarmonicBalance:
    """Newton-Krylov on the block residual of N = 2K+1 phases (module docstring), with the
    block-circulant preconditioner and continuation in the load amplitude."""

    def __init__(self, problem, K: int, *, tol: float = 1e-10,
                 max_newton: int = 15, restart: int = 40, max_krylov: int = 400,
                 eta_max: float = 1e-2, precond: str = "rest", jacobian: str = "auto",
                 chord_ratio: float = 0.2, anderson: int = 5, oversample: int = 2,
                 max_continuation: int = 12, max_time: float = 0.0, progress=None,
                 heartbeat: float = 20.0, follow: bool = True, refresh_its: int = 40):
        if not (isinstance(K, int) and K >= 1):
            raise ValueError(f"K must be an integer >= 1 (got {K!r})")
        if precond not in ("rest", "mean"):
            raise ValueError(f"precond must be 'rest' or 'mean' (got {precond!r})")
        if jacobian not in JACOBIANS:
            raise ValueError(f"jacobian must be one of {JACOBIANS} (got {jacobian!r})")
        self.pb, self.K, self.N = problem, K, 2 * K + 1
        self.T = phases(K)
        self.D = spectral_derivative_matrix(self.N)
        self.tol, self.max_newton, self.restart, self.max_krylov = tol, max_newton, restart, max_krylov
        self.eta_max, self.precond, self.jacobian, self.max_continuation = (
            eta_max, precond, jacobian, max_continuation)
        self.chord_ratio, self.anderson = chord_ratio, anderson
        # quadrature phases of the residual: the N phases (collocation) or M = oversample N
        # (the residual's harmonics 0..K by an M-point DFT: no aliasing of quadratic terms for
        # M >= 3K + 1, and the cycle means of the non-smooth backflow term to O(M^-2))
        if not (isinstance(oversample, int) and oversample >= 1):
            raise ValueError(f"oversample must be an integer >= 1 (got {oversample!r})")
        self.oversample = oversample
        M = oversample * self.N
        self.Tq = 2.0 * math.pi * np.arange(M) / M
        self.Iq = self.Pq = None
        if oversample > 1:
            k = np.arange(1, K + 1)
            kern = lambda d: (1.0 + 2.0 * np.cos(np.multiply.outer(d, k)).sum(-1))
            self.Iq = kern(self.Tq[:, None] - self.T[None, :]) / self.N      # (M, N) interpolation
            self.Pq = kern(self.T[:, None] - self.Tq[None, :]) / M           # (N, M) projection
        self.timings = {"residual_s": 0.0, "jacobian_s": 0.0, "factorise_s": 0.0, "gmres_s": 0.0,
                        "precond_solve_s": 0.0, "guess_s": 0.0}
        self.counts = {"residuals": 0, "jacobians": 0, "factorisations": 0}
        self._P = None            # the kept preconditioner
        self._rest_P = None
        # progress(line): one line per Newton and continuation step, and one at least every
        # `heartbeat` seconds inside a long linear solve or assembly (None: silent)
        self.progress, self.heartbeat = progress, heartbeat
        self.max_time = max_time          # seconds of a solve (0: no limit): BudgetExceeded
        # the large-amplitude path (LARGE_BETA): off with follow=False
        self.follow, self.refresh_its = follow, refresh_its
        self._follow_P = None             # the preconditioner of a large-amplitude iterate
        self._in_continuation = False
        self._t0 = self._last_line = time.monotonic()

    # ---------------------------------------------------------------- progress
    def elapsed(self) -> float:
        """Seconds since the solve started (since construction before the first solve)."""
        return time.monotonic() - self._t0

    def beta_at(self, p_amp: float) -> float:
        """The compliance number of the load amplitude p_amp (the case's beta at p_amp = p0)."""
        return self.pb.case.beta * p_amp / self.pb.p0

    def say(self, p_amp: float, text: str) -> None:
        """One progress line: the beta of the amplitude being solved, what happened, elapsed."""
        if self.progress is None:
            return
        s = p_amp / self.pb.p0
        frac = "" if s == 1.0 else f" ({s:.4g} of {self.pb.case.beta:.4g})"
        self.progress(f"  harmonic balance K={self.K}: beta {self.beta_at(p_amp):.4g}{frac}: {text}; "
                      f"{self.elapsed():.1f} s")
        self._last_line = time.monotonic()

    def check_time(self, p_amp: float) -> None:
        """BudgetExceeded when the solve has run longer than max_time seconds (0: never)."""
        if self.max_time and self.elapsed() > self.max_time:
            raise BudgetExceeded(f"the time budget of {self.max_time:g} s (hb_max_time) was used up "
                                 f"after {self.elapsed():.1f} s, solving at beta = "
                                 f"{self.beta_at(p_amp):.4g}")

    def tick(self, p_amp: float, what) -> None:
        """Inside a long piece of work: the time budget checked (check_time), and a line if none
        was written for `heartbeat` seconds.  what: the text (or a function making it: built only
        when a line is due)."""
        self.check_time(p_amp)
        if self.progress is not None and time.monotonic() - self._last_line >= self.heartbeat:
            self.say(p_amp, what() if callable(what) else what)

    # ---------------------------------------------------------------- block residual and Jacobian
    def load(self, p_amp: float) -> np.ndarray:
        """g_j: the Dirichlet values of each phase (p = p_amp cos T_j on the inlet rows)."""
        G = np.zeros((self.N, self.pb.dim))
        if len(self.pb.inlet_rows):
            G[:, self.pb.inlet_rows] = p_amp * np.cos(self.T)[:, None]
        return G

    def _to_quadrature(self, X: np.ndarray) -> tuple:
        """(X, D X) at the quadrature phases t_m (the phases themselves unless oversampled)."""
        Xd = self.D @ X
        if self.Iq is None:
            return X, Xd
        return self.Iq @ X, self.Iq @ Xd

    def _from_quadrature(self, Yq: np.ndarray) -> np.ndarray:
        """Projection onto the harmonics 0..K, at the N phases (identity unless oversampled)."""
        return Yq if self.Pq is None else self.Pq @ Yq

    def residual(self, W: np.ndarray, p_amp: float) -> np.ndarray:
        """The block residual F_j(W), j = 0..N-1 (module docstring); oversampled: the rows of R
        projected onto the harmonics 0..K from M quadrature phases."""
        t0 = time.perf_counter()
        pb = self.pb
        Wq, Wdq = self._to_quadrature(W)
        Rq = np.empty_like(Wq)
        for m, t in enumerate(self.Tq):
            Rq[m] = pb.keep * pb.residual(Wq[m], Wdq[m], p_amp * math.cos(t))
        Wd = self.D @ W
        F = self._from_quadrature(Rq)
        for j in range(self.N):
            F[j] += pb.K_A @ W[j] + pb.K_B @ Wd[j] + pb.I_bc @ W[j]
        F -= self.load(p_amp)
        self.timings["residual_s"] += time.perf_counter() - t0
        self.counts["residuals"] += len(self.Tq)
        return F

    def jacobian_blocks(self, W: np.ndarray, p_amp: float) -> list:
        """[(A_m, B_m)] raw dR/dw, dR/dwdot per quadrature phase (rows treated in
        `jacobian_apply`)."""
        t0 = time.perf_counter()
        Wq, Wdq = self._to_quadrature(W)
        blocks = []
        for m, t in enumerate(self.Tq):
            blocks.append(self.pb.jacobians(Wq[m], Wdq[m], p_amp * math.cos(t)))
            self.tick(p_amp, f"assembling the Jacobians, phase {m + 1} of {len(self.Tq)}")
        self.timings["jacobian_s"] += time.perf_counter() - t0
        self.counts["jacobians"] += len(self.Tq)
        return blocks

    def jacobian_apply(self, blocks, X: np.ndarray) -> np.ndarray:
        """J X = [A'_j X_j + B'_j (D X)_j]_j with the row treatment applied to vectors
        (oversampled: the kept rows through the quadrature phases)."""
        pb = self.pb
        Xq, Xdq = self._to_quadrature(X)
        Yq = np.empty_like(Xq)
        for m, (A, B) in enumerate(blocks):
            Yq[m] = pb.keep * (A @ Xq[m] + B @ Xdq[m])
        Y, Xd = self._from_quadrature(Yq), self.D @ X
        for j in range(self.N):
            Y[j] += pb.K_A @ X[j] + pb.K_B @ Xd[j] + pb.I_bc @ X[j]
        return Y

    def _row_treated(self, A, B):
        keep = sp.diags(self.pb.keep)
        return keep @ A + self.pb.K_A + self.pb.I_bc, keep @ B + self.pb.K_B

    def preconditioner(self, blocks=None) -> BlockCirculantPreconditioner:
        """Factors of the block-circulant operator: of the rest Jacobians (precond="rest": built
        once, shared with the perturbation guess) or of the phase average of `blocks`."""
        if self.precond == "rest" or blocks is None:
            if self._rest_P is None:
                A0, B0, _ = self.pb.rest_operators()
                self._rest_P = self._factorise(*self._row_treated(A0, B0))
            return self._rest_P
        Abar = sum(A for A, _ in blocks) / len(blocks)
        Bbar = sum(B for _, B in blocks) / len(blocks)
        return self._factorise(*self._row_treated(Abar, Bbar))

    def _mean_preconditioner(self, blocks) -> BlockCirculantPreconditioner:
        """Factors of the phase average of `blocks` (the large-amplitude path's refresh)."""
        Abar = sum(A for A, _ in blocks) / len(blocks)
        Bbar = sum(B for _, B in blocks) / len(blocks)
        return self._factorise(*self._row_treated(Abar, Bbar))

    def _factorise(self, A, B) -> BlockCirculantPreconditioner:
        t0 = time.perf_counter()
        P = BlockCirculantPreconditioner(A, B, self.K, fixed=self.pb.bc_rows)
        self.timings["factorise_s"] += time.perf_counter() - t0
        self.counts["factorisations"] += self.K + 1
        return P

    # ---------------------------------------------------------------- guess
    def perturbation_guess(self, p_amp: float) -> np.ndarray:
        """W_j = Re[w1 e^{iT_j}] + <w2>: the perturbation solution (alefsi.perturbation's equations)
        solved with the kept k = 1 and k = 0 rest factors."""
        pb, P = self.pb, self.preconditioner()         # (factorised outside the guess's timer)
        t0 = time.perf_counter()
        _, _, b = pb.rest_operators()
        unit = -(pb.keep * b) / pb.p0
        unit[pb.inlet_rows] = 1.0
        w1 = p_amp * P.mode_solve(1, unit)
        R2 = pb.mean_forcing(w1 * (pb.p0 / p_amp)) * (p_amp / pb.p0) ** 2
        w2 = np.real(P.mode_solve(0, -(pb.keep * R2)))
        self.timings["guess_s"] += time.perf_counter() - t0
        return np.real(np.outer(np.exp(1j * self.T), w1)) + w2[None, :]

    # ---------------------------------------------------------------- Newton-Krylov
    def norm(self, F: np.ndarray) -> float:
        """RMS over the phases of the l2 norm of each phase's residual."""
        return float(np.sqrt(np.sum(F * F) / self.N))

    def newton(self, W0: np.ndarray, p_amp: float, atol: float) -> tuple:
        """Newton iterations from W0 to |F| <= atol -> (W, record); HarmonicBalanceError on failure
        (non-finite residual, GMRES failure, no decrease, too many iterations).  Steps by kind:
          chord   dW = -Jbar^{-1} F (the block-circulant operator as the Jacobian: no per-phase
                  Jacobians; converges linearly, at a rate O(beta) from the rest operators);
          krylov  J dW = -F by GMRES preconditioned by Jbar^{-1} (inexact Newton), J from the
                  per-phase Jacobians of this iterate ("newton") or of the first Krylov iterate
                  ("frozen").
        jacobian="auto": chord steps while each reduces |F| by chord_ratio or more, then frozen
        Krylov steps from there.  One progress line per step (say)."""
        W = W0.copy()
        F = self.residual(W, p_amp)
        r = self.norm(F)
        hist, krylov, steps, kinds = [r], [], [], []
        blocks, P, aa, mean_built = None, None, [], False
        mode = {"auto": "chord"}.get(self.jacobian, self.jacobian)
        rec = {"residuals": hist, "gmres_iterations": krylov, "step_lengths": steps, "kinds": kinds}
        self._current = rec                          # what a BudgetExceeded reports of this call
        scale = atol / self.tol                      # |b| at this amplitude
        large = self.follow and (self._in_continuation or self.beta_at(p_amp) > LARGE_BETA)
        slow, refreshed = 0, False
        for it in range(self.max_newton + 1):
            if not math.isfinite(r):
                raise HarmonicBalanceError("non-finite block residual", hist, rec)
            if r <= atol:
                rec["newton_iterations"] = it
                return W, rec
            if it == self.max_newton:
                break
            self.check_time(p_amp)
            fresh = mode != "chord" and (blocks is None or mode == "newton")
            if fresh:
                blocks = self.jacobian_blocks(W, p_amp)
                if self.precond == "mean" and not mean_built:   # once per call: refactorise
                    P, mean_built = self.preconditioner(blocks), True
            if P is None:
                P = self._follow_P if large and self._follow_P is not None else \
                    self.preconditioner(blocks)
            if mode == "chord":
                f = -P.solve(F)
                dW, nk, lin_res = self._anderson(aa, W, f), 0, float("nan")
            else:
                # forcing term (Eisenstat-Walker 2), never below what the final tolerance needs
                eta = self.eta_max if len(hist) < 2 else min(self.eta_max, 0.9 * (r / hist[-2]) ** 2)
                # the large-amplitude path with frozen Jacobians (Newton converges linearly at
                # best: a tight linear solve is wasted): eta_max always (measured at beta 0.25,
                # GMRES(40) took 270 and 352 iterations for eta 1.5e-4 and 2.8e-4, 30-40 for 1e-2)
                eta = max(eta, 0.5 * atol / r, self.eta_max if large and mode == "frozen" else 0.0)
                try:
                    dW, nk, lin_res = self._gmres(blocks, P, -F, eta, p_amp, restart=max(
                        self.restart, LARGE_RESTART) if large else self.restart)
                except BudgetExceeded:
                    raise
                except HarmonicBalanceError as exc:      # with the Newton history instead
                    raise HarmonicBalanceError(f"{exc.reason}, at Newton step {len(krylov) + 1}",
                                               hist, rec) from None
            krylov.append(nk)
            kinds.append(mode)
            used = blocks                            # the Jacobians of this step (refresh below)
            Wt, Ft, rt, lam = self._line_search(W, dW, f if mode == "chord" else None, aa, r, p_amp,
                                                mode)
            if lam is None:
                raise HarmonicBalanceError(f"no decrease of the block residual along the Newton "
                                           f"direction (linear residual {lin_res:.3e}, after "
                                           f"{len(krylov)} Newton steps)", hist, rec)
            if self.jacobian == "auto" and mode == "frozen" and not rt <= self.chord_ratio * r:
                blocks = None                        # slow: new Jacobians at the next iterate
            taken = True
            if mode == "chord" and self.jacobian == "auto" and not rt <= self.chord_ratio * r:
                mode = "frozen"
                taken = math.isfinite(rt) and rt < r
            if taken:
                slow = slow + 1 if rt > STALL * r else 0
                steps.append(lam)
                W, F, r = Wt, Ft, rt
                self.last_iterate = W                # what a diagnosis of a failure looks at
            else:
                steps.append(0.0)                    # the chord step is not taken
            hist.append(r)
            self.say(p_amp, f"Newton {len(kinds)} ({kinds[-1]}{'' if taken else ', not taken'}): "
                            f"residual {r / scale:.2e} of the load, GMRES {nk}")
            if large and slow >= STALL_STEPS and r > atol:
                raise HarmonicBalanceError(f"Newton stalls ({STALL_STEPS} steps in a row each cut "
                                           f"|F| by less than {1 - STALL:.0%})", hist, rec)
            if large and used is not None and nk > self.refresh_its and not refreshed:
                P = self._follow_P = self._mean_preconditioner(used)
                refreshed = True
                self.say(p_amp, f"the preconditioner refactorised from the phase-averaged Jacobian "
                                f"of the state ({nk} GMRES iterations > {self.refresh_its})")
        raise HarmonicBalanceError(f"Newton did not reach {atol:.3e} in {self.max_newton} "
                                   f"iterations", hist, rec)

    def _line_search(self, W, dW, f, aa, r, p_amp, mode) -> tuple:
        """Backtracking on |F| along dW -> (W + lam dW, its F, |F|, lam); lam None: no decrease in
        6 halvings.  A chord step (f: the plain chord step) first drops the Anderson acceleration;
        under jacobian="auto" a chord step is returned as it is (the caller switches to Krylov)."""
        lam = 1.0
        for _ in range(6):
            Wt = W + lam * dW
            Ft = self.residual(Wt, p_amp)
            rt = self.norm(Ft)
            if math.isfinite(rt) and rt <= (1.0 - 1e-4 * lam) * r:
                return Wt, Ft, rt, lam
            if mode == "chord" and len(aa) > 1:      # the accelerated step failed: plain chord
                del aa[:-1]
                dW = f
                continue
            if mode == "chord" and self.jacobian == "auto":
                return Wt, Ft, rt, lam               # switch to Krylov steps instead
            lam *= 0.5
        return Wt, Ft, rt, None

    def _anderson(self, aa: list, W: np.ndarray, f: np.ndarray) -> np.ndarray:
        """Anderson acceleration (depth self.anderson) of the chord iteration W <- W + f,
        f = -Jbar^{-1} F(W): the step f - (dW_hist + df_hist) gamma, gamma minimising
        |f - df_hist gamma| over the last `anderson` differences; `aa` holds (W, f) of the
        chord iterates so far (plain chord step when it holds no earlier one)."""
        aa.append((W, f))
        del aa[:-(self.anderson + 1)]
        if len(aa) < 2 or self.anderson == 0:
            return f
        dX = np.array([(aa[i + 1][0] - aa[i][0]).ravel() for i in range(len(aa) - 1)]).T
        dF = np.array([(aa[i + 1][1] - aa[i][1]).ravel() for i in range(len(aa) - 1)]).T
        gamma = np.linalg.lstsq(dF, f.ravel(), rcond=None)[0]
        return f - ((dX + dF) @ gamma).reshape(f.shape)

    def _gmres(self, blocks, P, rhs: np.ndarray, eta: float, p_amp: float,
               restart: int = None) -> tuple:
        """GMRES on J Jbar^{-1} y = rhs (right preconditioning), dW = Jbar^{-1} y -> (dW, its,
        relative linear residual); HarmonicBalanceError if it does not reach eta.  restart:
        default self.restart (the first `restart` iterations are the same for any larger one)."""
        restart = self.restart if restart is None else restart
        t0, s0 = time.perf_counter(), P.solve_time
        shape, n = rhs.shape, rhs.size
        op = spla.LinearOperator((n, n), dtype=float, matvec=lambda y: self.jacobian_apply(
            blocks, P.solve(y.reshape(shape))).ravel())
        res = []

        def step(x):
            res.append(x)
            self.tick(p_amp, lambda: f"GMRES {len(res)} iterations, relative residual {x:.2e} "
                                     f"(to reach {eta:.1e})")
        y, info = spla.gmres(op, rhs.ravel(), tol=eta, atol=0.0, restart=restart,
                             maxiter=max(1, self.max_krylov // restart),
                             callback=step, callback_type="pr_norm")
        self.timings["gmres_s"] += time.perf_counter() - t0
        self.timings["precond_solve_s"] += P.solve_time - s0
        dW = P.solve(y.reshape(shape))
        lin = float(np.linalg.norm(rhs.ravel() - self.jacobian_apply(blocks, dW).ravel())
                    / np.linalg.norm(rhs))
        if info != 0 and lin > eta * 1.01:
            raise HarmonicBalanceError(f"GMRES did not reach {eta:.2e} in {len(res)} iterations "
                                       f"(restart {restart}; relative residual {lin:.3e}, "
                                       f"last relative residuals {[f'{x:.2e}' for x in res[-5:]]})")
        return dW, len(res), lin

    # ---------------------------------------------------------------- continuation
    @staticmethod
    def rescale(W: np.ndarray, s: float) -> np.ndarray:
        """Predictor for the load scaled by s: harmonic k scaled by s^k, the mean by s^2."""
        c = fourier_coefficients(W)
        k = np.arange(c.shape[0])
        c = c * (s ** np.maximum(k, 2 * (k == 0)))[:, None]
        N = W.shape[0]
        return np.fft.irfft(c * N, n=N, axis=0)

    def solve(self, p_amp: float = None, W0: np.ndarray = None, start: tuple = None) -> PeriodicState:
        """The periodic state at the inlet amplitude p_amp (default p0): Newton-Krylov from the
        perturbation guess (or W0); if it fails, continuation in the amplitude from a fraction of
        it, each step started from the scaled last solution.  start = (W, p): a periodic state at
        the amplitude p (any K: its harmonics padded or cut, change_harmonics) to start from: for
        p >= p_amp Newton from it rescaled to p_amp; for p < p_amp it is converged again at p and
        the continuation goes on from there."""
        t0 = time.perf_counter()
        self._t0 = self._last_line = time.monotonic()
        p_amp = self.pb.p0 if p_amp is None else p_amp
        self._target = p_amp
        atol = self.tol * self.pb.load_norm * (p_amp / self.pb.p0)
        tried, origin, steps, Ws = [], "perturbation guess", [], None
        if start is not None:
            Wf, pf = change_harmonics(np.asarray(start[0], dtype=float), self.K), float(start[1])
            origin = f"the given state at beta {self.beta_at(pf):.4g}"
            if pf >= p_amp * (1 - 1e-12):
                W0 = self.rescale(Wf, p_amp / pf)
            else:
                Ws, steps = self._attempt(Wf, pf, atol * pf / p_amp, origin, tried, [], 0.0)
        if Ws is not None:                       # continue from the given state's amplitude
            W, steps = self._continuation(p_amp, atol, tried, s=steps[-1]["p_amp"] / p_amp, W=Ws,
                                          steps=steps)
        else:
            W0 = self.perturbation_guess(p_amp) if W0 is None else W0
            far = self._far(W0, p_amp, atol) if start is None else None
            W = None
            if far is None:
                W, steps = self._attempt(W0, p_amp, atol, origin, tried, [], 0.0)
            else:                                # Newton from there would only stall
                tried.append({"p_amp": p_amp, "start": origin, "error": far, "residuals": [],
                              "gmres_iterations": []})
            if W is None:
                self.say(p_amp, f"no convergence from the {origin} ({_short(tried[-1]['error'])}): "
                                f"continuation in the amplitude")
                W, steps = self._continuation(p_amp, atol, tried)
        self.say(p_amp, f"converged: {sum(s['newton_iterations'] for s in steps)} Newton steps, "
                        f"{sum(sum(s['gmres_iterations']) for s in steps)} GMRES iterations")
        min_det = min(self.pb.min_det_F(w) for w in W)
        if not min_det > 0:
            opening, end = min(self.pb.corner_opening(w) for w in W)
            raise HarmonicBalanceError(f"the converged state at beta = {self.beta_at(p_amp):.4g} "
                                       f"inverts cells (min det F = {min_det:.3g} over the phases; "
                                       f"the fluid's {end} corner {opening:.2f} open, "
                                       f"alefsi.fem.health.corner_opening): beyond what the model "
                                       f"represents",
                                       steps[-1]["residuals"], {"steps": steps})
        record = {"K": self.K, "N": self.N, "oversample": self.oversample, "min_det_F": min_det,
                  "quadrature_phases": len(self.Tq), "tol": self.tol, "atol": atol,
                  "load_norm": self.pb.load_norm, "precond": self.precond, "jacobian": self.jacobian,
                  "restart": self.restart, "steps": steps, "failed_attempts": tried,
                  "newton_iterations": sum(s["newton_iterations"] for s in steps),
                  "gmres_iterations": sum(sum(s["gmres_iterations"]) for s in steps),
                  "final_residual": steps[-1]["residuals"][-1],
                  "timings": dict(self.timings), "counts": dict(self.counts),
                  "factor_times_s": list(self._rest_P.factor_times) if self._rest_P else [],
                  "solve_s": time.perf_counter() - t0}
        return PeriodicState(K=self.K, T=self.T.copy(), W=W, p_amp=p_amp, record=record)

    def _far(self, W0, p_amp, atol):
        """On the large-amplitude path, why Newton is not tried from the perturbation guess W0: its
        residual exceeds FAR times the load (measured at beta 0.4 and 0.5 on the fast mesh: 1e2
        and 1e3 of the load; Newton from there spent the 240 s budget); None: try it."""
        if not (self.follow and self.beta_at(p_amp) > LARGE_BETA):
            return None
        r = self.norm(self.residual(W0, p_amp)) / (atol / self.tol)
        return (f"the perturbation guess is off by {r:.3g} times the load (> {FAR:g}): not tried"
                if not r <= FAR else None)             # a non-finite residual is far too

    def min_det(self, W) -> float:
        """min det F of the mesh map and the solid's deformation over the phases of W."""
        return min(self.pb.min_det_F(w) for w in W)

    def _predict(self, p_amp, s_new, s, W, prev) -> tuple:
        """The start of a continuation step at s_new -> (W0, what it is): the perturbation guess
        (nothing converged yet), the last state rescaled (harmonic k by (s_new/s)^k, the mean by
        its square), and with follow and two converged states the secant correction of that: the
        rescaling's error at the last step, (W - rescale(W1, s/s1)), extrapolated linearly
        (measured on the tiny mesh at beta 0.1, s 0.25, 0.3125 -> 0.375: the start's residual
        1.4e-4 of the load, 4.4e-4 rescaled, 1.8e-3 by the plain secant W + (W - W1) ds/ds1)."""
        if W is None:
            return self.perturbation_guess(s_new * p_amp), "perturbation guess"
        W0 = self.rescale(W, s_new / s)
        if self.follow and prev is not None:
            s1, W1 = prev
            W0 += (s_new - s) / (s - s1) * (W - self.rescale(W1, s / s1))
            return W0, f"solution at {s:.4g} p_amp, rescaled, secant-corrected from {s1:.4g}"
        return W0, f"solution at {s:.4g} p_amp, rescaled"

    def _attempt(self, W0, p_amp, atol, start, tried, steps, reached, W=None) -> tuple:
        """Newton from W0 at p_amp -> (W, steps + [its record]), or (None, steps) with the failure
        in `tried`; a BudgetExceeded goes on (with what was reached: _stopped)."""
        try:
            Wn, rec = self.newton(W0, p_amp, atol)
        except BudgetExceeded as exc:
            self._stopped(exc, p_amp, start, tried, steps, reached, W)
            raise
        except HarmonicBalanceError as exc:
            tried.append({"p_amp": p_amp, "start": start, "error": exc.reason,
                          "residuals": exc.history,
                          "gmres_iterations": list(exc.record.get("gmres_iterations", []))})
            return None, steps
        return Wn, steps + [{"p_amp": p_amp, **rec}]

    def _stopped(self, exc, p_amp, start, tried, steps, reached, W=None) -> None:
        """A BudgetExceeded's record: the attempt it stopped (its residuals so far), the converged
        continuation steps, the fraction of the amplitude reached."""
        cur = getattr(self, "_current", None) or {}
        tried.append({"p_amp": p_amp, "start": start, "error": exc.reason,
                      "residuals": list(cur.get("residuals", [])),
                      "gmres_iterations": list(cur.get("gmres_iterations", []))})
        exc.record.update(steps=steps, failed_attempts=tried, reached=reached, K=self.K)
        target = self._target
        exc.retell(f"{exc.reason}; continuation had reached beta = "
                   f"{self.beta_at(reached * target):.4g} ({reached:.4g} of beta = "
                   f"{self.beta_at(target):.4g})")
        exc.state = self._state(W, reached * target)
        exc.details = self.story(tried, steps)

    def _continuation(self, p_amp, atol, tried, s=0.0, W=None, steps=None) -> tuple:
        """Amplitude continuation s -> 1 (fractions of p_amp) from the converged W at s (s = 0:
        from the perturbation guesses), halving the step on failure."""
        steps = list(steps or [])
        ds = 0.5 if W is None else min(1.0 - s, 0.25 * s)
        prev = None                                  # the converged (s, W) before the last one
        self._in_continuation = True
        try:
            for _ in range(self.max_continuation):
                s_new = min(1.0, s + ds)
                W0, start = self._predict(p_amp, s_new, s, W, prev)
                Wn, steps = self._attempt(W0, s_new * p_amp, atol * s_new, start, tried, steps, s, W)
                det = self.min_det(Wn) if Wn is not None else 1.0
                if not det > 0:                      # not a state to go on from
                    tried.append({**steps.pop(), "start": start, "error": f"the converged state "
                                  f"inverts cells (min det F {det:.3g})"})
                    Wn = None
                if Wn is None:
                    ds *= 0.5
                    self.say(s_new * p_amp, f"continuation step failed "
                                            f"({_short(tried[-1]['error'])}); the increment halved "
                                            f"to {ds:.4g} of the amplitude")
                    continue
                prev = (s, W) if W is not None else None
                s, W, rec = s_new, Wn, steps[-1]
                self.say(s * p_amp, f"continuation step {len(steps)} converged "
                                    f"({rec['newton_iterations']} Newton steps, "
                                    f"{sum(rec['gmres_iterations'])} GMRES iterations)")
                if s >= 1.0:
                    return W, steps
                # the next increment from the Krylov (Jacobian) steps this one took: chord steps
                # are cheap and many by nature (a rate O(beta)); no Krylov step: doubled
                krylov = sum(1 for k in rec["kinds"] if k != "chord")
                grow = 2.0 if not self.follow else min(2.0, max(0.5, TARGET_NEWTON / max(krylov, 1)))
                ds = min(grow * ds, 1.0 - s)
        finally:
            self._in_continuation = False
        last = _short(tried[-1]["error"], 240) if tried else "no attempt"
        raise HarmonicBalanceError(
            f"harmonic balance (K = {self.K}) did not converge at beta = {self.beta_at(p_amp):.4g}: "
            f"continuation reached beta = {self.beta_at(s * p_amp):.4g} ({s:.4g} of it) in "
            f"{len(steps)} steps, {len(tried)} attempts failed; the last: {last}",
            tried[-1]["residuals"] if tried else [],
            {"steps": steps, "failed_attempts": tried, "reached": s, "K": self.K},
            state=self._state(W, s * p_amp), details=self.story(tried, steps))

    def _state(self, W, p_amp) -> "PeriodicState":
        """The converged phases W at p_amp as a PeriodicState (None for W None)."""
        if W is None:
            return None
        return PeriodicState(K=self.K, T=self.T.copy(), W=W, p_amp=p_amp,
                             record={"beta": self.beta_at(p_amp), "fraction": p_amp / self.pb.p0})

    def story(self, tried, steps) -> str:
        """Every attempt, converged or failed, with its residual and GMRES history (run.log)."""
        scale = self.pb.load_norm / self.pb.p0

        def hist(t):
            rel = ", ".join(f"{x / (scale * t['p_amp']):.2e}" for x in t["residuals"])
            return f"residuals (of the load) [{rel}], GMRES {list(t.get('gmres_iterations', []))}"
        rows = [f"  converged at beta {self.beta_at(st['p_amp']):.4g}: {hist(st)}" for st in steps]
        rows += [f"  failed at beta {self.beta_at(t['p_amp']):.4g} from {t['start']}: {t['error']}; "
                 f"{hist(t)}" for t in tried]
        return "\n".join([f"harmonic balance K = {self.K}, every attempt:"] + rows)


def _short(text: str, n: int = 160) -> str:
    """A reason cut to n characters for a progress line or a short message."""
    text = str(text)
    return text if len(text) <= n else text[:n - 3] + "..."


# =========================================================================== entry points
def default_K(beta: float) -> int:
    """Harmonics for <P>/beta and P0 within 1e-4 (of max|<P1>| and of 1) of the converged HB, with
    oversample = 2 (measured on the fast mesh at (gamma, Wo) = (1, 2), docs/harmonic-balance.md:
    K = 1 at beta = 0.0034 (3e-5), K = 2 at 0.03 (4e-6; K = 1: 6e-4), K = 3 at 0.1 (1e-5;
    K = 2: 1.2e-4)).  Above K_DECAY_BETA solve_periodic raises it from the decay of the harmonics."""
    return 1 if beta <= 0.005 else 2 if beta <= 0.05 else 3 if beta <= 0.15 else 4


# with raise_k, above K_DECAY_BETA (beyond the amplitudes of default_K's measured table) a K chosen
# by default is raised while the last harmonic of P or of the wall displacement U_Y exceeds DECAY_TOL of the
# first (max over Z), up to K_MAX, each time from the converged state (padded: change_harmonics)
K_DECAY_BETA, DECAY_TOL, K_MAX = 0.15, 1e-3, 8


def harmonic_decay(state, pb) -> dict:
    """{"P": ..., "UY": ...}: max_Z |harmonic K| / max_Z |harmonic 1| of the sampled phases."""
    S = [pb.sample(w) for w in state.W]
    out = {}
    for key in ("P", "UY"):
        c = np.abs(fourier_coefficients(np.array([s[key] for s in S])))
        out[key] = float(c[-1].max() / c[1].max())
    return out


def _raise_K(case, pb, state, oversample, options) -> PeriodicState:
    """K raised from the decay of the harmonics (K_DECAY_BETA), each solve from the last state; a
    solve that fails or would overrun the budget keeps the last converged K (said in the record)."""
    t0, raised = time.monotonic(), []
    say = options.get("progress") or (lambda line: None)
    while True:
        decay = harmonic_decay(state, pb)
        state.record["harmonic_decay"] = decay
        if max(decay.values()) <= DECAY_TOL or state.K >= K_MAX:
            break
        opts = dict(options)
        if opts.get("max_time"):
            opts["max_time"] = options["max_time"] - state.record["solve_s"] - (time.monotonic() - t0)
            if opts["max_time"] <= 0:
                state.record["K_not_raised"] = "the time budget is used up"
                break
        say(f"  harmonic balance K={state.K}: harmonic {state.K} of P, U_Y is {decay['P']:.1e}, "
            f"{decay['UY']:.1e} of the first (> {DECAY_TOL:g}): K = {state.K + 1} from this state")
        try:
            new = HarmonicBalance(pb, state.K + 1, oversample=oversample, **opts).solve(
                start=(state.W, state.p_amp))
        except HarmonicBalanceError as exc:
            state.record["K_not_raised"] = f"K = {state.K + 1} failed: {_short(exc.reason)}"
            break
        raised.append({"K": state.K, "harmonic_decay": decay,
                       "newton_iterations": state.record["newton_iterations"],
                       "gmres_iterations": state.record["gmres_iterations"],
                       "solve_s": state.record["solve_s"]})
        new.record["K_raised"] = raised + new.record.get("K_raised", [])
        state = new
    return state


def solve_periodic(case, numerics=None, K: int = None, problem = None,
                   oversample: int = 2, start: tuple = None, **options) -> tuple:
    """The periodic state of `case` by harmonic balance with K harmonics (default: default_K(beta))
    -> (PeriodicState, its problem: the MonolithicProblem, or under flow control its FlowControlled
    wrapper, whose state carries the inlet pressure last).  start: (W, p_amp) a periodic state to
    start from (HarmonicBalance.solve).  raise_k (Numerics.hb_raise_k): above K_DECAY_BETA a default
    K is raised from the decay of the harmonics (_raise_K).  options: HarmonicBalance's (tol,
    precond, jacobian, restart, chord_ratio, max_newton, max_continuation, ...)."""
    from alefsi.fem.monolithic import FlowControlled, MonolithicProblem
    num = preset("fast") if numerics is None else numerics
    pb = MonolithicProblem(case, num) if problem is None else problem
    if case.control == "flow" and not isinstance(pb, FlowControlled):
        pb = FlowControlled(pb)           # the inlet pressure one more unknown per phase
    auto, raise_k = K is None, options.pop("raise_k", False)
    K = default_K(case.beta) if auto else K
    state = HarmonicBalance(pb, K, oversample=oversample, **options).solve(start=start)
    if raise_k and auto and case.beta > K_DECAY_BETA:
        state = _raise_K(case, pb, state, oversample, options)
    return state, pb


def reduce_periodic(state: PeriodicState, pb, steps_per_cycle: int):
    """Samples of every phase -> the reduced arrays of the other methods (the trigonometric
    interpolant on steps_per_cycle phases through alefsi.results.reduce_series) and the harmonics
    of P along Z (A_k: P ~ sum_k Re[A_k e^{ikT}], A_0 the mean)."""
    samples = [pb.sample(w) for w in state.W]
    S = {k: np.array([s[k] for s in samples]) for k in samples[0]}
    spc = steps_per_cycle
    times = 2 * math.pi / spc * np.arange(1, spc + 1)
    series = {k: trig_interpolate(v, times) for k, v in S.items()}
    result = reduce_series(series, times, pb.Z, spc, pb.case.beta)
    cP = fourier_coefficients(S["P"])
    P_harm = np.concatenate([cP[:1], 2 * cP[1:]])
    return result, series, times, S, P_harm
