//! Inference cost per sample of every identification model of `teleop_identify`:
//! the eq. 4 curve fit (`cf`), the eq. 6 network (`ann`), seed 001's least squares (`ls`),
//! seed 003's inertial baseline (`inertial`) and 6D network (`dnn`, 8-8-8), and seed 002's
//! NARX model run closed loop over one insertion cycle (`narx`, reported per sample).
//!
//! Each model is fitted once, at the start, on small synthetic data drawn from a seeded
//! generator (the simulator's data sets live in `teleop-sim`, which depends on this crate),
//! so that its weights are those of a real fit; inference cost does not depend on the
//! values anyway. Run with `cargo bench -p teleop-slave --bench inference`.

use std::f64::consts::PI;
use std::hint::black_box;
use std::time::{Duration, Instant};

use criterion::{Criterion, Throughput};
use nalgebra::{UnitQuaternion, Vector3};
use teleop_identify::ann::{self, AnnModel};
use teleop_identify::cf::{self, CfOptions, Eq4Params};
use teleop_identify::dnn::{self, DnnConfig, DnnModel};
use teleop_identify::inertial::{self, InertialConfig, InertialModel, MotionSample, MotionState};
use teleop_identify::ls::{self, LsConfig, LsModel, StaticSample};
use teleop_identify::mlp::SplitMix64;
use teleop_identify::narx::{self, Cycle, NarxConfig, NarxModel};

/// Gravity in the base frame (m/s²).
const GRAVITY: [f64; 3] = [0.0, 0.0, -9.81];

/// Uniform in [−s, s)³.
fn vec3(rng: &mut SplitMix64, s: f64) -> Vector3<f64> {
    Vector3::new(rng.uniform_pm1(), rng.uniform_pm1(), rng.uniform_pm1()) * s
}

/// A tool about straight down, tilted up to `tilt` rad and turned about the vertical.
fn hanging(rng: &mut SplitMix64, tilt: f64) -> UnitQuaternion<f64> {
    let (r, p, y) = (
        tilt * rng.uniform_pm1(),
        tilt * rng.uniform_pm1(),
        PI * rng.uniform_pm1(),
    );
    UnitQuaternion::from_euler_angles(PI + r, p, y)
}

/// `qw, qx, qy, qz` of a quaternion.
fn row(q: &UnitQuaternion<f64>) -> [f64; 4] {
    [q.w, q.i, q.j, q.k]
}

/// Orientations and eq. 4 forces (seed 000 eq. 8's tool) with 0.05 N of noise.
fn free_motion(n: usize, rng: &mut SplitMix64) -> (Vec<[f64; 4]>, Vec<[f64; 3]>) {
    let truth = Eq4Params {
        mass_kg: 0.3434,
        deviation_rad: 1.401,
        offsets_n: [0.6, 1.1, 2.0],
    };
    let g = Vector3::from(GRAVITY);
    let (mut q, mut f) = (Vec::with_capacity(n), Vec::with_capacity(n));
    for _ in 0..n {
        let o = hanging(rng, 1.0);
        let clean = cf::force(&truth, g.norm(), &cf::angles(&o, &g));
        q.push(row(&o));
        f.push(std::array::from_fn(|k| clean[k] + 0.05 * rng.uniform_pm1()));
    }
    (q, f)
}

/// Seed 001's tool (0.373 kg) and offsets in still poses, with a little noise.
fn static_poses(n: usize, rng: &mut SplitMix64) -> Vec<StaticSample> {
    let w = Vector3::from(GRAVITY) * 0.373;
    let com = Vector3::new(0.00144, -0.00442, -0.0422);
    let (f_off, t_off) = (
        Vector3::new(0.64, 2.8, 1.28),
        Vector3::new(-0.111, 0.0241, 0.0041),
    );
    (0..n)
        .map(|_| {
            let orientation = hanging(rng, 1.2);
            let f_g = orientation.inverse_transform_vector(&w);
            StaticSample {
                orientation,
                insertion_m: 0.0,
                force: f_off + f_g + vec3(rng, 0.02),
                torque: t_off + com.cross(&f_g) + vec3(rng, 0.001),
            }
        })
        .collect()
}

/// A tool's inertial parameters and sensor offsets, to draw motion data from.
fn inertial_truth() -> InertialModel {
    InertialModel {
        mass_kg: 0.4,
        first_moment_kg_m: Vector3::new(0.0008, -0.0004, 0.008),
        inertia_origin_kg_m2: [4e-4, 4e-4, 1e-4, 1e-6, -2e-6, 3e-6],
        force_offset_n: Vector3::new(0.5, -0.2, 0.1),
        torque_offset_nm: Vector3::new(0.01, -0.02, 0.005),
        gravity_base_m_s2: Vector3::from(GRAVITY),
        singular_values: Vec::new(),
    }
}

/// A random motion state, the tool within 1 rad of upright.
fn motion_state(rng: &mut SplitMix64) -> MotionState {
    MotionState {
        orientation: UnitQuaternion::from_scaled_axis(vec3(rng, 0.6)),
        angular_velocity: vec3(rng, 1.0),
        angular_acceleration: vec3(rng, 2.0),
        linear_acceleration: vec3(rng, 2.0),
    }
}

