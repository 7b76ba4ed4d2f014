//! caustic-render
