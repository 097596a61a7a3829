#!/usr/bin/env python3
"""The paper's two-phase auxiliary-bearing controller (Ginzinger & Ulbrich, ISMB 11, 2008) in
Python: a straight port of the Rust controller (controller/src/two_phase.rs, ring_loop.rs,
geometry.rs, actuator_model.rs, params.rs), explained in docs/controller.md.

Per period k it sees only what the rig measures (ring position r_a, rotor position r_r in the
auxiliary bearing); velocities are backward differences over ΔtC. The arithmetic is the Rust
one in the same order (``x * x`` where Rust has ``powi(2)``, the same libm calls, Rust's
``max``/``min``/``clamp``/``signum``), so a run with it reproduces the Rust controller's
``sync.log`` and ``timeseries.csv`` bit for bit.

    rubsim run scenarios/active-500rpm.toml --controller python/examples/two_phase.py --out out/py
"""

import math
import sys
from dataclasses import dataclass

try:
    import rubsim  # noqa: F401 (installed?)
except ModuleNotFoundError as e:  # not installed: use the package beside this directory
    if e.name != "rubsim":
        raise
    import os

    sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))
    import rubsim  # noqa: F401

from rubsim import ActuatorCommand, Controller, ParamsError, Phase


# Rust's f64 operations where Python's differ (NaN and the order of the tests).
def fmax(a: float, b: float) -> float:
    """``a.max(b)``: the larger; a NaN operand yields the other."""
    if a != a:
        return b
    if b != b:
        return a
    return a if a > b else b


def fmin(a: float, b: float) -> float:
    """``a.min(b)``: the smaller; a NaN operand yields the other."""
    if a != a:
        return b
    if b != b:
        return a
    return a if a < b else b


def clamp(x: float, low: float, high: float) -> float:
    """``x.clamp(low, high)`` (NaN stays NaN)."""
    if x < low:
        x = low
    if x > high:
        x = high
    return x


def signum(x: float) -> float:
    """``x.signum()``: 1.0 for +0.0 and above, −1.0 for −0.0 and below, NaN for NaN."""
    return x if x != x else math.copysign(1.0, x)


# --- actuator_model.rs: the magnet law and its exact inversion (feedback linearisation) ------


@dataclass(frozen=True)
class ActuatorModel:
    """The nominal actuator and ring values the controller is designed on (docs/rig.md)."""

    ring_mass: float  #: m_a [kg]
    return_stiffness: float  #: k_c per axis [N/m]
    guidance_friction: float  #: Coulomb guidance friction per axis [N]
    air_gap: float  #: nominal air gap s0 [m]
    bias_current: float  #: i0 [A]; |i| ≤ i0
    force_constant: float  #: k_m [N m²/A²]

    def force(self, current: float, x: float) -> float:
        """F = k_m [(i0 + i)²/(s0 − x)² − (i0 − i)²/(s0 + x)²] [N]."""
        i0, s0 = self.bias_current, self.air_gap
        p, q = i0 + current, s0 - x
        r, s = i0 - current, s0 + x
        return self.force_constant * (p * p / (q * q) - r * r / (s * s))

    def current_for_force(self, force: float, x: float):
        """The control current that gives ``force`` [N] at ring position ``x`` [m]: the root of
        A i² + B i + C = 0 (A = 1/a² − 1/b², B = 2 i0 (1/a² + 1/b²), C = i0² A − F/k_m, a = s0 − x,
        b = s0 + x) continuous through x = 0, written −2C/(B + √(B² − 4AC)) so that it stays exact
        where A → 0; ``None`` where no current gives that force."""
        i0, s0 = self.bias_current, self.air_gap
        a_gap, b_gap = s0 - x, s0 + x
        ia, ib = 1.0 / (a_gap * a_gap), 1.0 / (b_gap * b_gap)
        a = ia - ib
        b = 2.0 * i0 * (ia + ib)
        c = i0 * i0 * a - force / self.force_constant
        discriminant = b * b - 4.0 * a * c
        if not discriminant >= 0.0:
            return None
        return -2.0 * c / (b + math.sqrt(discriminant))

    def saturated_current(self, force: float, x: float) -> tuple[float, bool]:
        """The current for ``force`` limited to ±i0, and whether it had to be limited."""
        i0 = self.bias_current
        i = self.current_for_force(force, x)
        if i is None:
            return math.copysign(i0, force), True
        if abs(i) <= i0:
            return i, False
        return clamp(i, -i0, i0), True


