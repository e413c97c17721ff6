//! Ctrl-C (SIGINT) and SIGTERM: the process removes the temporary files of the outputs it was
//! staging (`rollnash_outdir::remove_temporaries`), prints what the running command asked to be
//! told (tune: where its records are), and exits with status 130, as a shell does for SIGINT.
//! The previous output set stays as it was; no `.tmp-*` file is left behind.

use std::sync::Mutex;

static MESSAGE: Mutex<Option<String>> = Mutex::new(None);

/// Installs the handler; called once, first thing in `main`.
pub fn install() {
    // A second handler cannot be installed (egobox tries; ours wins, as intended).
    let _ = ctrlc::set_handler(|| {
        let removed = rollnash_outdir::remove_temporaries();
        let message = MESSAGE
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner)
            .clone();
        match message {
            Some(m) => eprintln!("\n{m}"),
            None => eprintln!(
                "\ninterrupted: nothing of this command was committed{}",
                if removed > 0 {
                    format!(" ({removed} temporary files removed)")
                } else {
                    String::new()
                }
            ),
        }
        std::process::exit(130);
    });
}

/// The line printed when the command is interrupted (instead of the default one).
pub fn on_interrupt(message: String) {
    *MESSAGE
        .lock()
        .unwrap_or_else(std::sync::PoisonError::into_inner) = Some(message);
}
