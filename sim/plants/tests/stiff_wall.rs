//! The spring-wall robot against stiff walls: the plant is stable and exact on its own, so
//! that an oscillation of a stiff-contact session comes from the loop, not the integrator.

use nalgebra::Vector3;
use teleop_hw::{Iso, ToolPoseActuator, ToolPoseSensor, WrenchSensor};
use teleop_plants::spring_wall::{substep_ns, SpringWallConfig, SpringWallRobot};

const MS: u64 = 1_000_000;

fn wall(k_wall: f64) -> SpringWallConfig {
    SpringWallConfig {
        wall_stiffness_n_per_m: k_wall,
        ..SpringWallConfig::default()
    }
}

/// Targets `depth` below the wall from the start 20 mm above it and reads the normal
/// force at every millisecond (the session's 1 kHz) for `ms` ms.
fn press(cfg: &SpringWallConfig, depth: f64, ms: u64) -> Vec<f64> {
    let mut r = SpringWallRobot::new(cfg.clone());
    r.read_tool(0).unwrap();
    let mut target = Iso::identity();
    target.position = Vector3::from(cfg.wall_point) - Vector3::new(0.0, 0.0, depth);
    r.command_tool(target, 0).unwrap();
    (1..=ms)
        .map(|k| {
            let f = r.read_wrench(k * MS).unwrap().base().unwrap().force;
            assert!(f.iter().all(|c| c.is_finite()), "force {f:?} at {k} ms");
            f.z
        })
        .collect()
}

/// Servo and wall in series: `F = K k_w / (K + k_w) × depth`.
fn series(cfg: &SpringWallConfig, depth: f64) -> f64 {
    let (k, kw) = (cfg.servo_stiffness_n_per_m, cfg.wall_stiffness_n_per_m);
    k * kw / (k + kw) * depth
}

#[test]
fn a_static_press_into_a_10000_n_per_m_wall_settles_at_the_series_force() {
    let cfg = wall(10_000.0);
    let f = press(&cfg, 0.01, 2000);
    let expect = series(&cfg, 0.01);
    assert!((expect - 28.571).abs() < 1e-3);
    let end = *f.last().unwrap();
    assert!(
        (end - expect).abs() < 1e-3 * expect,
        "{end} N, expected {expect} N"
    );
}

#[test]
fn stiff_walls_at_1_khz_settle_without_growing_oscillation() {
    for (k_wall, k_servo) in [
        (2000.0, 4000.0),
        (5000.0, 4000.0),
        (10_000.0, 4000.0),
        (10_000.0, 20_000.0),
    ] {
        let cfg = SpringWallConfig {
            servo_stiffness_n_per_m: k_servo,
            ..wall(k_wall)
        };
        if k_servo == 4000.0 {
            let h = substep_ns(&cfg);
            assert_eq!(h, 250_000, "no sub-step needed at {k_wall} N/m");
        }
        let f = press(&cfg, 0.005, 3000);
        let expect = series(&cfg, 0.005);
        let swing = |from: usize, to: usize| {
            f[from..to]
                .iter()
                .map(|v| (v - expect).abs())
                .fold(0.0, f64::max)
        };
        // The impact rings down: each later second is quieter, the last is at rest.
        let (a, b, c) = (swing(200, 1000), swing(1000, 2000), swing(2000, 3000));
        assert!(b <= a && c <= b, "{k_wall}/{k_servo}: swings {a} {b} {c}");
        assert!(c < 1e-4 * expect, "{k_wall}/{k_servo}: still {c} N off");
        assert!(f.iter().all(|v| *v < 10.0 * expect), "{k_wall}: {f:?}");
    }
}

#[test]
fn a_wall_too_stiff_for_the_base_step_is_sub_stepped_and_stays_exact() {
    let cfg = wall(2.0e6);
    let h = substep_ns(&cfg);
    // √(2.004e6 / 2) ≈ 1001 rad/s: 0.05 / 1001 s → 31.25 µs.
    assert_eq!(h, 31_250);
    let f = press(&cfg, 0.002, 1500);
    let expect = series(&cfg, 0.002);
    let end = *f.last().unwrap();
    assert!(
        (end - expect).abs() < 1e-3 * expect,
        "{end} N vs {expect} N"
    );
}
