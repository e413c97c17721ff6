//! The progress bar of the long subcommands (validate, tune) on stderr: hidden when stderr is not
//! a terminal or under CI (`CI=true` or `CI=1`), so logs and pipes get the log lines only.

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::io::IsTerminal;
use std::sync::Mutex;

/// A bar restarted for each phase (the libraries' progress traits are implemented on it).
pub struct Bar {
    template: &'static str,
    bar: Mutex<ProgressBar>,
}

impl Bar {
    /// A hidden bar until the first [`Bar::restart`], drawn with `template` (indicatif's).
    pub fn new(template: &'static str) -> Self {
        Self {
            template,
            bar: Mutex::new(ProgressBar::hidden()),
        }
    }

    /// A new bar of `len` steps, `done` of them done, labelled `label`.
    pub fn restart(&self, len: u64, done: u64, label: String) {
        let show = std::io::stderr().is_terminal()
            && std::env::var("CI")
                .map(|v| v != "true" && v != "1")
                .unwrap_or(true);
        let pb = if show {
            ProgressBar::with_draw_target(Some(len), ProgressDrawTarget::stderr())
        } else {
            ProgressBar::hidden()
        };
        if let Ok(style) = ProgressStyle::with_template(self.template) {
            pb.set_style(style);
        }
        pb.set_message(label);
        pb.set_position(done);
        self.with(|b| *b = pb);
    }

    /// Runs `f` on the bar; a poisoned lock only loses the bar, never the run.
    pub fn with(&self, f: impl FnOnce(&mut ProgressBar)) {
        if let Ok(mut b) = self.bar.lock() {
            f(&mut b);
        }
    }
}

impl rollnash_validate::exec::Progress for Bar {
    fn start(&self, phase: rollnash_validate::exec::Phase, len: u64) {
        self.restart(len, 0, phase.label().into());
    }
    fn inc(&self) {
        self.with(|b| b.inc(1));
    }
    fn finish(&self) {
        self.with(|b| b.finish_and_clear());
    }
}

impl rollnash_tune::run::Progress for Bar {
    fn start(&self, total: u64, done: u64) {
        self.restart(total, done, String::new());
    }
    fn phase(&self, label: String) {
        self.with(|b| b.set_message(label));
    }
    fn inc(&self, n: u64) {
        self.with(|b| b.inc(n));
    }
    fn line(&self, text: String) {
        self.with(|b| b.suspend(|| eprintln!("{text}")));
    }
    fn finish(&self) {
        self.with(|b| b.finish_and_clear());
    }
}
