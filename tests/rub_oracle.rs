//! The moving-ring rub oracle (docs/validation.md "Rub with a moving ring"): the synchronous
//! forward full annular rub of the FE rotor in a ring that moves, solved in the frequency domain,
//! against rubsim's 8 s reference runs for three soft mounts and for the paper's law at
//! F_u = 10 N, whose ring loop is a mount with the controller's sampled transfer function.

use controller::{ControllerConfig, ControllerParameters, ControllerState};
use nalgebra::Complex;
use plant::closed_loop::{run_closed_loop, Sample};
use plant::link::Computed;
use plant::metrics::{compute, MetricWindows};
use plant::rig::{rpm_to_rad_per_s, Rig};
use plant::scenario::Scenario;
use plant::steady_rub::SteadyRub;
use protocol::{ActuatorCommand, Phase, SensorFrame};

type C64 = Complex<f64>;

const PASSIVE: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../scenarios/passive-500rpm.toml");
const ACTIVE: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../scenarios/active-500rpm.toml");

/// Spin periods at the end of a run over which rubsim's steady state is taken [-]: 1.92 s at
/// 500 rpm, a whole number of periods of every harmonic of the spin.
const SPIN_PERIODS: usize = 16;

fn scenario(file: &str, overrides: &[String]) -> Scenario {
    Scenario::load(std::path::Path::new(file), overrides).unwrap()
}

/// The oracle (docs/validation.md), `plant::steady_rub`, in a ring of dynamic stiffness `ring`.
fn steady_rub(s: &Scenario, ring: &dyn Fn(f64) -> C64) -> SteadyRub {
    plant::steady_rub::steady_rub(s, &|radius| 1.0 / ring(radius)).unwrap()
}

/// A passive mount per axis: Z = k − m_a Ω² + iΩc.
fn mount(s: &Scenario, k: f64, c: f64) -> impl Fn(f64) -> C64 {
    let (omega, m_a) = (rpm_to_rad_per_s(s.spin.speed_rpm), s.ring.mass);
    move |_| C64::new(k - m_a * omega * omega, omega * c)
}

/// The fundamental of tanh(a cos θ) over cos θ, (1/π)∫tanh(a cos θ) cos θ dθ over a period: the
/// describing function of a friction compensation F tanh(ẋ/v) at a velocity amplitude a·v (4/π
/// as a → ∞: ideal Coulomb friction). Midpoint rule on 4096 points.
fn tanh_fundamental(a: f64) -> f64 {
    let n = 4096;
    let h = std::f64::consts::TAU / n as f64;
    let sum: f64 = (0..n).map(|j| (h * (j as f64 + 0.5)).cos()).map(|c| (a * c).tanh() * c).sum();
    sum * h / std::f64::consts::PI
}

/// The paper's ring loop with its target held at the centre, as a mount (docs/validation.md):
/// per axis the PD law on the ring predicted 1.5 ΔtC ahead with a backward-difference velocity,
/// the stiffness cancellation at that position, the command held over the next period and
/// lagged by the amplifier; on the ring the magnet's negative stiffness and the return spring;
/// the guidance friction and its compensation by their fundamentals.
fn paper_ring_loop(s: &Scenario) -> impl Fn(f64) -> C64 {
    let p = ControllerParameters::from_table(&s.controller).unwrap();
    let a = &s.actuator;
    let omega = rpm_to_rad_per_s(s.spin.speed_rpm);
    let (dt, m_a) = (s.timing.dt_controller, s.ring.mass);
    let i = C64::new(0.0, 1.0);
    let z_inverse = (-i * omega * dt).exp();
    let difference = (1.0 - z_inverse) / dt;
    let predicted = 1.0 + p.prediction_periods * dt * difference;
    let held = z_inverse * (1.0 - z_inverse) / (i * omega * dt) / (1.0 + i * omega * a.amplifier_time_constant);
    let magnet_stiffness = 4.0 * a.force_constant * a.bias_current.powi(2) / a.air_gap.powi(3);
    let net_spring = a.return_stiffness - magnet_stiffness;
    let linear = -m_a * omega * omega + m_a * held * (p.position_kp * predicted + p.position_kd * difference)
        - net_spring * (held * predicted - 1.0);
    let (friction, scale) = (a.guidance_friction, p.friction_velocity);
    move |radius: f64| {
        if radius == 0.0 {
            return linear;
        }
        let compensation = held * tanh_fundamental(difference.norm() * radius / scale) * difference / difference.norm();
        linear - friction / radius * (compensation - 4.0 / std::f64::consts::PI * i)
    }
}

