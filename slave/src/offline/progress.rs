//! The progress bar of `teleop-slave identify` on standard error: what the toolkit's
//! [`Progress`] callback is shown as.

use std::time::Duration;

use indicatif::{ProgressBar, ProgressStyle};
use teleop_identify::Progress;

/// A progress bar on standard error while `work` runs (hidden when standard error is not
/// a terminal): a spinner with the elapsed time, and for the iterative methods the step,
/// the most steps and the validation loss.
pub fn with_progress<T>(message: String, work: impl FnOnce(&mut Progress<'_>) -> T) -> T {
    let bar = ProgressBar::new_spinner();
    let with_bar = "{spinner} {prefix} {bar:30} {pos}/{len} {msg} [{elapsed}]";
    if let Ok(style) = ProgressStyle::with_template("{spinner} {prefix} [{elapsed}]") {
        bar.set_style(style);
    }
    bar.set_prefix(message);
    bar.enable_steady_tick(Duration::from_millis(120));
    let mut styled = false;
    let out = work(&mut |step, total, loss| {
        if !styled {
            if let Ok(style) = ProgressStyle::with_template(with_bar) {
                bar.set_style(style);
            }
            bar.set_length(total as u64);
            styled = true;
        }
        bar.set_position(step as u64);
        bar.set_message(format!("validation loss {loss:.4e}"));
    });
    bar.finish_and_clear();
    out
}
