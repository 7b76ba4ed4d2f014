//! photon-trace
