//! Seed 001's two-step least squares (`identify::ls`) and seed 003's model-based inertial
//! baseline (`identify::inertial`) on the simulator's data sets, read back from the CSV the
//! way the offline tools read it, and scored against the true parameters in the JSON.

use std::path::Path;

use nalgebra::{Quaternion, UnitQuaternion, Vector3};
use teleop_identify::inertial::{self, InertialConfig, MotionSample};
use teleop_identify::ls::{self, LsConfig, StaticSample};
use teleop_sim::dataset::{self, Kind, Options, Part};
use teleop_slave::offline::data::DataTable;
use teleop_slave::offline::samples;
use teleop_tests::scratch;

/// Writes a data set and returns its table and the `truth` object of its JSON.
fn generate(kind: Kind, opts: Options, path: &Path) -> (DataTable, serde_json::Value) {
    dataset::generate(kind, &opts, path).unwrap();
    let text = std::fs::read_to_string(path.with_extension("json")).unwrap();
    let json: serde_json::Value = serde_json::from_str(&text).unwrap();
    (DataTable::load(path).unwrap(), json["truth"].clone())
}

fn vec3(v: &serde_json::Value) -> Vector3<f64> {
    Vector3::new(
        v[0].as_f64().unwrap(),
        v[1].as_f64().unwrap(),
        v[2].as_f64().unwrap(),
    )
}

fn quat(w: f64, x: f64, y: f64, z: f64) -> UnitQuaternion<f64> {
    UnitQuaternion::from_quaternion(Quaternion::new(w, x, y, z))
}

/// The rows of a `static-poses` CSV (the quaternion is already the sensor frame's).
fn static_samples(t: &DataTable) -> Vec<StaticSample> {
    samples::static_samples(t, None).unwrap()
}

/// The rows of a `dynamic-motion` CSV; `q_fs` turns the flange orientation into the sensor's.
fn motion_samples(t: &DataTable, q_fs: &UnitQuaternion<f64>) -> Vec<MotionSample> {
    samples::motion_samples(t, Some(q_fs)).unwrap()
}

/// Seed 003 Table I statistics of Euclidean errors: (mean, standard deviation, max).
fn stats(e: &[f64]) -> (f64, f64, f64) {
    let n = e.len() as f64;
    let mean = e.iter().sum::<f64>() / n;
    let var = e.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n;
    (mean, var.sqrt(), e.iter().copied().fold(0.0, f64::max))
}

#[test]
fn seed001_least_squares_meets_the_papers_figures_on_static_poses() {
    let dir = scratch("identify-ls");
    for seed in [1, 2, 3] {
        let opts = |part| Options {
            seed,
            samples: None,
            part,
        };
        let (train, truth) = generate(Kind::StaticPoses, opts(Part::Train), &dir.join("train.csv"));
        let (test, _) = generate(Kind::StaticPoses, opts(Part::Test), &dir.join("test.csv"));
        let (ident, valid) = (static_samples(&train), static_samples(&test));
        assert_eq!((ident.len(), valid.len()), (37, 23));
        let tool = &truth["sensor"]["tool"];
        let cfg = LsConfig {
            instrument_mass_kg: tool["instrument"]["mass_kg"].as_f64().unwrap(), // known, eq. 22
            ..LsConfig::default()
        };
        let model = ls::identify(&ident, &cfg).unwrap();
        let m = tool["mass_kg"].as_f64().unwrap();
        let mass_err = (model.mass_kg - m) / m;
        let com_err = (model.com_m - vec3(&tool["com_m"])).norm();
        let g = vec3(&truth["sensor"]["gravity_m_s2"]);
        let g_err = model.gravity_base_m_s2().angle(&g).to_degrees();
        let res: Vec<_> = valid.iter().map(|s| model.compensate(s)).collect();
        let f_max = res.iter().map(|w| w.force.norm()).fold(0.0, f64::max);
        let t_max = res.iter().map(|w| w.torque.norm()).fold(0.0, f64::max);
        let f_axis = res.iter().map(|w| w.force.amax()).fold(0.0, f64::max);
        let t_axis = res.iter().map(|w| w.torque.amax()).fold(0.0, f64::max);
        println!(
            "seed {seed}: m̂ = {:.4} kg (error {:+.3} %), COM error {:.3} mm, d_G0S = {:.2?} mm, \
             ⁰g = {:.3?} ({g_err:.3}° from the truth), f_off = {:.3?} N, t_off = {:.2?} mN·m; \
             23 validation poses: max |e_f| {f_max:.4} N (axis {f_axis:.4}), max |e_t| {:.3} mN·m (axis {:.3})",
            model.mass_kg,
            100.0 * mass_err,
            1e3 * com_err,
            (model.d_gs_at(0.0) * 1e3).as_slice(),
            model.gravity_base_m_s2().as_slice(),
            model.force_offset_n.as_slice(),
            (model.torque_offset_nm * 1e3).as_slice(),
            1e3 * t_max,
            1e3 * t_axis,
        );
        assert!(mass_err.abs() < 0.01, "mass error {mass_err}");
        assert!(com_err < 1e-3, "COM error {com_err} m");
        assert!(
            f_max < 0.2 && t_max < 0.008,
            "residuals {f_max} N, {t_max} N·m"
        );
        // Without the instrument correction (eqs. 22–25) the varying insertion shows.
        let fixed = ls::LsModel {
            instrument_mass_kg: 0.0,
            ..model.clone()
        };
        let t_fixed = valid
            .iter()
            .map(|s| fixed.compensate(s).torque.norm())
            .fold(0.0, f64::max);
        println!("  without eq. 25: max |e_t| {:.3} mN·m", 1e3 * t_fixed);
        assert!(t_fixed > 2.0 * t_max);
    }
}

