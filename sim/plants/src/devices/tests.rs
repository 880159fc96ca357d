//! Behaviour of the device model as a whole: energy, end-stops, saturation, servo
//! latching, quantisation, friction, determinism.

use nalgebra::Vector3;
use teleop_hw::{ForceActuator, HandleSensor};

use super::*;

const MS: u64 = 1_000_000;

fn frictionless(mut spec: DeviceSpec) -> HapticDevice {
    spec.coulomb_n = 0.0;
    spec.viscous_n_s_per_m = 0.0;
    spec.wrist_coulomb_nm = 0.0;
    HapticDevice::new(spec).unwrap()
}

#[test]
fn a_free_frictionless_handle_keeps_its_kinetic_energy() {
    let mut d = frictionless(DeviceSpec::phantom_omni());
    d.read_handle(0).unwrap();
    d.place(Vector3::zeros(), Vector3::new(0.01, 0.05, -0.02));
    let e0 = d.kinetic_energy();
    for k in 1..=1000 {
        d.read_handle(k * MS).unwrap();
        let e = d.kinetic_energy();
        assert!((e - e0).abs() <= 1e-12 * e0, "step {k}: {e} vs {e0}");
    }
    // 1 s at 5 cm/s along y: well inside the ±80 mm box, no stop touched.
    assert!((d.kinematics().position.y - 0.05).abs() < 1e-9);
}

/// With a hand spring `k` and no damping, symplectic Euler conserves exactly
/// `H̃ = H − ½ dt k x·v` (H the true energy). By `½mv² + ½kx² ≥ √(km)|x||v|`,
/// `|H − H̃| ≤ ½ ω dt H`, so `H` stays within about `ω dt · H0` of `H0` for ever, without
/// drift. Here `ω dt = 0.0058`: the bound is 0.6 %, and a first-order integrator that
/// drifted would leave it within a few periods.
#[test]
fn a_handle_on_an_undamped_hand_spring_keeps_its_energy_within_omega_dt() {
    let (k, m_hand) = (300.0, 0.4);
    let mut d = frictionless(DeviceSpec::sigma7());
    let m = d.spec().apparent_mass_kg + m_hand;
    let omega: f64 = (k / m).sqrt();
    let dt = d.spec().substep_ns() as f64 * 1e-9;
    let spring = move |_: u64, s: &Kinematics| {
        let load = HandLoad {
            force: -k * s.position,
            mass_kg: m_hand,
            ..HandLoad::NONE
        };
        (load, DeviceInputs::default())
    };
    d.advance_with(0, spring);
    d.place(Vector3::new(0.02, -0.01, 0.0), Vector3::new(0.0, 0.0, 0.1));
    let energy = |d: &HapticDevice| {
        let s = d.kinematics();
        0.5 * m * s.velocity.norm_squared() + 0.5 * k * s.position.norm_squared()
    };
    let e0 = energy(&d);
    let period_ms = (std::f64::consts::TAU / omega * 1e3) as u64;
    let mut worst: f64 = 0.0;
    for t in 1..=100 * period_ms {
        d.advance_with(t * MS, spring);
        worst = worst.max((energy(&d) - e0).abs() / e0);
    }
    let bound = omega * dt;
    assert!(worst <= bound, "energy error {worst} > ω dt = {bound}");
    assert!(worst > 0.05 * bound, "the check is not vacuous: {worst}");
}

#[test]
fn end_stops_hold_a_pushing_hand_and_never_pull() {
    let mut d = HapticDevice::new(DeviceSpec::phantom_omni()).unwrap();
    let k = d.spec().stop_stiffness_n_per_m;
    d.set_hand_load(HandLoad {
        force: Vector3::new(0.0, 3.0, -3.0),
        ..HandLoad::NONE
    });
    for t in 0..=2000 {
        d.read_handle(t * MS).unwrap();
    }
    let x = d.kinematics().position;
    // At rest against two faces: 3 N on a 20 N/mm stop is 0.15 mm in.
    assert!((x.y - (0.08 + 3.0 / k)).abs() < 2e-5, "y {x}");
    assert!((x.z + (0.06 + 3.0 / k)).abs() < 2e-5, "z {x}");
}

#[test]
fn an_impact_rebounds_within_the_energy_bound_and_the_stop_only_pushes() {
    let mut d = frictionless(DeviceSpec::phantom_omni());
    let (m, k) = (d.spec().apparent_mass_kg, d.spec().stop_stiffness_n_per_m);
    d.read_handle(0).unwrap();
    d.place(Vector3::new(0.03, 0.0, 0.0), Vector3::new(1.0, 0.0, 0.0));
    let mut deepest: f64 = 0.0;
    for t in 1..=400u64 {
        d.read_handle(t * 250_000).unwrap();
        let x = d.kinematics().position;
        let out = x - d.spec().workspace.project(&x);
        assert!(d.stop_force().dot(&out) <= 0.0, "pull at {x}");
        deepest = deepest.max(out.norm());
    }
    // All kinetic energy into the spring: δ = v √(m/k); damping only lowers it.
    assert!(
        deepest > 0.0 && deepest <= (m / k).sqrt() * 1.0001,
        "{deepest}"
    );
    let s = d.kinematics();
    assert!(s.velocity.x < -0.3, "rebounded: {}", s.velocity.x);
    assert!(s.position.x < 0.035, "left the stop: {}", s.position.x);
}

