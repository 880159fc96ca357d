//! An operator coupled to a device, usable by the master as one
//! `HandleSensor + ForceActuator`: every call advances the device to `now_ns` with the
//! hand closing the loop at every sub-step, so transparency and stability are properties
//! of the closed loop (device, hand, and whatever the master renders).

use nalgebra::Vector3;
use teleop_hw::{
    DeviceError, DeviceState, ForceActuator, HandleSensor, HandleState, Lifecycle, LifecycleLatch,
};

use super::hand::Operator;
use super::intent::IntentSample;
use crate::devices::HapticDevice;

/// A device held by an operator. The operator's clock starts at the first call.
#[derive(Debug, Clone)]
pub struct OperatedDevice {
    device: HapticDevice,
    operator: Operator,
    start_ns: Option<u64>,
    life: LifecycleLatch,
}

impl OperatedDevice {
    /// Couples `operator` to `device`.
    pub fn new(device: HapticDevice, operator: Operator) -> Self {
        Self {
            device,
            operator,
            start_ns: None,
            life: LifecycleLatch::new(DeviceState::Enabled),
        }
    }

    /// The device (for its state, rendered force and hand load).
    pub fn device(&self) -> &HapticDevice {
        &self.device
    }

    /// The device, mutably (e.g. to render a wrist torque).
    pub fn device_mut(&mut self) -> &mut HapticDevice {
        &mut self.device
    }

    /// The operator.
    pub fn operator(&self) -> &Operator {
        &self.operator
    }

    /// Seconds of the operator's clock at `now_ns` (0 before the first call).
    pub fn elapsed_s(&self, now_ns: u64) -> f64 {
        self.start_ns
            .map_or(0.0, |s| now_ns.saturating_sub(s) as f64 * 1e-9)
    }

    /// The operator's intent at the device's current time.
    pub fn intent_now(&self) -> IntentSample {
        self.operator.intent(self.elapsed_s(self.device.time_ns()))
    }

    /// Advances the device and the hand to `now_ns`.
    pub fn advance(&mut self, now_ns: u64) {
        let start = *self.start_ns.get_or_insert(now_ns);
        let op = &self.operator;
        self.device.advance_with(now_ns, |t_ns, kin| {
            op.act(t_ns.saturating_sub(start) as f64 * 1e-9, kin)
        });
    }
}

impl HandleSensor for OperatedDevice {
    fn read_handle(&mut self, now_ns: u64) -> Result<HandleState, DeviceError> {
        self.advance(now_ns);
        Ok(self.device.reading())
    }
}

impl ForceActuator for OperatedDevice {
    fn apply_force(&mut self, force: Vector3<f64>, now_ns: u64) -> Result<(), DeviceError> {
        if force.iter().all(|f| f.is_finite()) {
            self.advance(now_ns);
        }
        self.life.check("haptic device")?;
        self.device.apply_force(force, now_ns)
    }

    fn max_force_n(&self) -> f64 {
        self.device.max_force_n()
    }
}

impl Lifecycle for OperatedDevice {
    fn enable(&mut self, now_ns: u64) -> Result<(), DeviceError> {
        self.advance(now_ns);
        self.life.enable();
        Ok(())
    }

    fn estop(&mut self, now_ns: u64) {
        // The motors stop rendering at once; the hand stays on the handle.
        self.advance(now_ns);
        let _ = self.device.apply_force(Vector3::zeros(), now_ns);
        self.life.estop();
    }

