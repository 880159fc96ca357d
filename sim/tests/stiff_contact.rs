//! The stiff-contact scenario (`config/session-stiff.toml`): over the ideal link the
//! press-hold-release operator presses the tool into the 2000 N/m wall three times, with
//! a sensible peak and neither chattering nor ringing; the figures come from the trace.

mod common;
use common::scratch;

use nalgebra::Vector3;
use serde::Deserialize;
use teleop_sim::contact_metrics::{ContactMetrics, ContactParams, ContactSample};
use teleop_sim::scenario::Scenario;
use teleop_sim::session;

/// The columns of the trace the contact figures need.
#[derive(Deserialize)]
struct Row {
    t: f64,
    tool_x: f64,
    tool_y: f64,
    tool_z: f64,
    env_force_x: f64,
    env_force_y: f64,
    env_force_z: f64,
}

fn contact_of(trace: &std::path::Path) -> ContactMetrics {
    let series: Vec<ContactSample> = csv::Reader::from_path(trace)
        .unwrap()
        .deserialize::<Row>()
        .map(|r| {
            let r = r.unwrap();
            let f = Vector3::new(r.env_force_x, r.env_force_y, r.env_force_z);
            ContactSample::new(r.t, &f, &Vector3::new(r.tool_x, r.tool_y, r.tool_z))
        })
        .collect();
    ContactMetrics::from_series(&series, &ContactParams::default())
}

fn stiff() -> Scenario {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../config/session-stiff.toml");
    Scenario::load(std::path::Path::new(path)).unwrap()
}

#[test]
fn the_stiff_scenario_presses_three_times_cleanly_over_the_ideal_link() {
    let trace = scratch("stiff").join("trace.csv");
    let r = session::run(&stiff(), Some(&trace)).unwrap();
    let c = contact_of(&trace);
    assert_eq!((c.presses, c.regains), (3, 0), "{c:?}");
    assert!(c.peak_force_n > 5.0 && c.peak_force_n < 16.0, "{c:?}");
    assert!((c.peak_force_n - r.metrics.max_env_force_n).abs() < 1e-9);
    assert!(c.hold_s > 2.0, "{c:?}");
    assert!(
        c.hold_force_rms_n < 0.1 && c.hold_position_rms_mm < 0.05,
        "{c:?}"
    );
    assert_eq!(r.master.status.trips + r.slave.status.trips, 0);
}

#[test]
fn a_light_grasp_on_the_stiff_wall_rings_and_chatters_even_without_delay() {
    // The default session's 8 N·s/m hand: the figures see the contact go unstable.
    let mut sc = stiff();
    sc.session.duration_s = 4.5;
    if let teleop_master::config::DeviceSection::ScriptedHand(h) = &mut sc.master.device {
        h.hand_damping_n_s_per_m = 8.0;
    }
    let trace = scratch("light").join("trace.csv");
    session::run(&sc, Some(&trace)).unwrap();
    let c = contact_of(&trace);
    assert!(c.chatter_per_press >= 3.0, "{c:?}");
    assert!(c.hold_force_rms_n > 1.0, "{c:?}");
}