# --- ring_loop.rs: the ring position loop after feedback linearisation, one axis -------------


@dataclass(frozen=True)
class RingLoop:
    """A PD law gives the desired acceleration, the desired force adds the return spring and
    the guidance friction, and the inverse of the magnet law gives the current."""

    kp: float  #: proportional gain k_p [1/s²]
    kd: float  #: derivative gain k_d [1/s]
    soft_stop_start: float  #: soft stop beyond this |x| [m] …
    soft_stop_kp: float  #: … with this extra stiffness [1/s²] (0: off)
    friction_velocity: float  #: velocity scale v of the friction compensation [m/s]
    prediction_periods: float  #: the stiffness cancellation looks this many ΔtC ahead [-]
    friction_at_rest: bool  #: compensate the friction along the demand at rest (extension)

    def axis(self, model: ActuatorModel, dt: float, target: float, target_velocity: float,
             x: float, velocity: float) -> tuple[float, float, bool]:
        """(desired force [N], current [A], saturated) for one axis at ring position ``x`` and
        velocity ``velocity``, to follow ``target`` moving at ``target_velocity``. The command
        acts over [t_{k+1}, t_{k+2}], so the stiffness cancellation uses the ring predicted
        ``prediction_periods`` ΔtC on (1.5: the middle of that period)."""
        x_acting = x + self.prediction_periods * dt * velocity
        beyond = fmax(abs(x_acting) - self.soft_stop_start, 0.0) * signum(x_acting)
        acceleration = (
            self.kp * (target - x_acting) + self.kd * (target_velocity - velocity) - self.soft_stop_kp * beyond
        )
        demand = model.ring_mass * acceleration
        force = demand + model.return_stiffness * x_acting + self.friction_compensation(model, velocity, demand)
        current, saturated = model.saturated_current(force, x_acting)
        return force, current, saturated

    def friction_compensation(self, model: ActuatorModel, velocity: float, demand: float) -> float:
        """F_fric tanh(ẋ/v); with ``friction_at_rest`` blended by λ = tanh(|ẋ|/v) with a
        compensation along the loop's demand while the ring rests."""
        f = model.guidance_friction
        if f == 0.0:
            return 0.0
        sliding = math.tanh(velocity / self.friction_velocity)
        if not self.friction_at_rest:
            return f * sliding
        lam = math.tanh(abs(velocity) / self.friction_velocity)
        return f * (lam * sliding + (1.0 - lam) * math.tanh(30.0 * demand / f))


# --- geometry.rs: the ring target of the paper's eqs. 2–3 ------------------------------------


def ring_target(rotor_radius: float, angle: float, rho: float, centre_crossing: bool) -> tuple[float, float]:
    """r_a,des = (|r_r| − ρ)(cos φ, sin φ) for ρ = |r_N,des| and target angle φ (eqs. 2–3).
    Without ``centre_crossing`` (our remedy 1) the radius stops at 0: the ring waits at the
    centre instead of crossing it."""
    radius = rotor_radius - rho if centre_crossing else fmax(rotor_radius - rho, 0.0)
    s, c = math.sin(angle), math.cos(angle)
    return (radius * c, radius * s)


def limit_per_axis(p: tuple[float, float], limit: float) -> tuple[float, float]:
    """Each axis limited to ±limit (remedy 2, inside the actuator's stroke)."""
    return (clamp(p[0], -limit, limit), clamp(p[1], -limit, limit))


def norm(p: tuple[float, float]) -> float:
    """|p|."""
    return math.sqrt(p[0] * p[0] + p[1] * p[1])


# --- params.rs: the [controller] section, defaults and rules ----------------------------------

