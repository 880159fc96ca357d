//! `static-poses`: seed 001 §V-A. The MC²E robot is placed at 37 positions covering the
//! workspace with the instrument at its reference insertion (`d4 = d4₀ = 0`), and the wrench
//! is recorded while it stays still and touches nothing; then at 23 other positions with
//! `d4` varying, for validation. Each row is one pose: the mean of 200 readings at 1 kHz.
//!
//! The hardware follows the paper's reported values (§V-A): m = 0.373 kg, ᵗd_{G0S} =
//! (−1.44, 4.42, 42.2) mm, offsets (0.64, 2.8, 1.28) N and (−111, 24.1, 4.1) mN·m, and a
//! gravity field tilted by 3° from the vertical (the angle the paper observed between the
//! estimated and the theoretical gravity). The instrument part that translates is 0.1 kg
//! (the paper gives no value). The sensor is an ATI Nano43 (§IV). Its frame is the
//! instrument frame (seed 001's model has no mounting misalignment), and the disturbance
//! eq. 15 does not model is kept small (0.03 N, 0.5 mN·m), and so is the offset drift of
//! the temperature-compensated Nano43 (0.02 N, 0.5 mN·m), consistent with the paper's
//! residuals below 0.2 N and 8 mN·m.
//!
//! Frames and signs: the sensor frame's z axis runs along the instrument towards its tip
//! (−z3 of Table III, whose tip is at −d4·z3), so a larger `insertion_m` moves the
//! instrument's mass towards the patient. The wrench is the one the tool exerts on the
//! sensor (a static tool reads `+m·g` in the sensor frame, seed 000's convention); seed 001
//! eqs. 14–16 write the opposite sign, so its eqs. 17–21 applied literally find `−g`.
//! `--part train` writes the identification poses, `--part test` the validation poses.

use std::f64::consts::PI;

