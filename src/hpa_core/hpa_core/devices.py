"""Flow devices between the controller's flow commands and the chambers.

The controller commands flows Q_θ and Q_x (equations.md §3.2); the devices deliver them with
their own dynamics and limits:

- Hydraulic transformer (pitch cap side): a flow source with first-order lag τ and limit
  ±Q_max: τ Q̇_θ = sat(Q_θ,cmd) − Q_θ.
- Four-way servo valve (reach motor): spool position u ∈ [−1, 1] with second-order dynamics
  ü = ω_n² (u_cmd − u) − 2 ζ ω_n u̇, and the orifice equation on each metering edge with
  coefficient K_e = Q_rated / √(Δp_rated / 2)::

      u ≥ 0:  Q_m1 = K_e u sgn√(P_s − P_m1),   Q_m2 = K_e u sgn√(P_m2 − P_T)
      u < 0:  Q_m1 = K_e u sgn√(P_m1 − P_T),   Q_m2 = K_e u sgn√(P_s − P_m2)

  (sgn√(Δp) = sign(Δp) √|Δp|, so an over-pressurised chamber back-flows). The valve driver
  turns the flow command into a spool command by inverting the meter-in edge at the current
  chamber pressures, with the edge drop floored at dp_min: u_cmd = sat(Q_cmd / (K_e √Δp_in)).
- Relief valve on every chamber: Q_relief = k_r max(0, P − P_relief) to tank.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from .config import SupplyParams, TransformerParams, ValveParams


def sgn_sqrt(dp: float) -> float:
    """sign(Δp) √|Δp|."""
    return math.sqrt(dp) if dp >= 0.0 else -math.sqrt(-dp)


@dataclass(frozen=True)
class Transformer:
    """Lagged, limited flow source."""

    params: TransformerParams

    def saturate(self, Q_cmd: float) -> float:
        """Clip a flow command to ±Q_max [m³/s]."""
        q = self.params.Q_max
        return q if Q_cmd > q else (-q if Q_cmd < -q else Q_cmd)

    def rate(self, Q: float, Q_cmd_sat: float) -> float:
        """dQ/dt of the delivered flow [m³/s²]."""
        return (Q_cmd_sat - Q) / self.params.tau


@dataclass(frozen=True)
class ServoValve:
    """Four-way critically-lapped servo valve with second-order spool dynamics."""

    params: ValveParams
    supply: SupplyParams
    P_T: float

    @property
    def K_e(self) -> float:
        """Edge flow coefficient [m³/(s·√Pa)]."""
        return self.params.Q_rated / math.sqrt(0.5 * self.params.dp_rated)

    def flows(self, u: float, P_m1: float, P_m2: float) -> tuple[float, float]:
        """(Q_m1 into side 1, Q_m2 out of side 2) [m³/s] at spool position u."""
        K = self.K_e
        Ps, PT = self.supply.P_s, self.P_T
        if u >= 0.0:
            return K * u * sgn_sqrt(Ps - P_m1), K * u * sgn_sqrt(P_m2 - PT)
        return K * u * sgn_sqrt(P_m1 - PT), K * u * sgn_sqrt(Ps - P_m2)

    def spool_command(self, Q_cmd: float, P_m1: float, P_m2: float) -> float:
        """Spool command in [−1, 1] that delivers Q_cmd at the present pressures."""
        dp_in = (self.supply.P_s - P_m1) if Q_cmd >= 0.0 else (self.supply.P_s - P_m2)
        dp_in = max(dp_in, self.params.dp_min)
        u = Q_cmd / (self.K_e * math.sqrt(dp_in))
        return 1.0 if u > 1.0 else (-1.0 if u < -1.0 else u)

    def spool_accel(self, u: float, u_d: float, u_cmd: float) -> float:
        """ü of the spool [1/s²]."""
        w = self.params.omega_n
        return w * w * (u_cmd - u) - 2.0 * self.params.zeta * w * u_d


def relief_flow(P: float, supply: SupplyParams) -> float:
    """Flow out of a chamber through its relief valve [m³/s]."""
    over = P - supply.P_relief
    return supply.relief_gain * over if over > 0.0 else 0.0