#: The two-phase law's tuning with the defaults of params.rs (units in docs/controller.md and
#: scenarios/active-500rpm.toml). The orchestrator's controller.toml always has every key.
#: tests/test_params.py checks them against what `rubsim check --print` fills in.
DEFAULTS = {
    "r_limit": 1.5e-4,  # activation threshold on |r_N| [m]
    "approach_a": 1e-3,  # phase 1: v_pmax = A e^{α|r_r|}, A [m/s]
    "approach_alpha": 3000.0,  # α [1/m]
    "f_perm": 10.0,  # phase 2: desired permanent contact force [N]
    "conversion_coefficient": 4.5e4,  # K_P [N/m]
    "position_kp": 9e4,  # ring loop k_p [1/s²]
    "position_kd": 1200.0,  # ring loop k_d [1/s]
    "target_limit": 5e-4,  # per-axis limit of the ring target [m]
    "hold_radius": 5e-5,  # φ_r held below this |r_r| [m]
    "contact_tolerance": 1e-6,  # phase 2 from |r_N| ≥ δ0 − this [m]
    "friction_velocity": 1e-3,  # v of the friction compensation [m/s]
    "centre_crossing": False,  # let the target cross the centre (the paper taken literally)
    "soft_stop_start": 6e-4,  # soft stop beyond this |x| [m] …
    "soft_stop_kp": 0.0,  # … with this stiffness [1/s²]
    "orbit_stiffness": 0.0,  # phase 2 force rising with the orbit [N/m]
    "orbit_radius": 3e-4,  # … above this |r_r| [m]
    "contact_ramp": 0.0,  # phase 2 force built up over this time [s]
    "prediction_periods": 0.0,  # delay compensation [-] (0: the paper; the reference has 1.5)
    "friction_at_rest": False,  # friction compensation along the demand at rest
    "synchronous": False,  # phase 2: the synchronous law instead of the paper's
    "sync_gain": 10.0,  # its adaptation gain g [1/s]
    "sync_filter": 0.05,  # its demodulation time constant τ [s]
    "sync_compliance_re": 0.0,  # γ sought, real part [m/N]
    "sync_compliance_im": 0.0,  # γ sought, imaginary part [m/N]
}

#: ControllerParameters::validate: (key, rule, test), in its order (tests/test_params.py probes
#: `rubsim check` with values on both sides of each rule).
RULES = [
    ("r_limit", "must be > 0", lambda v: v > 0.0),
    ("approach_a", "must be > 0", lambda v: v > 0.0),
    ("approach_alpha", "must be ≥ 0", lambda v: v >= 0.0),
    ("f_perm", "must be ≥ 0", lambda v: v >= 0.0),
    ("conversion_coefficient", "must be > 0", lambda v: v > 0.0),
    ("position_kp", "must be > 0", lambda v: v > 0.0),
    ("position_kd", "must be ≥ 0", lambda v: v >= 0.0),
    ("target_limit", "must be > 0", lambda v: v > 0.0),
    ("hold_radius", "must be ≥ 0", lambda v: v >= 0.0),
    ("contact_tolerance", "must be ≥ 0", lambda v: v >= 0.0),
    ("friction_velocity", "must be > 0", lambda v: v > 0.0),
    ("soft_stop_start", "must be > 0", lambda v: v > 0.0),
    ("soft_stop_kp", "must be ≥ 0", lambda v: v >= 0.0),
    ("orbit_stiffness", "must be ≥ 0", lambda v: v >= 0.0),
    ("orbit_radius", "must be ≥ 0", lambda v: v >= 0.0),
    ("contact_ramp", "must be ≥ 0", lambda v: v >= 0.0),
    ("prediction_periods", "must be ≥ 0", lambda v: v >= 0.0),
    ("sync_gain", "must be > 0", lambda v: v > 0.0),
    ("sync_filter", "must be > 0", lambda v: v > 0.0),
    ("sync_compliance_re", "must be finite", lambda v: True),
    ("sync_compliance_im", "must be finite", lambda v: True),
]


def parameters(table) -> dict:
    """The tuning from ``config.parameters`` (a namespace), defaults filled in, numbers as
    floats, checked by the rules of params.rs (ParamsError: exit code 2)."""
    given = vars(table) if table is not None else {}
    unknown = sorted(set(given) - set(DEFAULTS))
    if unknown:
        raise ParamsError(f"`controller.{unknown[0]}`: unknown field")
    p = dict(DEFAULTS, **given)
    for key, default in DEFAULTS.items():
        value = p[key]
        if isinstance(default, bool):
            if not isinstance(value, bool):
                raise ParamsError(f"`controller.{key}` = {value!r}: must be true or false")
        elif isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ParamsError(f"`controller.{key}` = {value!r}: must be a number")
        else:
            p[key] = float(value)
    for key, rule, ok in RULES:
        if not (ok(p[key]) and math.isfinite(p[key])):
            raise ParamsError(f"`controller.{key}` = {p[key]}: {rule}")
    return p


