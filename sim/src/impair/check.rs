//! Validation of `[link]`: every value of both directions, their profiles and their
//! per-stream overrides, with the key at fault (`profile[2].loss.p13_percent`) and why.

use super::config::{DirectionConfig, LinkSection, LossConfig, Outage};
use super::profile::{Params, Segment};

/// A key at fault and what is wrong with it.
pub type Fault = (String, String);

/// Puts `prefix.` in front of the key of a fault.
fn under(prefix: &str) -> impl Fn(Fault) -> Fault + '_ {
    move |(k, m)| (format!("{prefix}.{k}"), m)
}

fn percent(key: &str, v: f64) -> Result<(), Fault> {
    if (0.0..=100.0).contains(&v) {
        Ok(())
    } else {
        Err((
            key.into(),
            format!("must be a percentage from 0 to 100, got {v}"),
        ))
    }
}

fn ms(key: &str, v: f64) -> Result<(), Fault> {
    if v.is_finite() && (0.0..=60_000.0).contains(&v) {
        Ok(())
    } else {
        Err((key.into(), format!("must be 0 to 60000 ms, got {v}")))
    }
}

fn fraction(key: &str, v: f64) -> Result<(), Fault> {
    if (0.0..=1.0).contains(&v) {
        Ok(())
    } else {
        Err((key.into(), format!("must be 0 to 1, got {v}")))
    }
}

impl LinkSection {
    /// Checks both directions; returns the full key at fault
    /// (`link.master_to_slave.profile[2].loss.p13_percent`) and why.
    pub fn check(&self) -> Result<(), Fault> {
        self.master_to_slave
            .check()
            .map_err(under("link.master_to_slave"))?;
        self.slave_to_master
            .check()
            .map_err(under("link.slave_to_master"))
    }
}

impl DirectionConfig {
    /// Checks the values, the profile and the per-stream overrides; returns the key at
    /// fault (relative to the direction's table) and why.
    pub fn check(&self) -> Result<(), Fault> {
        self.check_own()?;
        for (name, o) in [("control", &self.control), ("status", &self.status)] {
            let Some(o) = o else { continue };
            // The direction's own values passed, so a fault of the resolved stream lies in
            // what the override gives.
            o.apply(self).check_own().map_err(|(k, m)| {
                let top = k.split(['.', '[']).next().unwrap_or_default();
                if o.gives(top) {
                    (format!("{name}.{k}"), m)
                } else {
                    (k, m)
                }
            })?;
        }
        Ok(())
    }

    /// Everything but the overrides.
    fn check_own(&self) -> Result<(), Fault> {
        let base = Params::of(self);
        check_params(&base)?;
        ms("lease_ms", self.lease_ms)?;
        if self.queue_limit == 0 {
            return Err(("queue_limit".into(), "must be at least 1".into()));
        }
        check_outages(&self.outages)?;
        check_profile(&self.profile, base)
    }
}

/// The values a profile can change.
fn check_params(p: &Params) -> Result<(), Fault> {
    ms("delay_ms", p.delay_ms)?;
    ms("jitter.ms", p.jitter.ms)?;
    fraction("jitter.correlation", p.jitter.correlation)?;
    check_loss(&p.loss).map_err(under("loss"))?;
    percent("duplicate_percent", p.duplicate_percent)?;
    percent("corrupt_percent", p.corrupt_percent)?;
    if let Some(r) = p.rate_kbit_s {
        if !(r.is_finite() && r >= 1.0) {
            return Err((
                "rate_kbit_s".into(),
                format!("must be at least 1 kbit/s, got {r}"),
            ));
        }
    }
    Ok(())
}

fn check_outages(outages: &[Outage]) -> Result<(), Fault> {
    for (i, o) in outages.iter().enumerate() {
        if !(o.from_s.is_finite() && o.to_s.is_finite() && 0.0 <= o.from_s && o.from_s < o.to_s) {
            return Err((
                format!("outages[{i}]"),
                format!("needs 0 <= from_s < to_s, got {} and {}", o.from_s, o.to_s),
            ));
        }
    }
    Ok(())
}