use nalgebra::{UnitQuaternion, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::Serialize;
use teleop_kinematics::Mc2e;
use teleop_plants::sensor::{
    DisturbanceParams, DriftParams, ForceTorqueSensor, FtSensorConfig, InstrumentParams,
    ReadingInputs, SensorParams, ToolParams,
};
use teleop_shared::hw::SensorWrench;

use super::free_motion::part_seed;
use super::{params_err, truth_json, DatasetError, Options, Part, Table};

/// Readings averaged per pose.
pub const READINGS_PER_POSE: usize = 200;
/// Time between poses (s): the paper's 37 poses took about 3 minutes.
pub const POSE_INTERVAL_S: f64 = 5.0;

/// Columns.
pub const COLUMNS: &[(&str, &str)] = &[
    ("pose", "pose number, from 0"),
    (
        "validation",
        "0: identification pose (insertion fixed), 1: validation pose",
    ),
    ("theta1_rad", "MC²E joint Θ1 (rad)"),
    ("theta2_rad", "MC²E joint Θ2 (rad)"),
    ("insertion_m", "instrument translation d4 − d4₀ (m)"),
    (
        "qw",
        "sensor frame (z along the instrument, to the tip) in the robot base frame, w",
    ),
    ("qx", "quaternion x"),
    ("qy", "quaternion y"),
    ("qz", "quaternion z"),
    (
        "fx",
        "mean raw force of the tool on the sensor, x, sensor frame (N)",
    ),
    ("fy", "(N)"),
    ("fz", "(N)"),
    ("tx", "mean raw sensor torque x, sensor frame (N·m)"),
    ("ty", "(N·m)"),
    ("tz", "(N·m)"),
];

#[derive(Serialize)]
struct Truth {
    sensor: FtSensorConfig,
    robot: Mc2e,
    readings_per_pose: usize,
}

fn hardware(opts: &Options) -> FtSensorConfig {
    let tilt = 3f64.to_radians();
    FtSensorConfig {
        tool: ToolParams {
            mass_kg: 0.373,
            com_m: [0.00144, -0.00442, -0.0422],
            installation_deviation_rad: 0.0,
            instrument: Some(InstrumentParams { mass_kg: 0.1 }),
            ..ToolParams::default()
        },
        sensor: SensorParams {
            misalignment_rpy_rad: [0.0; 3],
            force_offset_n: [0.64, 2.8, 1.28],
            torque_offset_nm: [-0.111, 0.0241, 0.0041],
            disturbance: DisturbanceParams {
                force_amplitude_n: 0.03,
                torque_amplitude_nm: 0.0005,
                ..DisturbanceParams::default()
            },
            drift: DriftParams {
                force_std_n: 0.02,
                torque_std_nm: 0.0005,
                ..DriftParams::default()
            },
            ..SensorParams::default()
        },
        gravity_m_s2: [0.0, -9.81 * tilt.sin(), -9.81 * tilt.cos()],
        seed: part_seed(opts.seed, Part::Train, 31),
    }
}

/// The 60 poses: Θ1 in ±80°, Θ2 in 15°…120° (away from the Θ2 = 0 singularity), the first
/// 37 at d4 = 0, the others with d4 in 0…80 mm.
fn poses(rng: &mut ChaCha8Rng, n_ident: usize, n_valid: usize) -> Vec<(bool, [f64; 4])> {
    (0..n_ident + n_valid)
        .map(|i| {
            let valid = i >= n_ident;
            let t1 = rng.gen_range(-80f64..80.0).to_radians();
            let t2 = rng.gen_range(15f64..120.0).to_radians();
            let d4 = if valid { rng.gen_range(0.0..0.08) } else { 0.0 };
            (valid, [t1, t2, 0.0, d4])
        })
        .collect()
}

fn mean_reading(sensor: &mut ForceTorqueSensor, inputs: &ReadingInputs, t0: f64) -> SensorWrench {
    let (mut f, mut tq) = (Vector3::zeros(), Vector3::zeros());
    for k in 0..READINGS_PER_POSE {
        let w = sensor.read(inputs, ((t0 + k as f64 * 1e-3) * 1e9).round() as u64);
        f += w.force;
        tq += w.torque;
    }
    let n = READINGS_PER_POSE as f64;
    SensorWrench::new(f / n, tq / n)
}

/// Generates the poses: `--part train` writes the `n` identification poses (37 by
/// default), `--part test` the `n` validation poses (23) that follow them in time, on the
/// same hardware.
pub fn generate(opts: &Options, n: usize) -> Result<(Table, serde_json::Value), DatasetError> {
    let (n_ident, n_valid) = match opts.part {
        Part::Train => (n, 23),
        Part::Test => (37, n),
    };
    let cfg = hardware(opts);
    let robot = Mc2e::default();
    let mut sensor = ForceTorqueSensor::new(cfg.clone()).map_err(params_err)?;
    let mut rng = ChaCha8Rng::seed_from_u64(part_seed(opts.seed, Part::Train, 32));
    let mut table = Table::new(COLUMNS);
    let sensor_in_instrument = UnitQuaternion::from_axis_angle(&Vector3::x_axis(), PI);
    for (i, (valid, q)) in poses(&mut rng, n_ident, n_valid).into_iter().enumerate() {
        let rot = robot.forward(&q).rotation * sensor_in_instrument;
        let inputs = ReadingInputs {
            instrument_translation_m: q[3],
            ..ReadingInputs::at_rest(rot)
        };
        let w = mean_reading(&mut sensor, &inputs, i as f64 * POSE_INTERVAL_S);
        if valid != (opts.part == Part::Test) {
            continue; // the other part's pose: read (time goes on), not written
        }
        let qq = rot.quaternion();
        table.push(vec![
            i as f64,
            valid as u8 as f64,
            q[0],
            q[1],
            q[3],
            qq.w,
            qq.i,
            qq.j,
            qq.k,
            w.force.x,
            w.force.y,
            w.force.z,
            w.torque.x,
            w.torque.y,
            w.torque.z,
        ]);
    }
    let truth = Truth {
        sensor: cfg,
        robot,
        readings_per_pose: READINGS_PER_POSE,
    };
    Ok((table, truth_json(&truth)?))
}