/// rubsim's steady state over the last [`SPIN_PERIODS`] spin periods of the run (mean F_k,
/// projections of r_r and r_a onto e^{iΩt}), its steady largest deflection, and for a
/// controller the share of those periods in phase 2 with the target at the centre.
fn rubsim(s: &Scenario, controller: Option<ControllerConfig>) -> (SteadyRub, f64) {
    let mut rig = Rig::from_scenario(s).unwrap();
    let mut samples: Vec<Sample> = Vec::new();
    let mut state = ControllerState::default();
    let mut centred = Vec::new();
    let mut law = |frame: &SensorFrame| match &controller {
        None => ActuatorCommand { k: frame.k, ..Default::default() },
        Some(config) => {
            let (next, command, report) = config.step(&state, frame);
            state = next;
            centred.push(next.phase == Phase::Contact && report.target == (0.0, 0.0));
            command
        }
    };
    run_closed_loop(&mut rig, s.periods(), &mut Computed::new(&mut law), |x| {
        samples.push(*x);
        Ok(())
    })
    .unwrap();
    let omega = rpm_to_rad_per_s(s.spin.speed_rpm);
    let n = (SPIN_PERIODS as f64 * std::f64::consts::TAU / omega / s.timing.dt_controller).round() as usize;
    let tail = &samples[samples.len() - n..];
    let project = |z: fn(&SensorFrame) -> C64| {
        tail.iter().map(|x| z(&x.frame) * C64::from_polar(1.0, -omega * x.frame.t)).sum::<C64>() / n as f64
    };
    let steady = SteadyRub {
        force: tail.iter().map(|x| x.contact_force).sum::<f64>() / n as f64,
        rotor: project(|f| C64::new(f.rotor_x, f.rotor_y)),
        ring: project(|f| C64::new(f.ring_x, f.ring_y)),
        deflection: compute(&samples, &MetricWindows::of(s)).deflection.shaft_steady_max_m.value,
    };
    let held = centred.iter().rev().take(n).filter(|&&c| c).count() as f64 / n as f64;
    (steady, held)
}

/// Relative difference of a complex amplitude [-].
fn off(measured: C64, expected: C64) -> f64 {
    (measured - expected).norm() / expected.norm()
}

/// Asserts rubsim's steady state within `tolerance` of the oracle's: the force, the rotor's and
/// the ring's complex amplitudes relative to their own size, the deflection relative to itself.
fn agree(what: &str, measured: &SteadyRub, oracle: &SteadyRub, tolerance: [f64; 4]) {
    let errors = [
        (measured.force - oracle.force).abs() / oracle.force,
        off(measured.rotor, oracle.rotor),
        off(measured.ring, oracle.ring),
        (measured.deflection - oracle.deflection).abs() / oracle.deflection,
    ];
    eprintln!("{what}: rubsim {measured:?}\n  oracle {oracle:?}\n  relative errors {errors:?}");
    for ((name, e), limit) in ["F_N", "R", "X", "deflection"].iter().zip(errors).zip(tolerance) {
        assert!(e <= limit, "{what}: {name} off by {e:.2e} (limit {limit:.0e})");
    }
}

/// Three soft mounts at the reference point (F_u = 30 N, μ = 0.3, 500 rpm). The stiffest mount's
/// ring orbits at 40 µm, whose amplitude agrees to 1.2e-4, and its steady maximum deflection
/// still carries a decaying 30 Hz transient of 0.17 % at 8 s (the mean agrees to 3e-6).
#[test]
fn soft_mounts_reach_the_frequency_domain_steady_state() {
    for (k, c) in [(4.5e4, 600.0), (9e4, 850.0), (5e5, 2000.0)] {
        let s = scenario(PASSIVE, &[format!("ring.mount_stiffness={k}"), format!("ring.mount_damping={c}")]);
        let (measured, _) = rubsim(&s, None);
        let what = format!("mount {k} N/m, {c} N s/m");
        agree(&what, &measured, &steady_rub(&s, &mount(&s, k, c)), [1e-4, 1e-4, 2e-4, 2e-3]);
        // And rubsim's run stays above the passive floor (docs/metrics.md "Baselines").
        let floor = plant::steady_rub::passive_floor(&s).unwrap();
        assert!(measured.deflection > floor, "{what}: {} m below the floor {floor} m", measured.deflection);
    }
}