    fn state(&self) -> DeviceState {
        self.life.state()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::devices::DeviceSpec;
    use crate::operator::hand::OperatorConfig;
    use crate::operator::intent::{Hold, Intent, Phase, Sequence};
    use crate::operator::min_jerk::MinJerk;
    use crate::operator::palpation::Palpation;
    use crate::operator::suturing::Suturing;

    const MS: u64 = 1_000_000;

    fn operated(spec: DeviceSpec, intent: Intent) -> OperatedDevice {
        let op = Operator::new(OperatorConfig {
            intent,
            ..OperatorConfig::default()
        })
        .unwrap();
        OperatedDevice::new(HapticDevice::new(spec).unwrap(), op)
    }

    /// A master rendering a stiff surface at `z = surface` (pressing towards −z).
    fn render_surface(d: &mut OperatedDevice, t: u64, surface: f64, k: f64) -> f64 {
        let z = d.read_handle(t * MS).unwrap().pose.position.z;
        let f = k * (surface - z).max(0.0);
        d.apply_force(Vector3::new(0.0, 0.0, f), t * MS).unwrap();
        f
    }

    #[test]
    fn palpation_settles_where_the_hand_balances_the_rendered_force() {
        let (surface, k_env) = (0.0, 500.0);
        let press = Palpation {
            start: [0.0, 0.0, 0.005],
            direction: [0.0, 0.0, -1.0],
            depth_m: 0.02,
            rate_hz: 0.1,
            presses: 1,
            dwell_s: 6.0,
        };
        let mut d = operated(DeviceSpec::sigma7(), Intent::Palpation(press));
        d.device_mut()
            .place(Vector3::new(0.0, 0.0, 0.005), Vector3::zeros());
        for t in 0..=7900 {
            render_surface(&mut d, t, surface, k_env);
        }
        let k_h = d.operator().config().hand_stiffness_n_per_m;
        let z = d.device().kinematics().position.z;
        let z_d = d.intent_now().position.z;
        assert!((z_d + 0.015).abs() < 1e-12, "at the bottom of the press");
        let rendered = d.device().rendered_force().z;
        let deflection = z - z_d;
        // Expected split of the 15 mm: k_h δ_h = k_env δ_e, δ_h + δ_e = 15 mm.
        assert!(
            (deflection - 0.015 * k_env / (k_env + k_h)).abs() < 2e-4,
            "{deflection}"
        );
        assert!(
            (k_h * deflection - rendered).abs() < 0.02,
            "{} vs {rendered}",
            k_h * deflection
        );
    }

    #[test]
    fn a_free_reach_arrives_within_the_friction_deadband() {
        let reach = MinJerk {
            from: [0.0; 3],
            to: [0.0, 0.04, 0.02],
            duration_s: 1.0,
        };
        let mut d = operated(DeviceSpec::phantom_omni(), Intent::Reach(reach));
        for t in 0..=2000 {
            d.read_handle(t * MS).unwrap();
        }
        let x = d.device().kinematics().position;
        // 0.26 N of Coulomb friction on a 300 N/m hand: at most 0.87 mm short.
        assert!(
            (x - Vector3::new(0.0, 0.04, 0.02)).norm() < 0.26 / 300.0 + 1e-4,
            "{x}"
        );
    }

    #[test]
    fn the_pedal_engages_after_a_delay_and_the_hand_can_let_go() {
        let hold = |d, pedal, present| Phase {
            intent: Intent::Hold(Hold {
                at: [0.0; 3],
                duration_s: d,
            }),
            pedal,
            present,
        };
        let seq = Sequence {
            phases: vec![
                hold(0.2, false, true),
                hold(1.0, true, true),
                hold(1.0, false, false),
            ],
        };
        let mut d = operated(DeviceSpec::phantom_omni(), Intent::Sequence(seq));
        let r = d.read_handle(0).unwrap();
        assert!(
            !r.engaged && r.operator_present,
            "inputs are set from the first call"
        );
        assert!(!d.read_handle(150 * MS).unwrap().engaged);
        assert!(d.read_handle(300 * MS).unwrap().engaged);
        let r = d.read_handle(1500 * MS).unwrap();
        assert!(!r.engaged && !r.operator_present);
        assert_eq!(d.device().hand_load().mass_kg, 0.0);
    }

    #[test]
    fn suturing_bites_press_the_button_and_replay_identically() {
        let run = || {
            // Shifted back so that the +x needle strokes stay inside the Omni's 70 mm depth.
            let s = Suturing {
                centre: [-0.01, 0.0, -0.02],
                ..Suturing::seed002(true)
            };
            let start = s.start();
            let mut d = operated(DeviceSpec::phantom_omni(), Intent::Suturing(s));
            d.device_mut().place(start, Vector3::zeros());
            let mut out = Vec::new();
            for t in 0..=36_400 {
                let r = d.read_handle(t * MS).unwrap();
                d.apply_force(Vector3::new(0.0, 0.0, -0.2), t * MS).unwrap();
                out.push((r, d.device().buttons()[0]));
            }
            out
        };
        let a = run();
        let presses = a.windows(2).filter(|w| w[1].1 && !w[0].1).count();
        assert_eq!(presses, 8);
        assert!(a == run(), "same inputs, same outputs");
        assert!(OperatedDevice::apply_force(
            &mut operated(DeviceSpec::sigma7(), Intent::default()),
            Vector3::new(f64::NAN, 0.0, 0.0),
            0
        )
        .is_err());
    }
}
