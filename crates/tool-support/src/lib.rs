//! What the three pipeline tools (`photon-trace`, `photon-balance`, `caustic-render`) share,
//! so they behave alike: outputs that appear whole or not at all ([`Output`]), the quiet end on
//! a closed pipe and the one-line error format ([`finish`]), the refusal to write binary data
//! to a terminal, peak memory, CPU time, and the statistics JSON.
//!
//! ```no_run
//! use std::io::Write;
//! fn run() -> std::io::Result<()> {
//!     let mut out = tool_support::Output::create("out/ring.pm".as_ref())?;
//!     out.write_all(b"...")?;
//!     out.commit()
//! }
//! fn main() -> std::process::ExitCode {
//!     tool_support::finish("photon-balance", run())
//! }
//! ```

mod cpu_time;
mod exit;
mod memory;
mod output;
mod signals;
mod stats;
mod terminal;

pub use cpu_time::cpu_seconds;
pub use exit::{finish, is_broken_pipe, warn};
pub use memory::{available_memory_bytes, peak_rss_bytes};
pub use output::{Output, check_distinct, write_atomically};
pub use stats::write_json;
pub use terminal::refuse_terminal;
