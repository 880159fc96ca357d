//! The slave site: robot, force sensor, link and core glued into one tick.

use nalgebra::{UnitQuaternion, Vector3};
use teleop_shared::hw::{ToolPoseActuator, ToolPoseSensor, ToolState, WrenchReading, WrenchSensor};
use teleop_shared::math::Iso;
use teleop_shared::msg::{Command, FaultFlags, Feedback, FeedbackFlags, Site, Wrench};
use teleop_shared::report::SiteSummary;
use teleop_shared::runner::{Finish, Tickable};
use teleop_shared::safety::Freshness;
use teleop_shared::site_io::{SafetySnapshot, SiteIo};
use teleop_shared::time::secs_to_ns;
use teleop_shared::transport::{Presence, SiteLink};

use crate::compensation::Compensator;
use crate::config::MappingSection;
use crate::core::{SlaveCore, SlaveCoreConfig, SlaveInput, SlaveOutput};
use teleop_shared::config::SafetySection;

/// By default, an interaction force above this norm (N) counts as contact.
pub const CONTACT_N: f64 = 0.1;

/// What the slave did in its latest tick, for traces and plots.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SlaveTrace {
    /// Tool state read.
    pub tool: ToolState,
    /// Raw sensor reading (sensor frame).
    pub raw: WrenchReading,
    /// Interaction wrench after compensation (base frame): what the feedback carries.
    pub wrench: WrenchReading,
    /// Core output.
    pub output: SlaveOutput,
}

/// The slave site.
pub struct SlaveSite<R, L: SiteLink> {
    core: SlaveCore,
    robot: R,
    io: SiteIo<L>,
    dt: f64,
    compensator: Compensator,
    contact_n: f64,
    last_ns: Option<u64>,
    device_errors: u64,
    last: Option<SlaveTrace>,
}

