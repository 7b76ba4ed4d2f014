//! Temporary files removed when the tool is interrupted (SIGINT, SIGTERM, SIGHUP), after which
//! the signal takes its default course (the tool dies of it, as the shell expects).

use std::path::{Path, PathBuf};
use std::sync::{Mutex, Once};

use signal_hook::consts::{SIGHUP, SIGINT, SIGTERM};

static TEMPORARIES: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());
static INSTALL: Once = Once::new();

/// Registers a temporary file to be removed if a signal ends the process before it is
/// renamed or removed ([`forget`]).
pub fn remove_on_signal(path: &Path) {
    INSTALL.call_once(|| {
        // Without a handler the signal still ends the tool, only leaving the file behind.
        if let Ok(mut signals) = signal_hook::iterator::Signals::new([SIGINT, SIGTERM, SIGHUP]) {
            let _ = std::thread::Builder::new()
                .name("signal-cleanup".into())
                .spawn(move || {
                    if let Some(signal) = signals.forever().next() {
                        let list = TEMPORARIES.lock().unwrap_or_else(|p| p.into_inner());
                        for p in list.iter() {
                            let _ = std::fs::remove_file(p);
                        }
                        let _ = signal_hook::low_level::emulate_default_handler(signal);
                        std::process::exit(128 + signal);
                    }
                });
        }
    });
    TEMPORARIES
        .lock()
        .unwrap_or_else(|p| p.into_inner())
        .push(path.to_path_buf());
}

/// The file is gone or renamed: no longer the signal handler's business.
pub fn forget(path: &Path) {
    let mut list = TEMPORARIES.lock().unwrap_or_else(|p| p.into_inner());
    if let Some(i) = list.iter().position(|p| p == path) {
        list.swap_remove(i);
    }
}