def ring_loop(p: dict) -> RingLoop:
    """The ring position loop of the tuning (``ControllerParameters::ring_loop``)."""
    return RingLoop(
        kp=p["position_kp"],
        kd=p["position_kd"],
        soft_stop_start=p["soft_stop_start"],
        soft_stop_kp=p["soft_stop_kp"],
        friction_velocity=p["friction_velocity"],
        prediction_periods=p["prediction_periods"],
        friction_at_rest=p["friction_at_rest"],
    )


def model_from(table) -> ActuatorModel:
    """The actuator model from ``config.model``."""
    try:
        return ActuatorModel(**{k: float(v) for k, v in vars(table).items()})
    except (TypeError, ValueError) as e:
        raise ParamsError(f"config.model: {e}") from None


# --- synchronous.rs: the synchronous phase 2 --------------------------------------------------


def mul(a: tuple[float, float], b: tuple[float, float]) -> tuple[float, float]:
    """The complex product of two points."""
    return (a[0] * b[0] - a[1] * b[1], a[0] * b[1] + a[1] * b[0])


def turned_back(z: tuple[float, float], angle: float) -> tuple[float, float]:
    """z e^{−iφ}: a point in the frame turning with the encoder."""
    s, c = math.sin(angle), math.cos(angle)
    return mul(z, (c, -s))


class Synchronous:
    """The synchronous phase 2 (docs/controller.md "Synchronous phase 2"): the ring target
    C e^{iφ}, C adapted until the filtered rotor displacement Z_R is γ times the estimated
    synchronous force on the ring F̂ (``SynchronousLaw``)."""

    def __init__(self, p: dict, ring_mass: float, rotor, ring, angle: float):
        self.gain, self.filter = p["sync_gain"], p["sync_filter"]
        self.compliance = (p["sync_compliance_re"], p["sync_compliance_im"])
        self.ring_mass, self.kp, self.kd = ring_mass, p["position_kp"], p["position_kd"]
        ring = turned_back(ring, angle)
        self.amplitude, self.rotor, self.ring = ring, turned_back(rotor, angle), ring

    def force(self, omega: float) -> tuple[float, float]:
        """F̂ = (m(k_p − Ω²) + iΩ m k_d) Z_X − m(k_p + iΩ k_d) C [N]."""
        m = self.ring_mass
        a = mul((m * (self.kp - omega * omega), omega * m * self.kd), self.ring)
        b = mul((m * self.kp, omega * m * self.kd), self.amplitude)
        return (a[0] - b[0], a[1] - b[1])

    def step(self, rotor, ring, angle: float, omega: float, dt: float, limit: float) -> tuple[float, float]:
        """One period: filters and C advanced (|C| held to ``limit``); the target C e^{iφ}."""
        blend = dt / self.filter
        new_rotor, new_ring = turned_back(rotor, angle), turned_back(ring, angle)
        self.rotor = (self.rotor[0] + blend * (new_rotor[0] - self.rotor[0]),
                      self.rotor[1] + blend * (new_rotor[1] - self.rotor[1]))
        self.ring = (self.ring[0] + blend * (new_ring[0] - self.ring[0]),
                     self.ring[1] + blend * (new_ring[1] - self.ring[1]))
        sought = mul(self.compliance, self.force(omega))
        error = (self.rotor[0] - sought[0], self.rotor[1] - sought[1])
        amplitude = (self.amplitude[0] - self.gain * dt * error[0], self.amplitude[1] - self.gain * dt * error[1])
        size = norm(amplitude)
        scale = limit / size if size > limit else 1.0
        self.amplitude = (scale * amplitude[0], scale * amplitude[1])
        return mul(self.amplitude, (math.cos(angle), math.sin(angle)))


# --- two_phase.rs: the two-phase law as a step function ---------------------------------------


def approach(p: dict, gap_rate: float, rotor_radius: float, relative: float, integral: float,
             dt: float) -> tuple[float, float]:
    """Phase-1 desired relative distance |r_N,des| = |r_N| − ∫(|ṙ_N| − A e^{α|r_r|}) dt
    (eqs. 4–5), and the integral advanced by explicit Euler. |ṙ_N| is read as the radial
    approach speed d|r_N|/dt (docs/controller.md)."""
    v_pmax = p["approach_a"] * math.exp(p["approach_alpha"] * rotor_radius)
    return (relative - integral, integral + dt * (gap_rate - v_pmax))


