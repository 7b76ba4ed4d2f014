//! caustic-study: the instrument by which accuracy and speed changes are judged.
//!
//! - [`sweep`]: error against run time, swept over photons emitted and the estimator
//!   [`settings`] on the mirror scenes (closed form) and `ring`, `sphere` (references), plus
//!   many views of one map; one CSV row a run, with the stages' own `--stats` seconds;
//! - [`plot`]: the CSV as log-log panels with the Pareto front (plotters, embedded font);
//! - [`references`]: the references, their own error measured from two seeds;
//! - [`paper_table`]: the paper's table (balanced against unbalanced maps);
//! - [`stages`]: the pipeline's binaries run as subprocesses, their `--stats` read.

pub mod paper_table;
pub mod plot;
pub mod references;
pub mod settings;
pub mod stages;
pub mod sweep;
