//! The active auxiliary bearing's actuators (docs/model.md): per axis a differential
//! electromagnet pair driven by a current amplifier with first-order lag and a slew limit (its
//! supply voltage over the coils' inductance), a return spring,
//! Coulomb guidance friction and end stops. The spring enters the linear system, friction and
//! stops are set-valued links; this module holds the magnet force law and the coil currents.

/// Physical values of one actuator axis (docs/rig.md "Actuators").
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ActuatorParameters {
    /// Nominal air gap s0 [m].
    pub air_gap: f64,
    /// Bias current i0 [A]; the control current is limited to |i| ≤ i0.
    pub bias_current: f64,
    /// Force constant k_m [N m²/A²].
    pub force_constant: f64,
    /// Amplifier time constant τ_i [s].
    pub amplifier_time_constant: f64,
    /// Largest rate of change of the coil current |di/dt| [A/s]: the amplifier's supply voltage
    /// over the coil inductance, U_s/L.
    pub slew_rate: f64,
}

impl ActuatorParameters {
    /// F = k_m [(i0 + i)²/(s0 − x)² − (i0 − i)²/(s0 + x)²] [N], + towards +x.
    pub fn force(&self, current: f64, x: f64) -> f64 {
        let (i0, s0) = (self.bias_current, self.air_gap);
        self.force_constant * ((i0 + current).powi(2) / (s0 - x).powi(2) - (i0 - current).powi(2) / (s0 + x).powi(2))
    }

    /// The coil current after a step `dt` of the amplifier with the command held: exact
    /// solution of di/dt = clamp((i_cmd − i)/τ, ±S), the command first limited to ±i0.
    pub fn advance_current(&self, current: f64, command: f64, dt: f64) -> f64 {
        self.advance_current_by(current, command, dt, self.lag(dt))
    }

    /// e^{−dt/τ_i}: the part of a current error left after `dt` [-].
    pub fn lag(&self, dt: f64) -> f64 {
        (-dt / self.amplifier_time_constant).exp()
    }

    /// [`Self::advance_current`] with the step's [`Self::lag`] computed once (the same bits).
    ///
    /// The lag's slope (i_target − i)/τ stays within the slew rate S while |i_target − i| ≤ S τ:
    /// then the current follows the lag's exponential alone. Beyond, it slews at ±S until it
    /// comes within S τ of the target, and follows the exponential from there for what is left
    /// of the step (the slope is continuous at the switch).
    pub fn advance_current_by(&self, current: f64, command: f64, dt: f64, lag: f64) -> f64 {
        let target = command.clamp(-self.bias_current, self.bias_current);
        let (gap, knee) = (target - current, self.slew_rate * self.amplifier_time_constant);
        if gap.abs() <= knee {
            return target + (current - target) * lag;
        }
        let slewing = (gap.abs() - knee) / self.slew_rate;
        if slewing >= dt {
            return current + gap.signum() * self.slew_rate * dt;
        }
        let at_knee = target - gap.signum() * knee;
        target + (at_knee - target) * (-(dt - slewing) / self.amplifier_time_constant).exp()
    }
}

/// Coil control currents of the x and y axes [A], and the commands they follow.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Coils {
    /// Actual control currents (i_x, i_y) [A].
    pub current: [f64; 2],
    /// Commanded control currents, held over the controller period [A].
    pub command: [f64; 2],
}

#[cfg(test)]
mod tests {
    use super::*;

    const RIG: ActuatorParameters = ActuatorParameters {
        air_gap: 2e-3,
        bias_current: 1.0,
        force_constant: 1e-3,
        amplifier_time_constant: 2e-4,
        slew_rate: f64::INFINITY,
    };

    #[test]
    fn gains_at_the_centre_match_the_rig_table() {
        // 1000 N at i = i0; 1000 N/A; negative stiffness 5e5 N/m.
        assert!((RIG.force(1.0, 0.0) - 1000.0).abs() < 1e-9);
        let h = 1e-7;
        let gain = (RIG.force(h, 0.0) - RIG.force(-h, 0.0)) / (2.0 * h);
        assert!((gain - 1000.0).abs() < 1e-4);
        let stiffness = (RIG.force(0.0, h) - RIG.force(0.0, -h)) / (2.0 * h);
        assert!((stiffness - 5e5).abs() < 1.0);
    }

    #[test]
    fn the_lag_reaches_63_percent_after_one_time_constant_in_any_number_of_steps() {
        for steps in [1, 10, 100] {
            let mut i = 0.0;
            for _ in 0..steps {
                i = RIG.advance_current(i, 0.5, 2e-4 / steps as f64);
            }
            assert!((i - 0.5 * (1.0 - (-1.0f64).exp())).abs() < 1e-12);
        }
        assert_eq!(RIG.advance_current(1.0, 5.0, 1.0), 1.0);
    }
}
