use super::*;
use crate::passivity::PassivityMethod;

const DT: f64 = 1e-3;
const MS: u64 = 1_000_000;

fn pc() -> SlavePassivity {
    let cfg = PassivitySection {
        max_correction_m_s: 10.0,
        ..PassivitySection::default()
    };
    SlavePassivity::new(cfg, 1.0)
}

/// The tool pushes into a wall (−z) whose force on it is +z: energy out of the channel.
fn press(p: &mut SlavePassivity, n: u64, remote: Option<f64>) -> SlavePcOutput {
    p.step(
        &SlavePcInput {
            velocity: Vector3::new(0.0, 0.0, -0.1),
            force: Vector3::new(0.0, 0.0, 5.0),
            remote_input_j: remote,
            now_ns: n * MS,
        },
        DT,
    )
}

#[test]
fn without_credit_the_tool_backs_off_along_the_force() {
    let mut p = pc();
    press(&mut p, 0, Some(0.0));
    for n in 1..50 {
        let out = press(&mut p, n, None);
        // Exactly cancels the approach: no energy delivered.
        assert!(
            (out.correction - Vector3::new(0.0, 0.0, 0.1)).norm() < 1e-9,
            "{out:?}"
        );
    }
    let r = p.report();
    assert!(r.observed_j.abs() < 1e-12, "{r:?}");
    assert!((p.drift() - Vector3::new(0.0, 0.0, 0.1 * 0.05)).norm() < 1e-9);
    assert!(r.dissipated_j > 0.0);
}

#[test]
fn with_credit_the_velocity_is_untouched() {
    let mut p = pc();
    p.observe(Some(0.0), 0);
    for n in 1..50 {
        let out = press(&mut p, n, Some(1.0));
        assert_eq!(out.correction, Vector3::zeros());
    }
    // 5 N × 0.1 m/s for 49 ms.
    assert!((p.report().output_j - 0.0245).abs() < 1e-9);
}

#[test]
fn drift_returns_to_zero_in_free_motion() {
    let mut p = pc();
    press(&mut p, 0, Some(0.0));
    for n in 1..50 {
        press(&mut p, n, None);
    }
    assert!(p.drift().norm() > 1e-3);
    // Free motion: no force, so compensating costs no energy.
    for n in 50..8000 {
        p.step(
            &SlavePcInput {
                velocity: Vector3::zeros(),
                force: Vector3::zeros(),
                remote_input_j: None,
                now_ns: n * MS,
            },
            DT,
        );
    }
    assert!(p.drift().norm() < 1e-5, "drift {}", p.drift().norm());
    assert!(p.report().observed_j.abs() < 1e-12);
}

#[test]
fn drift_compensation_spends_no_more_than_the_surplus() {
    let mut p = pc();
    press(&mut p, 0, Some(0.0));
    for n in 1..50 {
        press(&mut p, n, None);
    }
    // Resting on the wall (force, no motion) with a small surplus: compensating the drift
    // moves the tool into the force, which may cost only what the observer has.
    let mut last = p.report();
    for n in 50..500 {
        p.step(
            &SlavePcInput {
                velocity: Vector3::zeros(),
                force: Vector3::new(0.0, 0.0, 5.0),
                remote_input_j: Some(0.001),
                now_ns: n * MS,
            },
            DT,
        );
        let r = p.report();
        assert!(r.observed_j >= -1e-12, "{r:?}");
        last = r;
    }
    assert!(last.output_j > 0.0);
}

#[test]
fn observing_only_never_corrects() {
    let cfg = PassivitySection {
        method: PassivityMethod::None,
        ..PassivitySection::default()
    };
    let mut p = SlavePassivity::new(cfg, 1.0);
    for n in 0..50 {
        assert_eq!(press(&mut p, n, Some(0.0)).correction, Vector3::zeros());
    }
    assert!(p.report().observed_j < -0.02);
}

#[test]
fn the_motion_scale_normalises_the_power() {
    let cfg = PassivitySection::default();
    let mut p = SlavePassivity::new(cfg, 0.5);
    p.observe(Some(0.0), 0);
    for n in 1..11 {
        press(&mut p, n, Some(1.0));
    }
    // 5 N × 0.1 m/s / 0.5 for 10 ms.
    assert!((p.report().output_j - 1.0 * 0.010).abs() < 1e-9);
}