#[test]
fn seed003_inertial_baseline_finds_the_mass_and_beats_a_static_model_in_motion() {
    let dir = scratch("identify-inertial");
    let opts = |samples, part| Options {
        seed: 7,
        samples,
        part,
    };
    let (train, truth) = generate(
        Kind::DynamicMotion,
        opts(Some(5000), Part::Train),
        &dir.join("train.csv"),
    );
    let (test, _) = generate(
        Kind::DynamicMotion,
        opts(None, Part::Test),
        &dir.join("test.csv"),
    );
    let s = &truth["sensor_in_flange"];
    let q_fs = quat(
        s[0].as_f64().unwrap(),
        s[1].as_f64().unwrap(),
        s[2].as_f64().unwrap(),
        s[3].as_f64().unwrap(),
    );
    let (fit, check) = (motion_samples(&train, &q_fs), motion_samples(&test, &q_fs));
    let cfg = InertialConfig {
        gravity_base_m_s2: vec3(&truth["sensor"]["gravity_m_s2"]),
        ..InertialConfig::default()
    };
    let model = inertial::identify(&fit, &cfg).unwrap();
    // The static model: seed 001's gravity + offsets, fitted to the same samples.
    let as_static = |m: &MotionSample| StaticSample {
        orientation: m.state.orientation,
        insertion_m: 0.0,
        force: m.force,
        torque: m.torque,
    };
    let still: Vec<_> = fit.iter().map(as_static).collect();
    let static_model = ls::identify(&still, &LsConfig::default()).unwrap();
    let tool = &truth["sensor"]["tool"];
    let m = tool["mass_kg"].as_f64().unwrap();
    let mass_err = (model.mass_kg - m) / m;
    let com_err = (model.com_m() - vec3(&tool["com_m"])).norm();
    println!(
        "inertial: m̂ = {:.4} kg (error {:+.2} %), COM error {:.2} mm, static LS m̂ = {:.4} kg; {} train, {} test samples",
        model.mass_kg,
        100.0 * mass_err,
        1e3 * com_err,
        static_model.mass_kg,
        fit.len(),
        check.len()
    );
    let mut table = Vec::new();
    for (name, predict) in [
        (
            "inertial (seed 003 baseline)",
            &(|s: &MotionSample| model.predict(&s.state)) as &dyn Fn(&MotionSample) -> _,
        ),
        ("static gravity + offsets", &|s: &MotionSample| {
            static_model.predict(&s.state.orientation, 0.0)
        }),
    ] {
        let (ef, et): (Vec<f64>, Vec<f64>) = check
            .iter()
            .map(|s| {
                let p = predict(s);
                ((s.force - p.force).norm(), (s.torque - p.torque).norm())
            })
            .unzip();
        let (f, t) = (stats(&ef), stats(&et));
        println!(
            "  {name:<30} ΔF mean {:.4} std {:.4} max {:.4} N | Δτ mean {:.4} std {:.4} max {:.4} N·m",
            f.0, f.1, f.2, t.0, t.1, t.2
        );
        table.push(f.0);
    }
    assert!(mass_err.abs() < 0.03, "mass error {mass_err}");
    assert!(
        table[0] < 0.8 * table[1],
        "inertial {} N vs static {} N",
        table[0],
        table[1]
    );
}