impl<R, L> SlaveSite<R, L>
where
    R: ToolPoseSensor + ToolPoseActuator + WrenchSensor,
    L: SiteLink,
{
    /// A slave site running at `rate_hz` and publishing status at `status_hz`.
    pub fn new(
        robot: R,
        link: L,
        rate_hz: f64,
        status_hz: f64,
        mapping: &MappingSection,
        safety: &SafetySection,
    ) -> Self {
        let period_ns = secs_to_ns(1.0 / rate_hz);
        let core = SlaveCore::new(SlaveCoreConfig {
            motion_scale: mapping.motion_scale,
            max_speed_m_s: mapping.max_speed_m_s,
            workspace_min: Vector3::from(mapping.workspace_min),
            workspace_max: Vector3::from(mapping.workspace_max),
            command_timeout_ns: safety.timeout_ns(),
        });
        let max_age = safety.max_age_ns();
        Self {
            core,
            robot,
            io: SiteIo::new(
                Site::Slave,
                link,
                period_ns,
                max_age,
                secs_to_ns(1.0 / status_hz),
            ),
            dt: 1.0 / rate_hz,
            compensator: Compensator::rotation_only(UnitQuaternion::identity()),
            contact_n: CONTACT_N,
            last_ns: None,
            device_errors: 0,
            last: None,
        }
    }

    /// The site with `compensator` turning raw readings into interaction wrenches (the
    /// default only passes the reading on, sensor frame = flange frame), and a force above
    /// `contact_n` (N) flagged as contact.
    pub fn with_compensator(mut self, compensator: Compensator, contact_n: f64) -> Self {
        self.compensator = compensator;
        self.contact_n = contact_n;
        self
    }

    /// The raw reading compensated for the period since the previous tick.
    fn compensate(&mut self, raw: &WrenchReading, tool: &ToolState, now_ns: u64) -> WrenchReading {
        let dt = self
            .last_ns
            .map_or(self.dt, |t| now_ns.saturating_sub(t) as f64 * 1e-9);
        self.last_ns = Some(now_ns);
        self.compensator.step(raw, &tool.pose, dt).interaction
    }

    fn read_robot(&mut self, now_ns: u64) -> (ToolState, WrenchReading) {
        let tool = self.robot.read_tool(now_ns).unwrap_or_else(|_| {
            self.device_errors += 1;
            self.last.map(|t| t.tool).unwrap_or(ToolState {
                pose: Iso::identity(),
                linear_velocity: Vector3::zeros(),
            })
        });
        let wrench = self.robot.read_wrench(now_ns).unwrap_or_else(|_| {
            self.device_errors += 1;
            WrenchReading {
                force: Vector3::zeros(),
                torque: Vector3::zeros(),
            }
        });
        (tool, wrench)
    }

    /// One control period at `now_ns` (for the deadline `deadline_ns`).
    pub fn step(&mut self, now_ns: u64, deadline_ns: u64) {
        self.io.begin_tick(now_ns, deadline_ns);
        let cmd = self.io.drain_control::<Command>();
        self.io.drain_status();
        let presence = self.io.presence();
        let (tool, raw) = self.read_robot(now_ns);
        let wrench = self.compensate(&raw, &tool, now_ns);
        let input = SlaveInput {
            tool: &tool,
            command: cmd.as_ref().map(|r| (&r.msg, r.received_ns)),
            peer_lost: presence == Presence::Lost,
            now_ns,
        };
        let mut out = self.core.step(&input, self.dt);
        if self.robot.command_tool(out.target, now_ns).is_err() {
            self.device_errors += 1;
        }
        out.flags
            .set(FeedbackFlags::CONTACT, wrench.force.norm() > self.contact_n);
        if presence != Presence::Unknown {
            self.io.send_control(now_ns, |header, echo| Feedback {
                header,
                echo,
                wrench: Wrench {
                    force: wrench.force.into(),
                    torque: wrench.torque.into(),
                },
                pose: tool.pose.to_wire(),
                flags: out.flags,
            });
        }
        self.last = Some(SlaveTrace {
            tool,
            raw,
            wrench,
            output: out,
        });
        let snap = self.snapshot();
        self.io.maybe_send_status(now_ns, &snap);
    }

    fn snapshot(&self) -> SafetySnapshot {
        let mut faults = FaultFlags::default();
        let presence = self.io.presence();
        if let Some(t) = &self.last {
            let f = t.output.flags;
            faults.set(FaultFlags::INPUT_STALE, f.has(FeedbackFlags::COMMAND_STALE));
            faults.set(FaultFlags::HOLDING, f.has(FeedbackFlags::HOLDING));
            faults.set(
                FaultFlags::WAITING_FOR_PEER,
                t.output.freshness == Freshness::NeverSeen,
            );
        }
        let force_n = self.last.map_or(0.0, |t| t.wrench.force.norm());
        SafetySnapshot::new(faults, presence, self.core.trips(), force_n)
    }

    /// The robot (and its sensor).
    pub fn robot(&self) -> &R {
        &self.robot
    }

    /// The latest tick's tool, wrench and output.
    pub fn trace(&self) -> Option<&SlaveTrace> {
        self.last.as_ref()
    }

    /// The end-of-run summary at `now_ns`.
    pub fn summary(&mut self, now_ns: u64) -> SiteSummary {
        let snap = self.snapshot();
        self.io.summary(now_ns, &snap, self.device_errors)
    }

    /// Closes the link and returns the end-of-run summary at `now_ns`.
    pub fn finish(&mut self, now_ns: u64) -> SiteSummary {
        let snap = self.snapshot();
        self.io.finish(now_ns, &snap, self.device_errors)
    }
}

impl<R, L> Tickable for SlaveSite<R, L>
where
    R: ToolPoseSensor + ToolPoseActuator + WrenchSensor + Send + 'static,
    L: SiteLink + 'static,
{
    fn tick(&mut self, now_ns: u64, deadline_ns: u64) {
        self.step(now_ns, deadline_ns);
    }

    fn report_line(&mut self, now_ns: u64) -> String {
        let snap = self.snapshot();
        self.io.report_line(now_ns, &snap)
    }
}

impl<R: ToolPoseSensor + ToolPoseActuator + WrenchSensor, L: SiteLink> Finish for SlaveSite<R, L> {
    fn finish(&mut self, now_ns: u64) -> SiteSummary {
        SlaveSite::finish(self, now_ns)
    }
}
