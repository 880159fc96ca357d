//! Figures of contact stability, from a session's per-tick series: how often a press loses
//! and regains contact (chattering), the peak force, and how much the force and the tool
//! oscillate while a press is held.
//!
//! A pure function of the series ([`ContactMetrics::from_series`]); the parameters and
//! their defaults are in [`ContactParams`]:
//!
//! 1. **Contact**, from the environment force magnitude `F` with hysteresis and debounce:
//!    it starts when `F ≥ on_n` and ends when `F < off_n` (`off_n < on_n`), and a change
//!    counts only once the new state has lasted `dwell_s` without interruption (a shorter
//!    blip is ignored).
//! 2. **Presses**: contact intervals separated by less than `merge_gap_s` belong to one
//!    press; each such gap is one loss-and-regain. `chatter_per_press = regains / presses`.
//!    A contact lost for longer than `merge_gap_s` starts a new press.
//! 3. **Hold windows**: the middle of each press, `[a + d, b − d]` for a press from `a` to
//!    `b`, `d = max(hold_trim·(b − a), detrend_s / 2)`: the press and release strokes are
//!    left out.
//! 4. **Sustained oscillation**: the RMS, over the hold windows, of the band-passed force
//!    `F_bp = MA_smooth(F) − MA_detrend(F)`, with `MA_w` the centred moving average over
//!    `w` seconds; the same for the tool position (per axis, then the norm of the 3-vector).
//!    The band's gain is `|sinc(π f w_s) − sinc(π f w_d)|`: with the defaults (10 ms and
//!    200 ms) it is 0.75 to 1.2 from 4 to 40 Hz (1 at 5, 10, 15 Hz), 0.5 at 3 Hz and 0.06 at
//!    1 Hz, so the slow press profile is removed and a contact that rings or bounces is not.

use nalgebra::Vector3;
use serde::Serialize;

/// One tick of the series.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactSample {
    /// Time (s), increasing.
    pub t: f64,
    /// Magnitude of the environment force (N).
    pub force_n: f64,
    /// Slave tool position (m).
    pub tool: Vector3<f64>,
}

impl ContactSample {
    /// A sample from the environment force vector and the tool position.
    pub fn new(t: f64, force: &Vector3<f64>, tool: &Vector3<f64>) -> Self {
        Self {
            t,
            force_n: force.norm(),
            tool: *tool,
        }
    }
}

/// Thresholds and windows of the figures (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactParams {
    /// Contact starts at this force (N); 0.1, the shipped `contact_threshold_n`.
    pub on_n: f64,
    /// Contact ends below this force (N); 0.05.
    pub off_n: f64,
    /// A change of contact state counts once it has lasted this long (s); 5 ms.
    pub dwell_s: f64,
    /// Contact gaps shorter than this are losses within one press (s); 0.3 s.
    pub merge_gap_s: f64,
    /// Fraction of each press left out at each end of its hold window; 0.25.
    pub hold_trim: f64,
    /// Smoothing window of the band-pass, its upper edge (s); 10 ms.
    pub smooth_s: f64,
    /// Detrending window of the band-pass, its lower edge (s); 200 ms.
    pub detrend_s: f64,
}

impl Default for ContactParams {
    fn default() -> Self {
        Self {
            on_n: 0.1,
            off_n: 0.05,
            dwell_s: 0.005,
            merge_gap_s: 0.3,
            hold_trim: 0.25,
            smooth_s: 0.01,
            detrend_s: 0.2,
        }
    }
}

/// The contact figures of a series.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct ContactMetrics {
    /// Presses (contact intervals, gaps shorter than `merge_gap_s` merged).
    pub presses: usize,
    /// Losses-and-regains of contact within the presses.
    pub regains: usize,
    /// `regains / presses` (0 without a press).
    pub chatter_per_press: f64,
    /// Largest environment force (N).
    pub peak_force_n: f64,
    /// Total length of the hold windows (s).
    pub hold_s: f64,
    /// RMS of the band-passed force over the hold windows (N).
    pub hold_force_rms_n: f64,
    /// RMS of the band-passed tool position over the hold windows (mm).
    pub hold_position_rms_mm: f64,
}

