//! Fixtures the unit tests share.

use nalgebra::Vector3;

use crate::ls::LsModel;
use crate::narx::{self, Cycle, NarxConfig, NarxModel};

/// A seed 001 model with round numbers.
pub(crate) fn ls_model() -> LsModel {
    LsModel {
        force_offset_n: Vector3::new(0.5, -0.2, 1.0),
        torque_offset_nm: Vector3::new(0.01, 0.0, -0.02),
        weight_base_n: Vector3::new(0.0, 0.0, -3.0),
        mass_kg: 3.0 / 9.81,
        com_m: Vector3::new(0.0, 0.01, 0.05),
        reference_insertion_m: 0.0,
        instrument_mass_kg: 0.0,
        force_singular_values: vec![1.0],
        torque_singular_values: vec![1.0],
        force_fit_rms_n: 0.0,
        torque_fit_rms_nm: 0.0,
    }
}

/// A small NARX model, trained for a few steps on a first-order system.
pub(crate) fn narx_model() -> NarxModel {
    let cycle = |phase: f64| {
        let mut c = Cycle {
            inputs: Vec::new(),
            outputs: Vec::new(),
        };
        let mut y = 0.0;
        for k in 0..60 {
            let u = (0.1 * k as f64 + phase).sin();
            y = 0.8 * y + 0.5 * u;
            c.inputs.push([u, 0.0, 0.0, 0.01 * k as f64, 0.0]);
            c.outputs.push(y);
        }
        c
    };
    let cfg = NarxConfig {
        hidden: 3,
        max_iterations: 3,
        ..NarxConfig::default()
    };
    narx::fit(&[cycle(0.0), cycle(1.0)], &cfg).unwrap()
}

/// A scratch directory of this test process, named `name`.
pub(crate) fn scratch(name: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("{name}-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}