/// Motion samples whose wrench is the inertial model's plus noise.
fn dynamic_motion(n: usize, rng: &mut SplitMix64) -> Vec<MotionSample> {
    let truth = inertial_truth();
    (0..n)
        .map(|_| {
            let state = motion_state(rng);
            let w = truth.predict(&state);
            MotionSample {
                state,
                force: w.force + vec3(rng, 0.02),
                torque: w.torque + vec3(rng, 0.001),
            }
        })
        .collect()
}

/// Needle-insertion-like cycles: the motor angle ramps, the proximal force follows the
/// interaction force `F_r` (a first-order lag of a depth-dependent stiffness) plus friction.
fn needle_cycles(cycles: usize, len: usize, rng: &mut SplitMix64) -> Vec<Cycle> {
    let (mut u, mut y, mut id) = (Vec::new(), Vec::new(), Vec::new());
    for c in 0..cycles {
        let (rate, mut fr) = (0.5 + 0.5 * rng.uniform(), 0.0);
        for t in 0..len {
            let theta = rate * t as f64 / len as f64 * 2.0 * PI;
            let theta_dot = rate * 2.0 * PI;
            fr = 0.9 * fr + 0.1 * (1.5 * theta.sin().abs() + 0.2 * theta);
            let friction = 0.3 * (theta_dot * 0.5).tanh();
            let fz = fr + friction + 0.02 * rng.uniform_pm1();
            u.push([0.05 * theta.cos(), 0.05 * theta.sin(), fz, theta, theta_dot]);
            y.push(fr);
            id.push(c as f64);
        }
    }
    narx::split_cycles(&u, &y, &id)
}

/// Every model, fitted once.
struct Models {
    cf: Eq4Params,
    ann: AnnModel,
    ls: LsModel,
    inertial: InertialModel,
    dnn: DnnModel,
    narx: NarxModel,
}

/// Runs `f` and prints how long it took (the fits are not what is measured).
fn timed<T>(what: &str, f: impl FnOnce() -> T) -> T {
    let t0 = Instant::now();
    let out = f();
    eprintln!("fitted {what} in {:.2?}", t0.elapsed());
    out
}

/// Fits every model on its synthetic data set.
fn fit_all(rng: &mut SplitMix64) -> Models {
    let (q, f) = free_motion(300, rng);
    let (poses, motion) = (static_poses(30, rng), dynamic_motion(600, rng));
    let cycles = needle_cycles(6, 100, rng);
    Models {
        cf: timed("cf", || {
            cf::fit(&q, &f, &CfOptions::default()).unwrap().params
        }),
        ann: timed("ann", || ann::fit(&q, &f, 20, 1, 150).unwrap()),
        ls: timed("ls", || ls::identify(&poses, &LsConfig::default()).unwrap()),
        inertial: timed("inertial", || {
            inertial::identify(&motion, &InertialConfig::default()).unwrap()
        }),
        dnn: timed("dnn", || dnn::fit(&motion, &DnnConfig::default()).unwrap()),
        narx: timed("narx", || {
            narx::fit(&cycles, &NarxConfig::default()).unwrap()
        }),
    }
}

/// One benchmark per model, each call one sample (NARX: one cycle, per sample).
fn inference(c: &mut Criterion) {
    let mut rng = SplitMix64::new(2024);
    let m = fit_all(&mut rng);
    let (q, state) = (hanging(&mut rng, 1.0), motion_state(&mut rng));
    let g = Vector3::from(GRAVITY);
    let mut group = c.benchmark_group("inference");
    group.bench_function("cf", |b| {
        b.iter(|| {
            let a = cf::angles(black_box(&q), &g);
            cf::force(black_box(&m.cf), g.norm(), &a)
        })
    });
    group.bench_function("ann", |b| b.iter(|| m.ann.predict_one(black_box(&q))));
    group.bench_function("ls", |b| b.iter(|| m.ls.predict(black_box(&q), 0.0)));
    group.bench_function("inertial", |b| {
        b.iter(|| m.inertial.predict(black_box(&state)))
    });
    group.bench_function("dnn", |b| b.iter(|| m.dnn.predict(black_box(&state))));
    let cycle = &needle_cycles(1, 1000, &mut rng)[0];
    group.throughput(Throughput::Elements(cycle.len() as u64));
    group.bench_function("narx", |b| {
        b.iter(|| m.narx.predict_closed_loop(black_box(cycle)).unwrap())
    });
    group.finish();
}

/// Short runs: the whole bench takes about a minute.
fn config() -> Criterion {
    Criterion::default()
        .sample_size(20)
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(2))
}

/// What `criterion_group!`/`criterion_main!` expand to, without their undocumented public
/// function (the workspace warns on missing docs).
fn main() {
    let mut c = config().configure_from_args();
    inference(&mut c);
    c.final_summary();
}
