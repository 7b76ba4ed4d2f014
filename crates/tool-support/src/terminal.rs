//! Binary data is never written to a terminal.

use std::io::{self, IsTerminal};

/// An error when stdout is a terminal: `what` (e.g. "photon map") would come out as garbage.
pub fn refuse_terminal(what: &str) -> io::Result<()> {
    if io::stdout().is_terminal() {
        return Err(io::Error::other(format!(
            "refusing to write a binary {what} to a terminal: redirect stdout or use -o FILE"
        )));
    }
    Ok(())
}
