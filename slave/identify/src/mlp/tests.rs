use super::*;

fn shape() -> Shape {
    Shape {
        inputs: 3,
        hidden: 5,
        outputs: 2,
    }
}

fn net(seed: u64) -> Mlp {
    let input = Normaliser::from_rows(&[[0.0, 1.0, 2.0], [2.0, 3.0, 6.0]], 3);
    let output = Normaliser::from_rows(&[[1.0, -1.0], [3.0, 5.0]], 2);
    Mlp::new(shape(), input, output, seed)
}

#[test]
fn parameter_count_and_round_trip() {
    let s = shape();
    assert_eq!(s.n_params(), 5 * 4 + 2 * 6);
    let mut m = net(1);
    let p = m.params();
    assert_eq!(p.len(), s.n_params());
    let w = s.weights(&p);
    assert_eq!(w.w1.clone_owned(), m.w1);
    assert_eq!(w.w2.clone_owned(), m.w2);
    let q: Vec<f64> = p.iter().map(|x| x * 2.0).collect();
    m.set_params(&q);
    assert_eq!(m.params(), q);
}

#[test]
fn forward_matches_the_formula() {
    let m = net(7);
    let x = [0.5, 2.5, 3.0];
    let z: Vec<f64> = (0..3)
        .map(|i| (x[i] - m.input.mean[i]) / m.input.std[i])
        .collect();
    let h = (&m.w1 * DVector::from_vec(z) + &m.b1).map(f64::tanh);
    let yn = &m.w2 * h + &m.b2;
    let y = m.forward(&x);
    for o in 0..2 {
        let expected = m.output.mean[o] + m.output.std[o] * yn[o];
        assert!(
            (y[o] - expected).abs() < 1e-12,
            "{o}: {} vs {expected}",
            y[o]
        );
    }
}

#[test]
fn analytic_jacobian_equals_central_differences() {
    let s = shape();
    let p = net(3).params();
    let z = [0.3, -1.2, 0.8];
    let n = s.n_params();
    let (mut y, mut jac) = (vec![0.0; 2], vec![0.0; 2 * n]);
    s.weights(&p).jacobian(&z, &mut y, &mut jac);
    let mut y0 = vec![0.0; 2];
    s.weights(&p).eval(&z, &mut y0);
    assert_eq!(y, y0);
    let h = 1e-6;
    for k in 0..n {
        let (mut pp, mut pm) = (p.clone(), p.clone());
        pp[k] += h;
        pm[k] -= h;
        let (mut yp, mut ym) = (vec![0.0; 2], vec![0.0; 2]);
        s.weights(&pp).eval(&z, &mut yp);
        s.weights(&pm).eval(&z, &mut ym);
        for o in 0..2 {
            let fd = (yp[o] - ym[o]) / (2.0 * h);
            let an = jac[o * n + k];
            assert!((fd - an).abs() < 1e-8, "param {k} output {o}: {an} vs {fd}");
        }
    }
}

#[test]
fn json_round_trip_gives_identical_predictions() {
    let m = net(11);
    let text = serde_json::to_string(&m).unwrap();
    let back: Mlp = serde_json::from_str(&text).unwrap();
    assert_eq!(back.shape(), m.shape());
    // serde_json without its `float_roundtrip` feature may parse a number 1 ulp off.
    for (a, b) in back.params().iter().zip(m.params()) {
        assert!((a - b).abs() <= 2.0 * f64::EPSILON * b.abs(), "{a} vs {b}");
    }
    for x in [[0.0, 0.0, 0.0], [1.5, -2.0, 9.0]] {
        for (a, b) in back.forward(&x).iter().zip(m.forward(&x)) {
            assert!((a - b).abs() <= 1e-12 * b.abs().max(1.0), "{a} vs {b}");
        }
    }
}

#[test]
fn initialisation_is_deterministic_in_the_seed() {
    assert_eq!(net(5).params(), net(5).params());
    assert_ne!(net(5).params(), net(6).params());
    let mut r = SplitMix64::new(0);
    let u: Vec<f64> = (0..1000).map(|_| r.uniform()).collect();
    assert!(u.iter().all(|x| (0.0..1.0).contains(x)));
    let mean = u.iter().sum::<f64>() / 1000.0;
    assert!((mean - 0.5).abs() < 0.05, "{mean}");
}

#[test]
fn normaliser_gives_zero_mean_unit_spread_and_inverts() {
    let rows = [[1.0, 5.0], [3.0, 5.0], [5.0, 5.0]];
    let n = Normaliser::from_rows(&rows, 2);
    assert_eq!(n.mean.as_slice(), &[3.0, 5.0]);
    assert!((n.std[0] - (8.0f64 / 3.0).sqrt()).abs() < 1e-12);
    assert_eq!(n.std[1], 1.0, "a constant column is left unscaled");
    let mut z = [0.0; 2];
    n.apply(&rows[2], &mut z);
    n.invert(&mut z);
    assert!((z[0] - 5.0).abs() < 1e-12 && (z[1] - 5.0).abs() < 1e-12);
}