impl ContactMetrics {
    /// The figures of `series` (time increasing).
    pub fn from_series(series: &[ContactSample], p: &ContactParams) -> Self {
        let contact = contact_intervals(series, p);
        let presses = merge(&contact, p.merge_gap_s);
        let regains = contact.len() - presses.len();
        let windows = hold_windows(&presses, p);
        let t: Vec<f64> = series.iter().map(|s| s.t).collect();
        let force: Vec<f64> = series.iter().map(|s| s.force_n).collect();
        let f_bp = band_pass(&t, &force, p);
        let axes: Vec<Vec<f64>> = (0..3)
            .map(|i| {
                let x: Vec<f64> = series.iter().map(|s| s.tool[i]).collect();
                band_pass(&t, &x, p)
            })
            .collect();
        let x_bp: Vec<f64> = (0..series.len())
            .map(|k| Vector3::new(axes[0][k], axes[1][k], axes[2][k]).norm())
            .collect();
        Self {
            presses: presses.len(),
            regains,
            chatter_per_press: if presses.is_empty() {
                0.0
            } else {
                regains as f64 / presses.len() as f64
            },
            peak_force_n: force.iter().copied().fold(0.0, f64::max),
            hold_s: windows.iter().map(|(a, b)| b - a).sum(),
            hold_force_rms_n: rms_in(&t, &f_bp, &windows),
            hold_position_rms_mm: 1e3 * rms_in(&t, &x_bp, &windows),
        }
    }
}

/// The debounced contact intervals `(start, end)` (s): from the first sample of a contact
/// to the first sample after it.
fn contact_intervals(series: &[ContactSample], p: &ContactParams) -> Vec<(f64, f64)> {
    let mut out = Vec::new();
    let (mut raw, mut state) = (false, false);
    // Start of the present run of the raw (hysteresis) state.
    let mut run_start = 0.0;
    let mut since = 0.0;
    for s in series {
        let next = if raw {
            s.force_n >= p.off_n
        } else {
            s.force_n >= p.on_n
        };
        if next != raw {
            raw = next;
            run_start = s.t;
        }
        if raw != state && s.t - run_start >= p.dwell_s {
            if state {
                out.push((since, run_start));
            }
            state = raw;
            since = run_start;
        }
    }
    if let (true, Some(last)) = (state, series.last()) {
        out.push((since, last.t));
    }
    out
}

/// Joins intervals separated by less than `gap`.
fn merge(intervals: &[(f64, f64)], gap: f64) -> Vec<(f64, f64)> {
    let mut out: Vec<(f64, f64)> = Vec::new();
    for &(a, b) in intervals {
        match out.last_mut() {
            Some(last) if a - last.1 < gap => last.1 = b,
            _ => out.push((a, b)),
        }
    }
    out
}

/// The middle of each press (see the module docs), empty ones left out.
fn hold_windows(presses: &[(f64, f64)], p: &ContactParams) -> Vec<(f64, f64)> {
    presses
        .iter()
        .filter_map(|&(a, b)| {
            let d = (p.hold_trim * (b - a)).max(p.detrend_s / 2.0);
            (b - d > a + d).then_some((a + d, b - d))
        })
        .collect()
}

/// `MA_smooth(x) − MA_detrend(x)`.
fn band_pass(t: &[f64], x: &[f64], p: &ContactParams) -> Vec<f64> {
    let (fast, slow) = (
        moving_average(t, x, p.smooth_s),
        moving_average(t, x, p.detrend_s),
    );
    fast.iter().zip(&slow).map(|(f, s)| f - s).collect()
}

/// Centred moving average over `width` seconds (truncated at the ends of the series).
fn moving_average(t: &[f64], x: &[f64], width: f64) -> Vec<f64> {
    let mut prefix = Vec::with_capacity(x.len() + 1);
    prefix.push(0.0);
    for v in x {
        prefix.push(prefix.last().unwrap() + v);
    }
    let half = width / 2.0 + 1e-9;
    let (mut lo, mut hi) = (0, 0);
    t.iter()
        .map(|&ti| {
            while t[lo] < ti - half {
                lo += 1;
            }
            while hi < t.len() && t[hi] <= ti + half {
                hi += 1;
            }
            (prefix[hi] - prefix[lo]) / (hi - lo) as f64
        })
        .collect()
}