/// The paper's law at F_u = 10 N without the guidance friction: phase 2 with the target at the
/// centre throughout, so its ring loop is a mount, of the sampled law's dynamic stiffness
/// (45.66 kN/m, 610.8 N s/m at 500 rpm). Taken as a plain m_a k_p, m_a k_d mount the oracle
/// misses by 0.4 % in F_N and 1.2 % in X: the test tells the two apart.
#[test]
fn the_paper_s_law_at_10_n_reaches_the_frequency_domain_steady_state() {
    let s = scenario(ACTIVE, &["unbalance.force=10.0".to_string(), "actuator.guidance_friction=0.0".to_string()]);
    let config = rubsim_orchestrator::setup::controller_config(&s).unwrap().unwrap();
    let (measured, centred) = rubsim(&s, Some(config));
    assert_eq!(centred, 1.0, "the target leaves the centre");
    agree(
        "paper's law at 10 N, no guidance friction",
        &measured,
        &steady_rub(&s, &paper_ring_loop(&s)),
        [1e-4, 1e-4, 2e-4, 1e-4],
    );
    let p = ControllerParameters::from_table(&s.controller).unwrap();
    let plain = steady_rub(&s, &mount(&s, s.ring.mass * p.position_kp, s.ring.mass * p.position_kd));
    assert!((measured.force - plain.force).abs() / plain.force > 3e-3 && off(measured.ring, plain.ring) > 1e-2);
}

/// Issue 29: at F_u = 10 and 20 N the reference law (guidance friction and all) keeps its
/// target at the centre in every period of the steady window, and its steady state is that of
/// the m_a k_p = 45 kN/m, m_a k_d = 600 N s/m mount within 0.2 % in F_N and 1.1 % in the
/// deflection (its ring orbit differs by 22 % at 10 N: the guidance friction, docs/validation.md); at
/// 30 N the target follows φ_r in every period.
#[test]
fn the_reference_law_is_a_mount_below_30_n() {
    for (force, share) in [(10.0, 1.0), (20.0, 1.0), (30.0, 0.0)] {
        let s = scenario(ACTIVE, &[format!("unbalance.force={force}")]);
        let config = rubsim_orchestrator::setup::controller_config(&s).unwrap().unwrap();
        let (measured, centred) = rubsim(&s, Some(config));
        assert_eq!(centred, share, "F_u = {force} N");
        if share == 1.0 {
            let p = ControllerParameters::from_table(&s.controller).unwrap();
            let (k, c) = (s.ring.mass * p.position_kp, s.ring.mass * p.position_kd);
            let mount = format!("ring.mount_stiffness={k}");
            let passive =
                scenario(PASSIVE, &[format!("unbalance.force={force}"), mount, format!("ring.mount_damping={c}")]);
            let (mounted, _) = rubsim(&passive, None);
            agree(
                &format!("reference law at {force} N against its mount"),
                &measured,
                &mounted,
                [2e-3, 1e-2, 0.25, 1.1e-2],
            );
        }
    }
}

/// The passive floor of the robustness map (docs/metrics.md "Baselines"): at each of its 12
/// points, no passive mount of a frequency-domain scan (k from just above m_a Ω² to 1e8 N/m, c
/// from 0 to 2e4 N s/m) leaves less steady largest deflection than the rigid centred ring, and
/// the floor grows with F_u as the map's analysis found: 0.49 / 0.59 / 0.70 / 0.82 mm.
#[test]
fn no_passive_mount_goes_below_the_rigid_centred_ring() {
    for (f_u, expected) in [(10.0, 0.49e-3), (20.0, 0.59e-3), (30.0, 0.70e-3), (40.0, 0.82e-3)] {
        for mu in [0.2, 0.3, 0.5] {
            let s = scenario(PASSIVE, &[format!("unbalance.force={f_u}"), format!("contact.mu={mu}")]);
            let model = plant::steady_rub::RubModel::new(&s).unwrap();
            let floor = model.passive_floor().unwrap();
            eprintln!("F_u {f_u} N, μ {mu}: floor {floor:.4e} m");
            assert!((floor - expected).abs() <= 0.03 * expected, "F_u {f_u}, μ {mu}: floor {floor:.4e} m");
            let m_a_omega2 = s.ring.mass * rpm_to_rad_per_s(s.spin.speed_rpm).powi(2);
            let mut solved = 0;
            for k in (0..=30).map(|j| 1.01 * m_a_omega2 * (1e8 / m_a_omega2).powf(j as f64 / 30.0)) {
                for c in [0.0, 50.0, 200.0, 1000.0, 2000.0, 5000.0, 2e4] {
                    let rub = model.rub(&|_| 1.0 / mount(&s, k, c)(0.0)).unwrap();
                    assert!(rub.deflection >= floor, "F_u {f_u}, μ {mu}, mount {k:.3e}/{c}: {:.4e} m", rub.deflection);
                    solved += 1;
                }
            }
            assert_eq!(solved, 31 * 7);
        }
    }
}
