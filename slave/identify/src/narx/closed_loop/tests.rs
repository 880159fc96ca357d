use super::*;
use crate::lm;
use crate::mlp::{Shape, SplitMix64};
use crate::narx::open_loop::{initial_network, regressors};
use crate::narx::{regressor_len, Cycle};

/// A cycle of `n` samples of a second-order system driven by two random sines.
fn cycle(n: usize, rng: &mut SplitMix64) -> Cycle {
    let (w, p) = (0.05 + 0.1 * rng.uniform(), 6.0 * rng.uniform());
    let (mut c, mut y) = (
        Cycle {
            inputs: vec![],
            outputs: vec![],
        },
        [0.0, 0.0],
    );
    for k in 0..n {
        let t = k as f64;
        let u = [
            (w * t + p).sin(),
            (0.3 * w * t).cos(),
            0.1,
            t / n as f64,
            0.0,
        ];
        let next = 1.2 * y[0] - 0.4 * y[1] + 0.3 * (2.0 * u[0]).tanh() + 0.1 * u[1];
        y = [next, y[0]];
        c.inputs.push(u);
        c.outputs.push(next);
    }
    c
}

/// A random network for `cycles` (normalised on them), delays 2, 4 hidden units.
fn network(cycles: &[&Cycle]) -> Mlp {
    let (x, y) = regressors(cycles, 2);
    let shape = Shape {
        inputs: regressor_len(2),
        hidden: 4,
        outputs: 1,
    };
    initial_network(shape, &x, &y, 7)
}

#[test]
fn the_recurrent_jacobian_is_the_derivative_of_the_simulation() {
    let mut rng = SplitMix64::new(3);
    let (a, b) = (cycle(60, &mut rng), cycle(45, &mut rng));
    let net = network(&[&a, &b]);
    let problem = ClosedLoop::new(&net, &[&a, &b], 2, 0.0);
    assert_eq!((problem.n_blocks(), problem.block_rows()), (2, 58));
    let n = problem.n_params();
    let mut p = net.params();
    let (mut r, mut jac) = (vec![0.0; 58], vec![0.0; 58 * n]);
    assert!(problem.residuals_and_jacobian(&p, 1, &mut r, &mut jac));
    // Block 1 is the 45-sample cycle: 43 estimates, then zero rows.
    assert!(r[43..].iter().chain(&jac[43 * n..]).all(|&v| v == 0.0));
    let (mut plus, mut minus) = (vec![0.0; 58], vec![0.0; 58]);
    let mut worst: f64 = 0.0;
    for j in 0..n {
        let h = 1e-6;
        let pj = p[j];
        p[j] = pj + h;
        problem.residuals(&p, 1, &mut plus);
        p[j] = pj - h;
        problem.residuals(&p, 1, &mut minus);
        p[j] = pj;
        for row in 0..43 {
            let fd = (plus[row] - minus[row]) / (2.0 * h);
            let an = jac[row * n + j];
            worst = worst.max((fd - an).abs() / (1.0 + an.abs()));
        }
    }
    assert!(worst < 1e-6, "largest relative difference {worst}");
    // Without the Jacobian, the same residuals.
    let mut r0 = vec![0.0; 58];
    problem.residuals(&p, 1, &mut r0);
    assert_eq!(r0, r);
}

#[test]
fn the_residuals_are_the_normalised_simulation_error() {
    let mut rng = SplitMix64::new(5);
    let c = cycle(30, &mut rng);
    let net = network(&[&c]);
    let problem = ClosedLoop::new(&net, &[&c], 2, 0.0);
    let mut r = vec![0.0; 28];
    problem.residuals(&net.params(), 0, &mut r);
    // Simulated by hand with the network's own forward pass.
    let mut y = c.outputs[..2].to_vec();
    for t in 2..30 {
        let mut x: Vec<f64> = (0..3).flat_map(|k| c.inputs[t - k]).collect();
        x.extend([y[t - 1], y[t - 2]]);
        let (mut z, mut o) = (vec![0.0; 17], [0.0]);
        net.input.apply(&x, &mut z);
        net.weights().eval(&z, &mut o);
        net.output.invert(&mut o);
        y.push(o[0]);
        let want = (o[0] - c.outputs[t]) / net.output.std[0];
        assert!(
            (r[t - 2] - want).abs() < 1e-12,
            "t {t}: {} vs {want}",
            r[t - 2]
        );
    }
}

#[test]
fn weight_decay_adds_ridge_rows() {
    let mut rng = SplitMix64::new(9);
    let c = cycle(20, &mut rng);
    let net = network(&[&c]);
    let lambda = 0.04;
    let problem = ClosedLoop::new(&net, &[&c], 2, lambda);
    let n = problem.n_params();
    // 18 rows per block: the n weights take ⌈n / 18⌉ blocks after the cycle's.
    assert_eq!(problem.n_blocks(), 1 + n.div_ceil(18));
    let p: Vec<f64> = (0..n).map(|i| i as f64 - 3.0).collect();
    let with = lm::cost(&problem, &p);
    let without = lm::cost(&ClosedLoop::new(&net, &[&c], 2, 0.0), &p);
    let ridge = 0.5 * lambda * p.iter().map(|v| v * v).sum::<f64>();
    assert!(
        (with - without - ridge).abs() < 1e-9 * with,
        "{with} {without} {ridge}"
    );
    let (mut r, mut jac) = (vec![0.0; 18], vec![0.0; 18 * n]);
    problem.residuals_and_jacobian(&p, 2, &mut r, &mut jac);
    assert!((r[0] - 0.2 * p[18]).abs() < 1e-12);
    assert!((jac[18] - 0.2).abs() < 1e-12 && jac[..18].iter().all(|&v| v == 0.0));
}