#[test]
fn rendered_force_is_saturated_then_folds_back_to_the_continuous_rating() {
    let mut d = HapticDevice::new(DeviceSpec::phantom_omni()).unwrap();
    d.apply_force(Vector3::new(30.0, 40.0, 0.0), 0).unwrap();
    d.read_handle(2 * MS).unwrap();
    let f = d.rendered_force();
    assert!((f.norm() - 3.3).abs() < 1e-12, "{f}");
    assert!((f.normalize() - Vector3::new(0.6, 0.8, 0.0)).norm() < 1e-12);
    assert_eq!(d.max_force_n(), 3.3);
    d.read_handle(300_000 * MS).unwrap();
    assert!((d.rendered_force().norm() - 0.88).abs() < 1e-3);

    let mut s = HapticDevice::new(DeviceSpec::sigma7()).unwrap();
    s.apply_force(Vector3::new(0.0, 0.0, -100.0), 0).unwrap();
    s.apply_torque(Vector3::new(2.0, 0.0, 0.0), 0).unwrap();
    s.read_handle(MS).unwrap();
    assert!((s.rendered_force() - Vector3::new(0.0, 0.0, -20.0)).norm() < 1e-12);
    assert!((s.rendered_torque() - Vector3::new(0.4, 0.0, 0.0)).norm() < 1e-12);
}

#[test]
fn a_command_takes_effect_at_the_next_servo_tick() {
    let mut d = HapticDevice::new(DeviceSpec::phantom_omni()).unwrap();
    let f = Vector3::new(0.0, 0.0, 1.0);
    d.apply_force(f, 0).unwrap();
    d.read_handle(500_000).unwrap();
    assert_eq!(d.rendered_force(), f);
    d.apply_force(2.0 * f, 500_000).unwrap();
    d.read_handle(750_000).unwrap();
    assert_eq!(d.rendered_force(), f, "1 kHz servo: not yet");
    d.read_handle(1_250_000).unwrap();
    assert_eq!(d.rendered_force(), 2.0 * f);
}

#[test]
fn readings_are_quantised_to_the_resolution() {
    let mut d = HapticDevice::new(DeviceSpec::phantom_omni()).unwrap();
    let x = Vector3::new(0.012_345_6, -0.033_333_3, 0.001_000_7);
    d.place(x, Vector3::zeros());
    d.place_wrist(Vector3::new(0.123, -0.2, 0.05), Vector3::zeros());
    let r = d.read_handle(0).unwrap();
    let res = 0.055e-3;
    for i in 0..3 {
        let n = r.pose.position[i] / res;
        assert!((n - n.round()).abs() < 1e-9, "not on the grid: {n}");
        assert!((r.pose.position[i] - x[i]).abs() <= res / 2.0 + 1e-15);
    }
    assert_ne!(r.pose.position, x);
    let step = 0.1f64.to_radians();
    let angle = r.pose.rotation.angle_to(&d.kinematics().rotation);
    assert!(angle > 0.0 && angle <= 1.5 * step, "{angle}");
}

#[test]
fn refused_commands_and_missing_capabilities() {
    let mut d = HapticDevice::new(DeviceSpec::phantom_omni()).unwrap();
    d.read_handle(0).unwrap();
    assert!(d.apply_force(Vector3::new(f64::NAN, 0.0, 0.0), MS).is_err());
    assert!(d
        .apply_force(Vector3::new(0.0, f64::INFINITY, 0.0), MS)
        .is_err());
    assert_eq!(
        d.time_ns(),
        0,
        "a refused force does not advance the device"
    );
    let e = d.apply_torque(Vector3::new(0.1, 0.0, 0.0), MS).unwrap_err();
    assert!(e.reason.contains("not actuated"), "{e}");
    let mut s = HapticDevice::new(DeviceSpec::sigma7()).unwrap();
    s.set_inputs(DeviceInputs {
        pedal: true,
        present: true,
        buttons: [true, true],
        gripper: 0.5,
    });
    let r = s.read_handle(0).unwrap();
    assert!(r.engaged && r.operator_present);
    assert_eq!(
        s.buttons(),
        [true, false],
        "the sigma.7 preset has one button"
    );
    assert!((r.gripper - 0.5).abs() < 0.006e-3 / 0.025);
    assert_eq!(
        d.read_handle(MS).unwrap().gripper,
        0.0,
        "the Omni has no gripper"
    );
}

#[test]
fn coulomb_friction_stops_a_coasting_handle_where_the_work_balances() {
    let mut d = HapticDevice::new(DeviceSpec::phantom_omni()).unwrap();
    d.read_handle(0).unwrap();
    let v0 = 0.1;
    d.place(Vector3::zeros(), Vector3::new(0.0, v0, 0.0));
    d.read_handle(200 * MS).unwrap();
    let s = d.kinematics();
    // ½ m v0² = F_c d.
    let expected = 0.5 * 0.045 * v0 * v0 / 0.26;
    assert!(
        (s.position.y - expected).abs() < 0.1 * expected,
        "{}",
        s.position.y
    );
    assert!(s.velocity.norm() < 1e-3, "{}", s.velocity.norm());
}

#[test]
fn same_calls_give_identical_readings() {
    let run = || {
        let mut d = HapticDevice::new(DeviceSpec::sigma7()).unwrap();
        let mut out = Vec::new();
        for k in 0..500u64 {
            let phase = k as f64 * 0.01;
            let f = Vector3::new(phase.sin(), phase.cos(), -0.5) * 5.0;
            d.apply_force(f, k * 700_000).unwrap();
            out.push(d.read_handle(k * 700_000 + 300_000).unwrap());
        }
        out
    };
    assert_eq!(run(), run());
}
