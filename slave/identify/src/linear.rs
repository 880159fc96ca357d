//! Column-normalised linear least squares with an explicit account of what the data
//! leave undetermined (the null space of the regressor), shared by the identification
//! methods so that a rank-deficient fit names the parameters it cannot find.

use nalgebra::{DMatrix, DVector};

/// A column-normalised linear least-squares fit `A x ≈ b`, by QR of A then SVD of R.
#[derive(Debug, Clone)]
pub struct LinearFit {
    /// The solution, when every parameter is determined.
    pub x: Option<DVector<f64>>,
    /// Singular values of the column-normalised regressor, largest first.
    pub singular_values: Vec<f64>,
    /// Orthonormal basis, in normalised coordinates, of the directions the data leave
    /// undetermined (singular value below the ratio times the largest).
    pub null_space: Vec<DVector<f64>>,
    /// Norm of each regressor column (the normalisation; 1 for a zero column).
    pub column_norms: DVector<f64>,
}

impl LinearFit {
    /// Undetermined direction `k` in parameter units, normalised.
    pub fn null_direction(&self, k: usize) -> DVector<f64> {
        self.null_space[k]
            .component_div(&self.column_norms)
            .normalize()
    }

    /// For each parameter, the norm of its projection on the undetermined subspace
    /// (normalised coordinates): 1 undetermined, 0 determined, in between entangled.
    pub fn involvement(&self) -> Vec<f64> {
        (0..self.column_norms.len())
            .map(|j| {
                self.null_space
                    .iter()
                    .map(|v| v[j] * v[j])
                    .sum::<f64>()
                    .sqrt()
            })
            .collect()
    }
}

/// Solves `A x ≈ b` in the least-squares sense with each column of A scaled to unit norm, so
/// that the singular values compare parameters of different units; refuses (x = None) when
/// `σ_min < min_ratio · σ_max`.
pub fn fit_linear(a: &DMatrix<f64>, b: &DVector<f64>, min_ratio: f64) -> LinearFit {
    let n = a.ncols();
    let norms = DVector::from_iterator(
        n,
        a.column_iter()
            .map(|c| Some(c.norm()).filter(|&x| x > 0.0).unwrap_or(1.0)),
    );
    let mut scaled = a.clone();
    for (mut c, s) in scaled.column_iter_mut().zip(norms.iter()) {
        c /= *s;
    }
    let (mut scaled, mut rhs) = (scaled, b.clone());
    if scaled.nrows() < n {
        scaled = scaled.resize_vertically(n, 0.0);
        rhs = rhs.resize_vertically(n, 0.0);
    }
    let qr = scaled.qr();
    qr.q_tr_mul(&mut rhs);
    let svd = qr.r().svd(true, true);
    let (u, vt, s) = (svd.u.unwrap(), svd.v_t.unwrap(), svd.singular_values);
    let cut = min_ratio * s.max();
    let null_space: Vec<DVector<f64>> = (0..n)
        .filter(|&j| s[j] <= cut)
        .map(|j| vt.row(j).transpose())
        .collect();
    let x = null_space.is_empty().then(|| {
        let y = u.transpose() * rhs.rows(0, n);
        (vt.transpose() * y.component_div(&s)).component_div(&norms)
    });
    LinearFit {
        x,
        singular_values: s.iter().copied().collect(),
        null_space,
        column_norms: norms,
    }
}

/// Names the parameters a deficient fit leaves undetermined, with their involvement.
pub fn describe_unresolved(names: &[&str], fit: &LinearFit) -> String {
    let mut inv: Vec<(f64, &str)> = fit
        .involvement()
        .into_iter()
        .zip(names.iter().copied())
        .filter(|(p, _)| *p > 0.1)
        .collect();
    inv.sort_by(|a, b| b.0.total_cmp(&a.0));
    let list: Vec<String> = inv.iter().map(|(p, n)| format!("{n} {p:.2}")).collect();
    format!(
        "{} undetermined direction(s) involving {}",
        fit.null_space.len(),
        list.join(", ")
    )
}