class TwoPhase(Controller):
    """Automatic activation (latched), phase 1 soft approach, phase 2 permanent contact (eq. 6),
    and the ring loop by feedback linearisation (docs/controller.md "The paper's law")."""

    def __init__(self, params):
        super().__init__(params)
        config = params.config
        self.p = parameters(getattr(config, "parameters", None))
        self.model = model_from(config.model)
        self.clearance = float(config.clearance)  # δ0 [m]
        self.dt = config.dt  # ΔtC [s]
        p = self.p
        self.ring_loop = ring_loop(p)
        # ControllerState
        self.phase = Phase.INACTIVE
        self.previous = None  # the previous frame's (r_r, r_a)
        self.approach_integral = 0.0  # ∫(|ṙ_N| − v_pmax) dt [m]
        self.angle = 0.0  # last valid target angle φ_r [rad]
        self.previous_target = None  # the previous ring target, None after a phase change
        self.contact_periods = 0  # periods in phase 2 (for the force ramp)
        self.previous_angle = 0.0  # the previous frame's encoder angle [rad]
        self.synchronous = None  # the synchronous phase 2's state

    def step(self, frame):
        p, dt = self.p, self.dt
        rotor = (frame.rotor_x, frame.rotor_y)
        ring = (frame.ring_x, frame.ring_y)
        relative = (rotor[0] - ring[0], rotor[1] - ring[1])
        relative_distance = norm(relative)
        rotor_prev, ring_prev = self.previous if self.previous is not None else (rotor, ring)
        relative_distance_prev = norm((rotor_prev[0] - ring_prev[0], rotor_prev[1] - ring_prev[1]))
        ring_velocity = ((ring[0] - ring_prev[0]) / dt, (ring[1] - ring_prev[1]) / dt)
        gap_rate = (relative_distance - relative_distance_prev) / dt
        rotor_radius = norm(rotor)
        omega = (frame.encoder_angle - self.previous_angle) / dt if self.previous is not None else 0.0
        old_phase, old_target = self.phase, self.previous_target
        self.previous = (rotor, ring)
        self.previous_angle = frame.encoder_angle
        # Activation (latched) and phase changes.
        if self.phase == Phase.INACTIVE and relative_distance > p["r_limit"]:
            self.phase = Phase.APPROACH
            self.approach_integral = 0.0
            self.previous_target = None
        if self.phase == Phase.APPROACH and relative_distance >= self.clearance - p["contact_tolerance"]:
            self.phase = Phase.CONTACT
        # Target angle, held near the origin where φ_r is undefined.
        if rotor_radius >= p["hold_radius"]:
            self.angle = math.atan2(rotor[1], rotor[0])
        if self.phase == Phase.INACTIVE:
            target = (0.0, 0.0)
        elif self.phase == Phase.APPROACH:
            rho, self.approach_integral = approach(
                p, gap_rate, rotor_radius, relative_distance, self.approach_integral, dt
            )
            target = ring_target(rotor_radius, self.angle, rho, p["centre_crossing"])
        elif p["synchronous"]:
            if old_phase != Phase.CONTACT:
                self.synchronous = Synchronous(p, self.model.ring_mass, rotor, ring, frame.encoder_angle)
            target = self.synchronous.step(rotor, ring, frame.encoder_angle, omega, dt, p["target_limit"])
        else:
            if p["contact_ramp"] > 0.0:
                ramp = fmin(float(self.contact_periods) * dt / p["contact_ramp"], 1.0)
            else:
                ramp = 1.0
            self.contact_periods += 1
            force = ramp * (p["f_perm"] + p["orbit_stiffness"] * fmax(rotor_radius - p["orbit_radius"], 0.0))
            rho = self.clearance + force / p["conversion_coefficient"]
            target = ring_target(rotor_radius, self.angle, rho, p["centre_crossing"])
        target = limit_per_axis(target, p["target_limit"])
        if old_target is not None and old_phase == self.phase:
            target_velocity = ((target[0] - old_target[0]) / dt, (target[1] - old_target[1]) / dt)
        else:
            target_velocity = (0.0, 0.0)
        self.previous_target = target
        _, current_x, _ = self.ring_loop.axis(self.model, dt, target[0], target_velocity[0], ring[0], ring_velocity[0])
        _, current_y, _ = self.ring_loop.axis(self.model, dt, target[1], target_velocity[1], ring[1], ring_velocity[1])
        return ActuatorCommand(k=frame.k, current_x=current_x, current_y=current_y, phase=int(self.phase))


if __name__ == "__main__":
    sys.exit(TwoPhase.main())