/// The keys of one loss model (relative to `loss`).
fn check_loss(loss: &LossConfig) -> Result<(), Fault> {
    match *loss {
        LossConfig::None => Ok(()),
        LossConfig::Bernoulli { percent: p } => percent("percent", p),
        LossConfig::CorrelatedBernoulli {
            percent: p,
            correlation,
        } => {
            percent("percent", p)?;
            fraction("correlation", correlation)
        }
        LossConfig::GilbertElliott {
            p_percent,
            r_percent,
            loss_bad_percent,
            loss_good_percent,
        } => {
            percent("p_percent", p_percent)?;
            percent("r_percent", r_percent)?;
            percent("loss_bad_percent", loss_bad_percent)?;
            percent("loss_good_percent", loss_good_percent)?;
            if r_percent == 0.0 && p_percent > 0.0 {
                return Err(("r_percent".into(), "0 never leaves the bad state".into()));
            }
            Ok(())
        }
        LossConfig::FourState { .. } => check_four_state(loss),
    }
}

/// netem's 4-state model: five probabilities, and those leaving state 1 (p13 + p14) and
/// state 3 (p31 + p32) may not add up to more than 100 %.
fn check_four_state(loss: &LossConfig) -> Result<(), Fault> {
    let LossConfig::FourState {
        p13_percent: p13,
        p31_percent: p31,
        p32_percent: p32,
        p23_percent: p23,
        p14_percent: p14,
    } = *loss
    else {
        return Ok(());
    };
    for (k, v) in [
        ("p13_percent", p13),
        ("p31_percent", p31),
        ("p32_percent", p32),
        ("p23_percent", p23),
        ("p14_percent", p14),
    ] {
        percent(k, v)?;
    }
    const SLACK: f64 = 1e-9;
    if p13 + p14 > 100.0 + SLACK {
        let m = format!("p13 + p14 (leaving state 1) must not exceed 100 %, got {p13} + {p14}");
        return Err(("p14_percent".into(), m));
    }
    if p31 + p32 > 100.0 + SLACK {
        let m = format!(
            "p31 + p32 (leaving state 3) must not exceed 100 %, got {p31} + {p32} \
             (p31 defaults to 100 - p13)"
        );
        return Err(("p32_percent".into(), m));
    }
    Ok(())
}

/// The segments, in order: times increasing, each after the previous ramp, and the values
/// in effect after each one valid.
fn check_profile(profile: &[Segment], base: Params) -> Result<(), Fault> {
    let mut values = base;
    let mut previous: Option<(f64, f64)> = None; // (at_s, end of its ramp)
    for (i, s) in profile.iter().enumerate() {
        let here = format!("profile[{i}]");
        check_segment_time(s, previous).map_err(under(&here))?;
        values = values.patched(s);
        check_params(&values).map_err(under(&here))?;
        previous = Some((s.at_s, s.at_s + s.ramp_s));
    }
    Ok(())
}

fn check_segment_time(s: &Segment, previous: Option<(f64, f64)>) -> Result<(), Fault> {
    let at = |m: String| Err(("at_s".to_string(), m));
    if !(s.at_s.is_finite() && s.at_s >= 0.0) {
        return at(format!("must be 0 or more seconds, got {}", s.at_s));
    }
    if let Some((before, ramp_end)) = previous {
        if s.at_s <= before {
            return at(format!(
                "segments must be in increasing at_s: {} is not after the previous {before}",
                s.at_s
            ));
        }
        if s.at_s < ramp_end {
            return at(format!(
                "{} is before the previous segment's ramp ends ({ramp_end} s)",
                s.at_s
            ));
        }
    }
    if !(s.ramp_s.is_finite() && s.ramp_s >= 0.0) {
        return Err((
            "ramp_s".into(),
            format!("must be 0 or more, got {}", s.ramp_s),
        ));
    }
    match s.outage_s {
        Some(d) if !(d.is_finite() && d > 0.0) => {
            Err(("outage_s".into(), format!("must be more than 0 s, got {d}")))
        }
        _ => Ok(()),
    }
}
