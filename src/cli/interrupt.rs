//! Ctrl-C (SIGINT) and SIGTERM (what Slurm, Kubernetes and AWS Batch send before they kill a
//! job) during `run`: the first signal asks the run to stop at the next batch boundary (on a
//! GPU, before the next dispatch), where the part in flight is discarded and every finished
//! part kept; a second one ends the process
//! at once with 128 + the signal (its temporary file stays hidden, and `--resume` redoes it).

use hydrogas::error::{Error, Result};
use signal_hook::consts::{SIGINT, SIGTERM};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::Arc;

/// The signals a run stops on, with their names.
const SIGNALS: [(i32, &str); 2] = [(SIGINT, "SIGINT"), (SIGTERM, "SIGTERM")];

/// Which stop signal has arrived, if any.
pub struct Interrupt {
    signal: Arc<AtomicUsize>,
}

impl Interrupt {
    /// Installs the handlers for the rest of the process.
    pub fn install() -> Result<Interrupt> {
        let signal = Arc::new(AtomicUsize::new(0));
        let armed = Arc::new(AtomicBool::new(false));
        let fail = |e: std::io::Error| Error::Run(format!("installing the signal handlers: {e}"));
        for (sig, _) in SIGNALS {
            // The shutdown is registered first, so it sees `armed` as the previous signal left it.
            signal_hook::flag::register_conditional_shutdown(sig, 128 + sig, armed.clone())
                .map_err(fail)?;
            signal_hook::flag::register(sig, armed.clone()).map_err(fail)?;
            signal_hook::flag::register_usize(sig, signal.clone(), sig as usize).map_err(fail)?;
        }
        Ok(Interrupt { signal })
    }

    /// Whether a stop signal has arrived.
    pub fn raised(&self) -> bool {
        self.signal.load(Ordering::SeqCst) != 0
    }

    /// The error to stop with, once a stop signal has arrived.
    pub fn check(&self) -> Result<()> {
        let sig = self.signal.load(Ordering::SeqCst) as i32;
        match SIGNALS.iter().find(|(s, _)| *s == sig) {
            None => Ok(()),
            Some(&(signal, name)) => Err(Error::Interrupted { name, signal }),
        }
    }
}
