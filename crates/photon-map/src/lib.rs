//! photon-map
