//! The progress bar `run`, `reproduce` and `hil` draw on a terminal.

use formctl_sim::{Observer, StateView};
use indicatif::{ProgressBar, ProgressStyle};
use std::io::IsTerminal;
use std::ops::ControlFlow;

/// A progress bar on a terminal, nothing otherwise.
pub struct Progress {
    bar: Option<ProgressBar>,
    duration: f64,
}

impl Progress {
    pub fn new(label: &str, duration: f64, quiet: bool) -> Self {
        let bar = (!quiet && std::io::stderr().is_terminal()).then(|| {
            let b = ProgressBar::new(1000);
            b.set_style(
                ProgressStyle::with_template("{prefix:>12} [{bar:40}] {msg} ({elapsed})")
                    .unwrap_or_else(|_| ProgressStyle::default_bar())
                    .progress_chars("=> "),
            );
            b.set_prefix(label.to_string());
            b
        });
        Progress { bar, duration }
    }
}

/// A bar clears itself when its run is over (its observer is dropped).
impl Drop for Progress {
    fn drop(&mut self) {
        if let Some(b) = &self.bar {
            b.finish_and_clear();
        }
    }
}

impl Observer for Progress {
    fn observe(&mut self, s: &StateView<'_>) -> ControlFlow<()> {
        if let Some(b) = &self.bar {
            b.set_position((1000.0 * s.t / self.duration).clamp(0.0, 1000.0) as u64);
            b.set_message(format!("t = {:.2} s", s.t));
        }
        ControlFlow::Continue(())
    }
}