/// RMS of the samples of `x` whose time falls in one of `windows` (0 when none does).
fn rms_in(t: &[f64], x: &[f64], windows: &[(f64, f64)]) -> f64 {
    let (mut sum, mut n) = (0.0, 0usize);
    for (ti, v) in t.iter().zip(x) {
        if windows.iter().any(|(a, b)| (*a..=*b).contains(ti)) {
            sum += v * v;
            n += 1;
        }
    }
    if n == 0 {
        0.0
    } else {
        (sum / n as f64).sqrt()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::TAU;
    use teleop_plants::operator::min_jerk::shape;

    const DT: f64 = 1e-3;

    /// `n` presses at 1 kHz, each `f(u) = (force, tool z offset)` for `u` in `[0, len)`
    /// after its start, with `rest` seconds of no contact before, between and after them.
    fn moving(n: usize, len: f64, rest: f64, f: impl Fn(f64) -> (f64, f64)) -> Vec<ContactSample> {
        let total = rest + n as f64 * (len + rest);
        let ticks = (total / DT).round() as usize;
        (0..ticks)
            .map(|k| {
                let t = k as f64 * DT;
                let u = (t - rest).rem_euclid(len + rest);
                let inside = t >= rest && t < total - rest && u < len;
                let (force_n, dz) = if inside { f(u) } else { (0.0, 0.0) };
                let tool = Vector3::new(0.4, 0.0, 0.28 - dz);
                ContactSample { t, force_n, tool }
            })
            .collect()
    }

    /// [`moving`] with the tool still.
    fn series(n: usize, len: f64, rest: f64, f: impl Fn(f64) -> f64) -> Vec<ContactSample> {
        moving(n, len, rest, |u| (f(u), 0.0))
    }

    /// A clean press: minimum-jerk rise to 10 N in 0.3 s, hold, mirror fall.
    fn clean(u: f64) -> f64 {
        let (up, down) = (shape(u / 0.3).0, shape((2.1 - u) / 0.3).0);
        10.0 * up.min(down)
    }

    #[test]
    fn a_clean_press_does_not_chatter_nor_oscillate() {
        let m = ContactMetrics::from_series(&series(3, 2.1, 1.0, clean), &Default::default());
        assert_eq!(
            (m.presses, m.regains, m.chatter_per_press),
            (3, 0, 0.0),
            "{m:?}"
        );
        assert!((m.peak_force_n - 10.0).abs() < 1e-3, "{m:?}");
        // Each press is a little over 2 s in contact (under 0.1 N for its first and last
        // ~30 ms); the middle half of it is the hold window.
        assert!(m.hold_s > 3.0 && m.hold_s < 3.15, "{m:?}");
        assert!(
            m.hold_force_rms_n < 1e-9 && m.hold_position_rms_mm < 1e-9,
            "{m:?}"
        );
    }

    #[test]
    fn a_5_hz_bouncing_contact_loses_and_regains_contact_every_period() {
        // 4 + 6 sin(2π·5u), clamped at 0: off for 27 % of each 0.2 s period, ten times in
        // each 2 s press (which ends in contact).
        let bounce = |u: f64| (4.0 + 6.0 * (TAU * 5.0 * u).sin()).max(0.0);
        let m = ContactMetrics::from_series(&series(2, 2.0, 1.0, bounce), &Default::default());
        assert_eq!((m.presses, m.regains), (2, 20), "{m:?}");
        assert!((m.chatter_per_press - 10.0).abs() < 1e-12, "{m:?}");
        assert!((m.peak_force_n - 10.0).abs() < 1e-3, "{m:?}");
        assert!(m.hold_force_rms_n > 1.0, "{m:?}");
    }

    #[test]
    fn blips_shorter_than_the_dwell_and_noise_inside_the_hysteresis_are_ignored() {
        // A 2 ms dropout to zero mid-press, and a force hovering at the on threshold.
        let glitchy = |u: f64| {
            if (1.0..1.002).contains(&u) {
                0.0
            } else {
                clean(u)
            }
        };
        let m = ContactMetrics::from_series(&series(1, 2.1, 1.0, glitchy), &Default::default());
        assert_eq!((m.presses, m.regains), (1, 0), "{m:?}");
        let hover = |u: f64| 0.1 + 0.04 * (TAU * 20.0 * u).sin().signum();
        let m = ContactMetrics::from_series(&series(1, 2.0, 0.5, hover), &Default::default());
        assert_eq!((m.presses, m.regains), (1, 0), "{m:?}");
        // A gap longer than merge_gap_s is two presses, not a regain.
        let split = |u: f64| if (0.8..1.2).contains(&u) { 0.0 } else { 5.0 };
        let m = ContactMetrics::from_series(&series(1, 2.0, 0.5, split), &Default::default());
        assert_eq!((m.presses, m.regains), (2, 0), "{m:?}");
    }

    #[test]
    fn a_ringing_hold_gives_the_rms_of_its_oscillation() {
        // ±1 N on 10 N and the tool ±1 mm, at 10 Hz, through the plateau: the band's gain
        // at 10 Hz is sinc(π·10·0.01) = 0.984 (the detrend's sinc is 0 there).
        let ring = |u: f64| {
            let (w, osc) = (clean(u) / 10.0, (TAU * 10.0 * u).sin());
            (clean(u) + w * osc, 1e-3 * w * osc)
        };
        let m = ContactMetrics::from_series(&moving(2, 2.1, 1.0, ring), &Default::default());
        let expect = 0.9836 / 2f64.sqrt();
        assert!((m.hold_force_rms_n - expect).abs() < 0.02 * expect, "{m:?}");
        assert!(
            (m.hold_position_rms_mm - expect).abs() < 0.02 * expect,
            "{m:?}"
        );
        assert_eq!((m.presses, m.regains), (2, 0), "{m:?}");
    }

    #[test]
    fn an_empty_series_has_no_press() {
        let m = ContactMetrics::from_series(&[], &ContactParams::default());
        assert_eq!(m, ContactMetrics::default());
    }
}
